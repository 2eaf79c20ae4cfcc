//! The closed forms of docs/physics.md against their closed forms, on the CPU reference path.
//! Each bound is stated with its reason; the PySPH figures are the same operator run by a peer
//! code (`../shared/peers/pysph/RESULTS.md`).

mod common;

use calor::physics::analytic::{self, Body};
use common::*;

fn bar_linf(dx: f64) -> (f64, f64) {
    let dx_s = format!("blocks.0.dx={dx}");
    let run = run_cpu("bar-dirichlet", &[&dx_s, "output.times=[]"]);
    let reference = reference_field(&run);
    let (l2, linf) = errors(&run.result.temperatures, &reference);
    println!(
        "bar-dirichlet dx={dx}: L2 {l2:.4e} Linf {linf:.4e} steps {}",
        run.result.summary.steps
    );
    (l2, linf)
}

#[test]
fn bar_dirichlet_matches_the_series_and_pysph() {
    // PySPH with the same operator, lattice and dt: Linf 5.451e-2 at dx 0.02, 2.855e-2 at
    // dx 0.01 (first order: kernel truncation at the free lateral faces). Our steps differ
    // only in how the last step lands on t = 0.1, so the figures agree to their 4 digits (1e-3).
    let (l2_02, linf_02) = bar_linf(0.02);
    let (l2_01, linf_01) = bar_linf(0.01);
    assert!(
        (linf_02 / 5.451e-2 - 1.0).abs() < 1e-3,
        "dx 0.02: Linf {linf_02}"
    );
    assert!(
        (linf_01 / 2.855e-2 - 1.0).abs() < 1e-3,
        "dx 0.01: Linf {linf_01}"
    );
    assert!((l2_02 / 4.027e-2 - 1.0).abs() < 1e-3, "dx 0.02: L2 {l2_02}");
    assert!((l2_01 / 2.142e-2 - 1.0).abs() < 1e-3, "dx 0.01: L2 {l2_01}");
    // Convergence: the error falls as dx halves, at first order (PySPH: 0.93).
    let order = (linf_02 / linf_01).log2();
    println!("observed order {order:.3}");
    assert!(order > 0.8 && order < 1.1, "observed order {order}");
}

fn bar_flux_errors(dx: f64) -> (f64, f64, f64, calor::output::summary::Summary) {
    let dx_s = format!("blocks.0.dx={dx}");
    let run = run_cpu("bar-flux", &[&dx_s]);
    let s = run.result.summary.clone();
    let reference = reference_field(&run);
    let (l2, linf) = errors(&run.result.temperatures, &reference);
    let peak = reference.iter().cloned().fold(0.0, f64::max);
    println!("bar-flux dx={dx}: L2 {l2:.4e} Linf {linf:.4e} peak {peak:.4}");
    (l2, linf, peak, s)
}

#[test]
fn bar_flux_gains_q_a_t_and_follows_the_slab_series() {
    let (_, linf_02, peak, s) = bar_flux_errors(0.02);
    // Forward Euler adds q A dt per step exactly, so the energy gained is q A t to round-off.
    let expect = analytic::flux_energy(1.0, 0.1 * 0.1, s.time);
    let gained = s.energy_final - s.energy_initial;
    assert!(
        (gained / expect - 1.0).abs() < 1e-9,
        "gained {gained}, q A t = {expect}"
    );
    assert!((s.energy_boundary_in / expect - 1.0).abs() < 1e-12);
    // The free lateral faces make the bar conduct at about 0.81 (dx 0.02) and 0.89 (dx 0.01)
    // of the true rate (RESULTS.md), so the face temperature, ~ q sqrt(t / k), runs about
    // 1/sqrt(0.81) - 1 = 11% high at dx 0.02: 13% of the peak measured. It is first order.
    assert!(
        linf_02 / peak < 0.15,
        "dx 0.02: Linf {linf_02} vs peak {peak}"
    );
    let (_, linf_01, peak, s) = bar_flux_errors(0.01);
    let gained = s.energy_final - s.energy_initial;
    assert!(
        (gained / expect - 1.0).abs() < 1e-9,
        "dx 0.01: gained {gained}, q A t = {expect}"
    );
    assert!(
        linf_01 / peak < 0.08,
        "dx 0.01: Linf {linf_01} vs peak {peak}"
    );
    let order = (linf_02 / linf_01).log2();
    println!("bar-flux observed order {order:.3}");
    assert!(order > 0.7, "observed order {order}");
}

