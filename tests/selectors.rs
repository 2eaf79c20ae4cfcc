//! Several faces in one selector (`face = ["xmin", "ymax"]`) and every free face of a block
//! (`faces = "all"`): the same particles, surface shares and heat as one condition per face.

mod common;

use calor::scene::{self, SceneSource, ValidScene};

fn scene_from(text: &str) -> calor::Result<ValidScene> {
    let src = SceneSource {
        label: "test.toml".into(),
        stem: "test".into(),
        text: text.into(),
    };
    scene::load(&src, &[])
}

/// A 0.06 x 0.04 x 0.03 plate (dx = 0.01) at T = 1; `{BC}` is replaced by conditions.
const PLATE: &str = r#"
[time]
end = 0.01
[materials.m]
density = 2.0
specific_heat = 3.0
conductivity = 1.5
[[blocks]]
name = "plate"
material = "m"
origin = [0.0, 0.0, 0.0]
size = [0.06, 0.04, 0.03]
dx = 0.01
temperature = 1.0
{BC}
"#;

fn plate(bc: &str) -> ValidScene {
    scene_from(&PLATE.replace("{BC}", bc)).unwrap_or_else(|e| panic!("{e}"))
}

fn convection(select: &str) -> String {
    format!("[[boundary]]\nkind = \"convection\"\nselect = {select}\nh = 20.0\nt_inf = 0.0\n")
}

#[test]
fn a_face_list_is_the_same_as_one_condition_per_face() {
    let list = plate(&convection(
        r#"{ block = "plate", face = ["xmin", "ymax"] }"#,
    ));
    let two = plate(&format!(
        "{}{}",
        convection(r#"{ block = "plate", face = "xmin" }"#),
        convection(r#"{ block = "plate", face = "ymax" }"#)
    ));
    let s = calor::setup::build(&list).unwrap();
    // 4 x 3 on xmin, 6 x 3 on ymax, sharing the 3 particles of their edge.
    assert_eq!(s.sets[0].indices.len(), 12 + 18 - 3);
    let area: f64 = s.sets[0].area.iter().sum();
    assert!((area - (0.04 * 0.03 + 0.06 * 0.03)).abs() < 1e-15, "{area}");
    // The same heat and temperatures as two conditions.
    let a = common::run_scene_cpu(list);
    let b = common::run_scene_cpu(two);
    let (ea, eb) = (
        a.result.summary.energy_boundary_in,
        b.result.summary.energy_boundary_in,
    );
    assert!(
        ea < 0.0 && (ea - eb).abs() <= 1e-12 * eb.abs(),
        "{ea} vs {eb}"
    );
    let (_, linf) = common::errors(&a.result.temperatures, &b.result.temperatures);
    assert!(linf < 1e-12, "{linf}");
    assert!(a.result.summary.energy_error_relative < 1e-12);
}

#[test]
fn all_faces_of_a_lone_block_is_its_whole_surface() {
    let all = plate(&convection(r#"{ block = "plate", faces = "all" }"#));
    let six: String = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
        .iter()
        .map(|f| convection(&format!("{{ block = \"plate\", face = \"{f}\" }}")))
        .collect();
    let six = plate(&six);
    let s = calor::setup::build(&all).unwrap();
    // Every particle but the 4 x 2 x 1 interior.
    assert_eq!(s.sets[0].indices.len(), 6 * 4 * 3 - 4 * 2);
    let area: f64 = s.sets[0].area.iter().sum();
    let want = 2.0 * (0.06 * 0.04 + 0.04 * 0.03 + 0.06 * 0.03);
    assert!((area - want).abs() < 1e-15, "{area} vs {want}");
    let a = common::run_scene_cpu(all);
    let b = common::run_scene_cpu(six);
    let (_, linf) = common::errors(&a.result.temperatures, &b.result.temperatures);
    assert!(linf < 1e-12, "{linf}");
    let (ea, eb) = (
        a.result.summary.energy_boundary_in,
        b.result.summary.energy_boundary_in,
    );
    assert!((ea - eb).abs() <= 1e-12 * eb.abs(), "{ea} vs {eb}");
}

#[test]
fn a_face_against_another_block_is_not_free() {
    // A second block on the plate's xmax face (over part of it) and one that only shares an
    // edge line with it (touching nothing but the line x = 0, y = 0.04).
    let text = PLATE.replace(
        "{BC}",
        r#"
[[blocks]]
name = "cap"
material = "m"
origin = [0.06, 0.01, 0.0]
size = [0.02, 0.02, 0.03]
dx = 0.01
[[blocks]]
name = "edge"
material = "m"
origin = [-0.02, 0.04, 0.0]
size = [0.02, 0.02, 0.03]
dx = 0.01
[[boundary]]
kind = "flux"
select = { block = "plate", faces = "all" }
q = 1.0
"#,
    );
    let sc = scene_from(&text).unwrap();
    let s = calor::setup::build(&sc).unwrap();
    let area: f64 = s.sets[0].area.iter().sum();
    let want = 2.0 * (0.06 * 0.04 + 0.06 * 0.03) + 0.04 * 0.03;
    assert!(
        (area - want).abs() < 1e-15,
        "xmax excluded: {area} vs {want}"
    );
    // Only plate particles.
    assert!(s.sets[0].indices.iter().all(|&i| i < 72));
}

#[test]
fn bad_face_selectors_name_the_key_and_what_is_allowed() {
    for (select, key, words) in [
        (
            r#"{ block = "plate", faces = "some" }"#,
            "boundary.0.select.faces",
            "\"all\"",
        ),
        (
            r#"{ block = "plate", face = [] }"#,
            "boundary.0.select.face",
            "empty list",
        ),
        (
            r#"{ block = "plate", face = ["xmin", "up"] }"#,
            "boundary.0.select.face",
            "xmin, xmax",
        ),
        (
            r#"{ block = "plate", face = ["xmin", "xmin"] }"#,
            "boundary.0.select.face",
            "twice",
        ),
        (
            r#"{ faces = "all" }"#,
            "boundary.0.select.faces",
            "needs `block`",
        ),
        (
            r#"{ block = "plate", faces = "all", face = "xmin" }"#,
            "boundary.0.select",
            "not both",
        ),
        (
            r#"{ block = "plate", faces = "all", min = [0, 0, 0], max = [1, 1, 1] }"#,
            "boundary.0.select",
            "not both",
        ),
    ] {
        match scene_from(&PLATE.replace("{BC}", &convection(select))) {
            Err(calor::Error::Scene {
                key: k, message, ..
            }) => {
                assert_eq!(k, key, "{select}: {message}");
                assert!(message.contains(words), "{select}: {message}");
            }
            other => panic!("{select}: expected an error, got {:?}", other.map(|_| ())),
        }
    }
}
