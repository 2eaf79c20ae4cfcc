//! The corrected Laplacian (`heat.laplacian = "corrected"`, docs/accuracy.md): image weights
//! across planar adiabatic faces plus the interior lattice normalisation. It must keep the
//! pairwise antisymmetry (energy to round-off) and remove the free-face truncation error.

mod common;

use calor::cpu::heat::Conductances;
use calor::cpu::Neighbours;
use calor::physics::heat::{lattice_constant, ConductivityMean, HeatParams};
use calor::physics::Kernel;
use common::*;

#[test]
fn lattice_constant_is_the_interior_coefficient() {
    // docs/physics.md: with eta = 0.1 h the lattice interior feels 0.985 of the true Laplacian.
    let p = HeatParams {
        kernel: Kernel::Cubic,
        mean: ConductivityMean::Harmonic,
        eta_over_h: 0.1,
    };
    let c = lattice_constant(&p, 1.3);
    assert!((c - 0.985).abs() < 1e-3, "{c}");
    // eta -> 0 gives 0.9935 (docs/physics.md).
    let p0 = HeatParams {
        eta_over_h: 1e-6,
        ..p
    };
    assert!((lattice_constant(&p0, 1.3) - 0.9935).abs() < 1e-3);
}

#[test]
fn corrected_laplacian_is_exact_at_faces_and_edges_and_symmetric() {
    let scene = scene_from("lattice", &cube_scene(1.6, 0.1, 1.0, 1.0, 1.0, 0.0, 1.0));
    let mut setup = calor::setup::build(&scene).unwrap();
    // A lone block has six adiabatic faces, all mirrored.
    assert!(setup.mirrors[0]
        .0
        .iter()
        .all(|a| a[0].is_some() && a[1].is_some()));
    let st = &mut setup.state;
    for i in 0..st.len() {
        st.temperature[i] = 0.5 * (st.position[i][0] - 0.85).powi(2);
    }
    let nb = Neighbours::build(st);
    let p = HeatParams {
        kernel: Kernel::Cubic,
        mean: ConductivityMean::Harmonic,
        eta_over_h: 0.1,
    };
    let c = Conductances::build_corrected(st, &setup.materials, &nb, &p, &setup.mirror_views, 1.3);
    // g_ij and g_ji are the same bits.
    for i in 0..st.len() {
        for (k, &j) in nb.of(i).iter().enumerate() {
            let back = nb
                .of(j as usize)
                .iter()
                .position(|&x| x as usize == i)
                .unwrap();
            assert_eq!(
                c.g[nb.start[i] as usize + k].to_bits(),
                c.g[nb.start[j as usize] as usize + back].to_bits()
            );
        }
    }
    let mut power = vec![0.0; st.len()];
    calor::cpu::heat::heat_exchange_precomputed(st, &nb, &c, &mut power);
    let at = |i: usize, j: usize, k: usize| {
        let n = i + 16 * (j + 16 * k);
        power[n] / st.mass[n]
    };
    // Standard: 0.985 interior, 0.762 face, 0.587 edge. Corrected: 1 everywhere (to the
    // lattice's discretisation of x^2, which is exact for a quadratic).
    for (name, v) in [
        ("interior", at(8, 8, 8)),
        ("face", at(8, 0, 8)),
        ("edge", at(8, 0, 0)),
        ("edge2", at(8, 15, 0)),
    ] {
        assert!((v - 1.0).abs() < 1e-3, "{name}: {v}");
    }
}

fn bar_corrected_linf(dx: f64) -> (f64, f64) {
    let dx_s = format!("blocks.0.dx={dx}");
    let run = run_cpu("bar-dirichlet", &[&dx_s, "heat.laplacian=\"corrected\""]);
    let reference = reference_field(&run);
    let (_, linf) = errors(&run.result.temperatures, &reference);
    println!(
        "corrected bar dx={dx}: Linf {linf:.3e}, {:.3} s",
        run.result.summary.wall_seconds
    );
    assert!(run.result.summary.energy_error_relative < 1e-12);
    (linf, run.result.summary.wall_seconds)
}

