//! Taylor bars (issue 9, "Scenes and proofs", "Hard cases") on the CPU, and the
//! deformed-cylinder measures they are judged by (`summary.json` `cylinders`, contract s4).

mod common;

use calor::output::cylinders::{measure, CylinderMeasure};

/// A cylinder block (axis `axis`, radius `r`, length `l`, base `base`, spacing `dx`) in a
/// scene that is only read, never run.
fn cylinder_scene(axis: &str, r: f64, l: f64, base: [f64; 3], dx: f64) -> String {
    format!(
        r#"
[time]
end = 1.0e-3
[materials.m]
density = 8930.0
specific_heat = 383.0
conductivity = 400.0
[[blocks]]
name = "slab"
material = "m"
origin = [0.5, 0.5, 0.5]
size = [0.01, 0.01, 0.01]
dx = 0.005
[[blocks]]
name = "bar"
material = "m"
shape = "cylinder"
axis = "{axis}"
radius = {r}
length = {l}
base = [{}, {}, {}]
dx = {dx}
"#,
        base[0], base[1], base[2]
    )
}

/// The largest centre radius within `r` of a lattice of spacing `dx` centred on the axis
/// (docs/scenes.md: `ceil(2 r / dx)` points across, at half-integer multiples of dx when that
/// is even, integer ones when odd), by enumeration: the measure's reference, independent of
/// the cylinder's own cut. (`2 r / dx` here is a whole number up to rounding.)
fn lattice_radius(r: f64, dx: f64) -> f64 {
    let n = (2.0 * r / dx).round() as i64;
    let off = if n % 2 == 0 { 0.5 } else { 0.0 };
    let mut best: f64 = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            let d = dx * ((i as f64 + off).powi(2) + (j as f64 + off).powi(2)).sqrt();
            if d <= r * (1.0 + 1e-9) {
                best = best.max(d);
            }
        }
    }
    best
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-12 * want.abs(),
        "{what}: {got:e}, expected {want:e}"
    );
}

#[test]
fn an_undeformed_cylinder_measures_its_lattice() {
    // Along z through the origin and along x off it; 40 and 41 layers (L a multiple of dx).
    for (axis, base, layers) in [("z", [0.0, 0.0, 0.0], 40usize), ("x", [0.1, -0.2, 0.3], 41)] {
        let (r, dx) = (3.2e-3, 0.8e-3);
        let l = layers as f64 * dx;
        let scene = common::scene_from("cyl", &cylinder_scene(axis, r, l, base, dx));
        let setup = calor::setup::build(&scene).unwrap();
        let m = measure(&scene, &setup.state, &setup.state.position);
        assert_eq!(m.len(), 1, "one cylinder block: {m:?}");
        let m = &m[0];
        assert_eq!(m.block, 1);
        close("length", m.length, l);
        let rr = lattice_radius(r, dx) + 0.5 * dx;
        // r = 4 dx: the outermost points are (3.5, 1.5) dx, 3.807 dx, + dx/2.
        close("lattice radius", rr, (3.5f64.hypot(1.5) + 0.5) * dx);
        close("radius_end_min", m.radius_end_min, rr);
        close("radius_end_max", m.radius_end_max, rr);
        close("radius_max", m.radius_max, rr);
        // The box block is not a cylinder and is not measured; its particles do not count.
        assert!(setup.state.block.contains(&0));
    }
}

#[test]
fn a_barrelled_cylinder_measures_its_bulge_and_the_layer_behind_each_end() {
    // A known deformation of an undeformed lattice: every axial distance from the first
    // layer shrinks to 0.45 of it (layers 0.45 dx apart, so each end's neighbour layer is
    // within dx/2 of it and belongs to that end), and radii grow by b(s) = 1 + 2 s (1 - s),
    // s in [0, 1] along the bar: 1 at the ends, 1.5 in the middle layer (41 layers).
    let (r, dx, layers) = (3.2e-3, 0.8e-3, 41usize);
    let base = [0.01, 0.02, 0.0];
    let scene = common::scene_from("cyl", &cylinder_scene("z", r, layers as f64 * dx, base, dx));
    let setup = calor::setup::build(&scene).unwrap();
    let z0 = base[2] + 0.5 * dx;
    let span = (layers - 1) as f64 * dx;
    let b = |s: f64| 1.0 + 2.0 * s * (1.0 - s);
    let moved: Vec<[f64; 3]> = setup
        .state
        .position
        .iter()
        .zip(&setup.state.block)
        .map(|(x, &k)| {
            if k != 1 {
                return *x;
            }
            let s = (x[2] - z0) / span;
            let g = b(s);
            [
                base[0] + g * (x[0] - base[0]),
                base[1] + g * (x[1] - base[1]),
                z0 + 0.45 * (x[2] - z0),
            ]
        })
        .collect();
    let m = measure(&scene, &setup.state, &moved);
    let rl = lattice_radius(r, dx);
    let behind_end = b(1.0 / (layers - 1) as f64);
    let want = CylinderMeasure {
        block: 1,
        length: 0.45 * span + dx,
        radius_end_min: rl * behind_end + 0.5 * dx,
        radius_end_max: rl * behind_end + 0.5 * dx,
        radius_max: rl * 1.5 + 0.5 * dx,
    };
    assert_eq!(m.len(), 1);
    let m = &m[0];
    close("length", m.length, want.length);
    close("radius_end_min", m.radius_end_min, want.radius_end_min);
    close("radius_end_max", m.radius_end_max, want.radius_end_max);
    close("radius_max", m.radius_max, want.radius_max);
    // The end layer alone would give rl + dx/2: the layer behind it is 4.9% wider.
    assert!(m.radius_end_min > rl + 0.5 * dx + 0.04 * rl);
}
