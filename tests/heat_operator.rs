//! The heat operator of eq 11 on a lattice: for `T = x^2 / 2` the exact Laplacian is 1. The
//! SPH sum gives 0.985 in the interior (cubic, h = 1.3 dx, eta = 0.1 h), 0.762 at a free face
//! and 0.587 at an edge parallel to x (docs/physics.md; the same figures PySPH's compiled equation
//! gave). These are what make the bar first order.

use calor::cpu::heat::{heat_exchange, Conductances};
use calor::cpu::Neighbours;
use calor::physics::heat::{ConductivityMean, HeatParams};
use calor::physics::Kernel;

mod common;

fn laplacian_coefficients(mean: ConductivityMean) -> (f64, f64, f64) {
    let scene = common::scene_from(
        "lattice",
        &common::cube_scene(1.6, 0.1, 1.0, 1.0, 1.0, 0.0, 1.0),
    );
    let mut setup = calor::setup::build(&scene).unwrap();
    let st = &mut setup.state;
    for i in 0..st.len() {
        st.temperature[i] = 0.5 * (st.position[i][0] - 0.85).powi(2);
    }
    let nb = Neighbours::build(st);
    let p = HeatParams {
        kernel: Kernel::Cubic,
        mean,
        eta_over_h: 0.1,
    };
    let mut power = vec![0.0; st.len()];
    heat_exchange(st, &setup.materials, &nb, &p, &mut power);
    // The precomputed form gives the same bits.
    let c = Conductances::build(st, &setup.materials, &nb, &p);
    let mut power2 = vec![0.0; st.len()];
    calor::cpu::heat::heat_exchange_precomputed(st, &nb, &c, &mut power2);
    assert_eq!(power, power2);
    // x index 8 (x = 0.85), interior (8, 8), face (8, 0, 8), edge (8, 0, 0): 16 per axis.
    let at = |i: usize, j: usize, k: usize| {
        let n = i + 16 * (j + 16 * k);
        power[n] / (st.mass[n] * 1.0)
    };
    (at(8, 8, 8), at(8, 0, 8), at(8, 0, 0))
}

#[test]
fn lattice_laplacian_coefficients_match_physics_md() {
    let (interior, face, edge) = laplacian_coefficients(ConductivityMean::Harmonic);
    println!("interior {interior:.4} face {face:.4} edge {edge:.4}");
    assert!((interior - 0.985).abs() < 1e-3, "interior {interior}");
    assert!((face - 0.762).abs() < 2e-3, "face {face}");
    assert!((edge - 0.587).abs() < 2e-3, "edge {edge}");
    // Equal conductivities: harmonic and arithmetic K are both 2k (Brookshaw).
    let (i2, f2, e2) = laplacian_coefficients(ConductivityMean::Arithmetic);
    assert!(
        (i2 - interior).abs() < 1e-12 && (f2 - face).abs() < 1e-12 && (e2 - edge).abs() < 1e-12
    );
}