#[test]
fn corrected_bar_meets_half_a_percent_at_dx_002() {
    // Target (issue 5): L-infinity <= 0.5% on the paper's bar at t = 0.1. The standard
    // operator gives 5.45% here and 2.85% at dx 0.01. What remains is first order at the held
    // layer (a Dirichlet wall, not mirrored): 0.74% at dx 0.04, 0.375% at dx 0.02.
    let (e04, _) = bar_corrected_linf(0.04);
    let (e02, _) = bar_corrected_linf(0.02);
    assert!(e02 <= 5e-3, "dx 0.02: {e02}");
    let order = (e04 / e02).log2();
    assert!(order > 0.8, "order {order}");
}

#[test]
fn corrected_flux_bar_keeps_q_a_t_and_its_profile() {
    let run = run_cpu(
        "bar-flux",
        &["blocks.0.dx=0.02", "heat.laplacian=\"corrected\""],
    );
    let s = &run.result.summary;
    let expect = calor::physics::analytic::flux_energy(1.0, 0.01, s.time);
    assert!(((s.energy_final - s.energy_initial) / expect - 1.0).abs() < 1e-9);
    let reference = reference_field(&run);
    let (_, linf) = errors(&run.result.temperatures, &reference);
    // Standard: 4.6e-2 (13% of the 0.347 peak). Corrected: 9.4e-4 measured.
    assert!(linf < 2e-3, "Linf {linf}");
}

#[test]
fn touching_and_held_faces_are_not_mirrored() {
    let two = load("two-blocks", &["heat.laplacian=\"corrected\""]);
    let setup = calor::setup::build(&two).unwrap();
    // hot block on x < 0 touches the cold one at x = 0: its xmax is no mirror, nor cold's xmin.
    assert!(setup.mirrors[0].0[0][1].is_none() && setup.mirrors[1].0[0][0].is_none());
    assert!(setup.mirrors[0].0[0][0].is_some() && setup.mirrors[1].0[0][1].is_some());
    assert!(setup.mirrors[0].0[1].iter().all(Option::is_some));
    let bar = load("bar-dirichlet", &["heat.laplacian=\"corrected\""]);
    let setup = calor::setup::build(&bar).unwrap();
    // The held layer is a Dirichlet wall; the lateral faces its edge rows touch stay mirrors.
    assert!(setup.mirrors[0].0[0][0].is_none() && setup.mirrors[0].0[0][1].is_some());
    assert!(setup.mirrors[0].0[1]
        .iter()
        .chain(&setup.mirrors[0].0[2])
        .all(Option::is_some));
    // Corrected with on_the_fly weights is refused with a clear message.
    let e = calor::load_scene(
        "bar-dirichlet",
        &[
            "heat.laplacian=\"corrected\"".into(),
            "heat.form=\"on_the_fly\"".into(),
        ],
    )
    .unwrap_err();
    assert!(e.to_string().contains("heat.form"), "{e}");
}

