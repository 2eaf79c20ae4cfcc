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
    let c = Conductances::build_corrected(st, &setup.materials, &nb, &p, &setup.mirrors, 1.3);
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
