//! `calor run --profile` on the CPU backend (issue 8 §1: `--explain`, `--profile` and
//! `calor check` use the registry's pass names): a moving, conducting scene's profile lists
//! exactly the schedule's passes, in its order, each with its number of runs.

mod common;

const SPIN: &str = "[time]\nend = 2e-2\n\
    [materials.m]\ndensity = 1000.0\nspecific_heat = 1.0\nconductivity = 1.0\n\
    youngs_modulus = 1.0e7\npoisson_ratio = 0.3\n\
    [[blocks]]\nname = \"b\"\nmaterial = \"m\"\norigin = [0.0, 0.0, 0.0]\nsize = [1.0, 1.0, 1.0]\ndx = 0.125\n\
    [[initial]]\nkind = \"noise\"\namplitude = 1.0\n\
    [[initial]]\nkind = \"velocity\"\nvelocity = [0.0, 0.0, 0.0]\n\
    angular_velocity = [0.0, 0.0, 5.0]\ncenter = [0.5, 0.5, 0.5]\n\
    [mechanics]\nartificial_stress = 0.3\n\
    [output]\nimages = []\n";

#[test]
fn the_cpu_profile_lists_the_schedules_passes_of_a_moving_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("spin.toml"), SPIN).unwrap();
    let (code, out, err) = common::calor_in(
        dir.path(),
        &[
            "run",
            "spin.toml",
            "--backend",
            "cpu",
            "--profile",
            "--out",
            "out",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("notice: --profile"), "{err}");
    let rows: Vec<(String, u64)> = out
        .lines()
        .skip_while(|l| !l.starts_with("pass "))
        .skip(1)
        .take_while(|l| !l.starts_with("total"))
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (w[0].to_string(), w[1].parse().unwrap())
        })
        .collect();
    // The schedule's passes, setup first, each name once.
    let schedule = calor::schedule::Schedule::build(&common::scene_from("spin", SPIN));
    let mut names: Vec<&str> = Vec::new();
    for p in &schedule.passes {
        if !names.contains(&p.name()) {
            names.push(p.name());
        }
    }
    let profiled: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(profiled, names, "{out}");
    for name in ["neighbours", "heat_exchange", "force", "integrate_motion"] {
        assert!(names.contains(&name), "{name} not scheduled: {names:?}");
    }
    // An every-step pass runs once a step, plus once at setup when it is a setup pass too.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    assert!(steps > 1);
    for (name, calls) in &rows {
        let at_setup = schedule
            .passes
            .iter()
            .any(|p| p.name() == name && p.when == calor::schedule::When::Setup);
        let every = schedule.every_step().any(|p| p.name() == name);
        let want = at_setup as u64 + if every { steps } else { 0 };
        assert_eq!(*calls, want, "{name}: {out}");
    }
}

/// The GPU profile of the same moving scene names only passes that `--explain` lists (the
/// schedule's and its auxiliary ones): one name per pass on every surface.
#[test]
fn the_gpu_profile_of_a_moving_scene_names_only_explained_passes() {
    if common::gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("spin.toml"), SPIN).unwrap();
    let (code, out, err) = common::calor_in(
        dir.path(),
        &[
            "run",
            "spin.toml",
            "--backend",
            "gpu",
            "--profile",
            "--out",
            "out",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let (code, explain, err) = common::calor_in(dir.path(), &["run", "spin.toml", "--explain"]);
    assert_eq!(code, 0, "{err}");
    let profiled: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("pass "))
        .skip(1)
        .take_while(|l| !l.starts_with("total"))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(profiled.contains(&"force"), "{out}");
    for name in profiled {
        assert!(
            explain
                .lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "--profile names {name}, --explain does not:\n{explain}"
        );
    }
}