#[test]
fn corrected_laplacian_on_the_gpu_matches_the_cpu() {
    let Some(ctx) = gpu() else { return };
    // Every pass, on a jittered two-material scene (mirrors on the free faces, none at the
    // interface), within check's f32-vs-f64 tolerances.
    let scene = load(
        "two-blocks",
        &[
            "heat.laplacian=\"corrected\"",
            "blocks.0.jitter=0.3",
            "blocks.1.jitter=0.3",
            "blocks.0.size=[0.4, 0.08, 0.08]",
            "blocks.0.origin=[-0.4, 0.0, 0.0]",
        ],
    );
    let report = calor::check::check(&scene, 40, ctx, &Default::default()).unwrap();
    assert!(report.ok(), "{}", report.table());
    // The paper's bar at dx 0.02: the same error as the CPU's 3.75e-3, to f32 round-off.
    let scene = load(
        "bar-dirichlet",
        &[
            "blocks.0.dx=0.02",
            "heat.laplacian=\"corrected\"",
            "output.images=[]",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let opts = calor::driver::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        backend_choice: None,
    };
    let (result, _) = calor::run_gpu(&scene, &opts, ctx, &Default::default()).unwrap();
    assert_eq!(result.summary.backend, "gpu");
    let table = calor::output::csv::read_particles(&dir.path().join("final.csv")).unwrap();
    let cpu = run_cpu(
        "bar-dirichlet",
        &["blocks.0.dx=0.02", "heat.laplacian=\"corrected\""],
    );
    let (_, linf_cpu) = reference_errors(&cpu);
    let (_, linf_gpu) = errors(&table.temperature, &reference_field(&cpu));
    assert!(
        (linf_gpu - linf_cpu).abs() < 1e-5,
        "gpu {linf_gpu} cpu {linf_cpu}"
    );
}

/// The seed bar (0.1 x 0.1 x 1.0, dx 0.02, xmin layer held at 1) as TOML, cut into touching
/// blocks at the given x and y planes (no cuts: one block).
fn cut_bar(x_cuts: &[f64], y_cuts: &[f64], laplacian: &str) -> String {
    let mut text = format!(
        "[time]\nend = 0.1\n[heat]\nlaplacian = \"{laplacian}\"\n[materials.bar]\ndensity = 1.0\nspecific_heat = 1.0\nconductivity = 1.0\n"
    );
    let xs: Vec<f64> = [0.0].iter().chain(x_cuts).chain(&[1.0]).copied().collect();
    let ys: Vec<f64> = [0.0].iter().chain(y_cuts).chain(&[0.1]).copied().collect();
    for (ix, x) in xs.windows(2).enumerate() {
        for (iy, y) in ys.windows(2).enumerate() {
            text += &format!(
                "[[blocks]]\nname = \"b{ix}_{iy}\"\nmaterial = \"bar\"\norigin = [{}, {}, 0.0]\nsize = [{}, {}, 0.1]\ndx = 0.02\n",
                x[0],
                y[0],
                x[1] - x[0],
                y[1] - y[0]
            );
        }
    }
    for iy in 0..ys.len() - 1 {
        text += &format!(
            "[[boundary]]\nkind = \"temperature\"\nselect = {{ block = \"b0_{iy}\", face = \"xmin\" }}\ntemperature = 1.0\n"
        );
    }
    text
}

/// Final temperatures keyed by lattice position (scene order differs between cuttings).
fn by_position(run: &CpuRun) -> std::collections::BTreeMap<[i64; 3], f64> {
    run.setup
        .state
        .position
        .iter()
        .zip(&run.result.temperatures)
        .map(|(p, &t)| (p.map(|c| (c * 1e6).round() as i64), t))
        .collect()
}

fn largest_difference(
    a: &std::collections::BTreeMap<[i64; 3], f64>,
    b: &std::collections::BTreeMap<[i64; 3], f64>,
) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().map(|(k, x)| (x - b[k]).abs()).fold(0.0, f64::max)
}

#[test]
fn one_block_and_touching_blocks_give_the_same_temperatures() {
    // Before the image planes were the body's free surfaces, the corrected bar cut into three
    // blocks along x showed a lateral spread of 5.3e-3 (kinks at the cuts) where one block
    // shows 1e-16. Cut along x only, and along x and y (pairs across the y cut need the z and
    // x faces both blocks share; the y faces are the other blocks' own).
    let cuts: [(&[f64], &[f64]); 2] = [(&[0.34, 0.66], &[]), (&[0.34, 0.66], &[0.04])];
    for laplacian in ["standard", "corrected"] {
        let one = run_scene_cpu(scene_from("bar1", &cut_bar(&[], &[], laplacian)));
        let one = by_position(&one);
        for (xc, yc) in cuts {
            let run = run_scene_cpu(scene_from("barn", &cut_bar(xc, yc, laplacian)));
            assert_eq!(run.setup.mirrors.len(), (xc.len() + 1) * (yc.len() + 1));
            let d = largest_difference(&one, &by_position(&run));
            println!("{laplacian}, cuts x {xc:?} y {yc:?}: largest difference {d:e}");
            // Standard: the same pairs and weights, summed in another order (round-off).
            let tol = if laplacian == "standard" { 1e-13 } else { 1e-9 };
            assert!(d < tol, "{laplacian} x {xc:?} y {yc:?}: {d:e}");
        }
    }
}