/// The contact temperature seen from the hot (high conductivity) side, by extrapolating its
/// two particle layers nearest the interface to x = 0, and the profile's L-infinity error.
fn contact(mean: &str) -> (f64, f64, f64) {
    let b1 = Body {
        density: 10.0,
        specific_heat: 1.0,
        conductivity: 100.0,
    };
    let b2 = Body {
        density: 1.0,
        specific_heat: 1.0,
        conductivity: 1.0,
    };
    let tc = analytic::contact_temperature(b1, 1.0, b2, 0.0);
    let m = format!("sph.conductivity_mean=\"{mean}\"");
    let run = run_cpu("two-blocks", &[&m]);
    let st = &run.setup.state;
    let t = &run.result.temperatures;
    let reference = reference_field(&run);
    let (_, linf) = errors(t, &reference);
    let layer = |x: f64| -> f64 {
        let v: Vec<f64> = (0..st.len())
            .filter(|&i| (st.position[i][0] - x).abs() < 1e-9)
            .map(|i| t[i])
            .collect();
        assert!(!v.is_empty());
        v.iter().sum::<f64>() / v.len() as f64
    };
    let dx = 0.02;
    let hot = layer(-0.5 * dx) + 0.5 * (layer(-0.5 * dx) - layer(-1.5 * dx));
    println!("{mean}: contact {tc:.5}, measured {hot:.5}, profile Linf {linf:.3e}");
    (tc, hot, linf)
}

#[test]
fn two_blocks_hold_the_contact_temperature_with_harmonic_k() {
    // The hot side's gradient is gentle (its diffusion length is sqrt(10) times longer than
    // the cold side's), so a linear extrapolation of its first two layers is accurate: the
    // harmonic mean gives the contact temperature to 3e-4 of the temperature jump.
    let (tc, harmonic, linf_h) = contact("harmonic");
    assert!((harmonic - tc).abs() < 1e-3, "harmonic: {harmonic} vs {tc}");
    // The arithmetic mean makes the pairs across the interface conduct as k1 + k2 = 101
    // instead of the series value 4 k1 k2/(k1 + k2) = 3.96: measurably worse there.
    let (_, arithmetic, linf_a) = contact("arithmetic");
    assert!(
        (arithmetic - tc).abs() > 5.0 * (harmonic - tc).abs(),
        "arithmetic {arithmetic}, harmonic {harmonic}"
    );
    // The whole profile too; its largest error is on the cold side, where the erf profile
    // spans only 5 particles by t = 0.01.
    assert!(linf_h < 0.08, "harmonic profile Linf {linf_h}");
    assert!(
        linf_a > 1.5 * linf_h,
        "arithmetic {linf_a} vs harmonic {linf_h}"
    );
}

#[test]
fn gaussian_pulse_spreads_as_in_an_unbounded_body() {
    let run = run_cpu("gaussian", &[]);
    let reference = reference_field(&run);
    let (l2, linf) = errors(&run.result.temperatures, &reference);
    let peak = reference.iter().cloned().fold(0.0, f64::max);
    println!("gaussian: peak {peak:.4} L2 {l2:.3e} Linf {linf:.3e}");
    // sigma is only 2.5 dx, and the lattice interior feels 0.985 of the true Laplacian
    // (eta = 0.1 h): the peak, where curvature is largest, is off by 2.8% of itself.
    assert!(linf / peak < 0.04, "Linf {linf} vs peak {peak}");
    assert!(l2 / peak < 3e-3, "L2 {l2} vs peak {peak}");
    // Energy stays in the body (adiabatic faces, pulse far from them).
    assert!(run.result.summary.energy_error_relative < 1e-12);
}