#[test]
fn touching_blocks_on_the_gpu_match_one_block() {
    let Some(ctx) = gpu() else { return };
    let run = |text: String| {
        let scene = scene_from("barn", &text);
        let dir = tempfile::tempdir().unwrap();
        let opts = calor::driver::RunOptions {
            out_dir: dir.path().to_path_buf(),
            progress: false,
            backend_choice: None,
        };
        let setup = calor::setup::build(&scene).unwrap();
        let (result, _) = calor::run_gpu(&scene, &opts, ctx, &Default::default()).unwrap();
        by_position(&CpuRun {
            scene,
            setup,
            result,
            dir,
        })
    };
    let one = run(cut_bar(&[], &[], "corrected"));
    let cut = run(cut_bar(&[0.34, 0.66], &[0.04], "corrected"));
    let d = largest_difference(&one, &cut);
    println!("gpu, one block against six: {d:e}");
    // f32 weights summed in another order (the cell order follows scene indices): round-off
    // of the f32 path (the CPU's f64 shows 1e-16); the cut error was 5e-3.
    assert!(d < 1e-6, "{d:e}");
    let cpu = by_position(&run_scene_cpu(scene_from(
        "barn",
        &cut_bar(&[0.34, 0.66], &[0.04], "corrected"),
    )));
    let d = largest_difference(&cpu, &cut);
    println!("gpu against cpu, six blocks: {d:e}");
    assert!(d < 1e-5, "{d:e}");
}

#[test]
fn corrected_beats_standard_on_the_layered_slab() {
    // Three layers in series (k = 1, 10, 0.1), ends held, steady by t = 1, dx 0.02. Before
    // the image planes were the body's free surfaces (d216307): corrected L-inf 4.00e-2
    // against the standard's 2.02e-2. Now (printed): standard 2.02e-2 with a heat
    // rate 20% low (its free side faces conduct less), corrected 1.82e-2 and 1.3% low. What
    // error remains sits next to the held walls (not mirrored; docs/accuracy.md), for both.
    let measure = |laplacian: &str| {
        let run = run_cpu(
            "layered-slab",
            &[&format!("heat.laplacian=\"{laplacian}\"")],
        );
        let r = calor::reference::Reference::of(&run.scene, &run.setup)
            .unwrap()
            .unwrap();
        let (_, linf) = reference_errors(&run);
        let exact = r.heat_rate().unwrap();
        let b = &run.result.summary.boundaries;
        // Steady: what enters at the hot end leaves at the cold one (to 1.3e-4 at t = 1; the
        // profile moves by 3e-6 more to t = 2).
        assert!((b[0].heat_rate + b[1].heat_rate).abs() < 1e-3 * exact);
        let rate_error = b[0].heat_rate / exact - 1.0;
        println!(
            "{laplacian}: L-inf {linf:.3e}, heat rate {:.5e} against {exact:.5e} ({:+.2}%)",
            b[0].heat_rate,
            100.0 * rate_error
        );
        (linf, rate_error)
    };
    let (linf_s, rate_s) = measure("standard");
    let (linf_c, rate_c) = measure("corrected");
    assert!((rate_s + 0.2).abs() < 0.01, "standard heat rate {rate_s}");
    assert!(linf_c < linf_s, "corrected {linf_c} standard {linf_s}");
    assert!(rate_c.abs() < 0.02, "corrected heat rate {rate_c}");
    assert!(rate_c.abs() < 0.1 * rate_s.abs());
}

#[test]
fn study_tabulates_the_heat_rate_error_of_the_layered_slab() {
    let src = calor::scene::SceneSource::resolve("layered-slab").unwrap();
    let grids = vec![calor::study::Grid {
        varies: vec![
            calor::study::Vary::parse("dx=0.025").unwrap(),
            calor::study::Vary::parse("laplacian=standard,corrected").unwrap(),
        ],
        backends: vec![calor::study::StudyBackend::Cpu],
    }];
    let mut runner =
        |scene: &calor::scene::ValidScene,
         _: calor::study::StudyBackend,
         opts: &calor::driver::RunOptions| calor::run_cpu(scene, opts);
    let rows = calor::study::run(&src, &grids, &mut runner, |_, _, _| {}).unwrap();
    assert_eq!(rows.len(), 2);
    let err = |r: &calor::study::Row| r.heat_rate_error.expect("layered_steady gives a rate");
    println!(
        "dx 0.025: heat-rate error standard {:+.3e}, corrected {:+.3e}",
        err(&rows[0]),
        err(&rows[1])
    );
    // Measured: standard -24.6%, corrected -1.6%.
    assert!(err(&rows[0]) < -0.2, "standard {}", err(&rows[0]));
    assert!(err(&rows[1]).abs() < 0.1 * err(&rows[0]).abs());
    assert!(calor::study::markdown(&rows).contains("heat-rate error"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("study.csv");
    calor::study::write_csv(&path, &rows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text
        .lines()
        .next()
        .unwrap()
        .ends_with(",energy_error,heat_rate_error"));
}
