//! Periodic axes (`mechanics.domain.periodic`, docs/physics.md "Periodic axes"): the CPU
//! neighbour search and every pair pass through the minimum image, against the infinite
//! lattice, a brute-force search, the equilibrium of a uniform stress and the closed-form decay
//! of a periodic temperature sinusoid.

mod common;

use std::f64::consts::PI;

use calor::cpu::heat::heat_exchange;
use calor::cpu::Neighbours;
use calor::effects::force::cpu::force;
use calor::effects::motion_fields::{MotionFields, MotionMaterial, MotionParams};
use calor::physics::heat::{
    lattice_constant, pair_conductance, ConductivityMean, HeatParams, PairSide,
};
use calor::physics::material::Elastic;
use calor::physics::periodic::Periodic;
use calor::physics::Kernel;
use calor::setup::State;
use rand::{Rng, SeedableRng};

const H_OVER_DX: f64 = 1.3;

/// A lattice block of `n` particles of spacing `dx` from the origin, each coordinate jittered
/// by up to `jitter dx`, periodic along `axes` with the block as the period.
fn block(n: [usize; 3], dx: f64, jitter: f64, axes: [bool; 3], seed: u64) -> State {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let rho = 7850.0;
    let mut s = State::default();
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p = [x, y, z]
                    .map(|k| (k as f64 + 0.5) * dx + jitter * dx * rng.random_range(-1.0..=1.0));
                s.position.push(p);
                s.velocity.push([0.0; 3]);
                s.mass.push(rho * dx * dx * dx);
                s.density.push(rho);
                s.temperature.push(0.0);
                s.material.push(0);
                s.h.push(H_OVER_DX * dx);
                s.spacing.push(dx);
                s.block.push(0);
            }
        }
    }
    let size = n.map(|k| k as f64 * dx);
    s.periodic = Periodic::new([0.0; 3], size, axes);
    s
}

/// The offsets `o != 0` of the infinite lattice within the support `2h`.
fn lattice_offsets(dx: f64, h: f64) -> Vec<[f64; 3]> {
    let reach = (Kernel::SUPPORT * h / dx).ceil() as i32;
    let mut out = Vec::new();
    for z in -reach..=reach {
        for y in -reach..=reach {
            for x in -reach..=reach {
                let o = [x, y, z].map(|k| k as f64 * dx);
                let r2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
                if r2 > 0.0 && r2 < (Kernel::SUPPORT * h).powi(2) {
                    out.push(o);
                }
            }
        }
    }
    out
}

#[test]
fn a_periodic_lattice_has_the_infinite_lattice_neighbours_and_kernel_sum_everywhere() {
    let dx = 0.01;
    let h = H_OVER_DX * dx;
    // 8 x 7 x 6 periods: 6, 5 and 4 grid cells of half the support, so the neighbour windows
    // wrap in two runs (x), cover the whole axis exactly once (y, 5 = 2 x 2 + 1 cells) and
    // would visit a cell twice without care (z, 4 cells).
    let mut state = block([8, 7, 6], dx, 0.0, [true; 3], 1);
    // Stored positions are not wrapped: whole periods away must change nothing.
    for (i, p) in state.position.iter_mut().enumerate() {
        p[0] += [0.0, 0.08, -0.16][i % 3];
        p[2] += [0.0, -0.06, 0.12, 0.06][i % 4];
    }
    let nb = Neighbours::build(&state);
    let offsets = lattice_offsets(dx, h);
    let m = state.mass[0];
    let want_sum = m * Kernel::Cubic.w(0.0, h)
        + offsets
            .iter()
            .map(|o| m * Kernel::Cubic.w((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt(), h))
            .sum::<f64>();
    let mut worst = 0.0f64;
    for i in 0..state.len() {
        assert_eq!(
            nb.of(i).len(),
            offsets.len(),
            "particle {i}: {} neighbours, the infinite lattice has {}",
            nb.of(i).len(),
            offsets.len()
        );
        let sum = m * Kernel::Cubic.w(0.0, h)
            + nb.of(i)
                .iter()
                .map(|&j| {
                    let r = state
                        .periodic
                        .dist2(state.position[i], state.position[j as usize])
                        .sqrt();
                    m * Kernel::Cubic.w(r, h)
                })
                .sum::<f64>();
        worst = worst.max((sum - want_sum).abs() / want_sum);
    }
    eprintln!(
        "{} neighbours at each of {} particles; kernel sum {want_sum:.6} (rho0 7850), worst relative difference {worst:.1e}",
        offsets.len(),
        state.len()
    );
    assert!(worst < 1e-12, "{worst:e}");
    // The same lattice without periodic axes: the faces lose neighbours (the test can fail).
    state.periodic = Periodic::NONE;
    let open = Neighbours::build(&block([8, 7, 6], dx, 0.0, [false; 3], 1));
    assert!((0..state.len()).any(|i| open.of(i).len() < offsets.len()));
}

#[test]
fn periodic_neighbour_lists_are_the_brute_force_minimum_image_pairs() {
    let dx = 0.01;
    for (axes, seed) in [
        ([true; 3], 3),
        ([false, true, true], 4),
        ([true, false, false], 5),
    ] {
        let state = block([8, 7, 6], dx, 0.3, axes, seed);
        let nb = Neighbours::build(&state);
        let support2 = (Kernel::SUPPORT * H_OVER_DX * dx).powi(2);
        for i in 0..state.len() {
            let want: Vec<u32> = (0..state.len())
                .filter(|&j| {
                    j != i && state.periodic.dist2(state.position[i], state.position[j]) < support2
                })
                .map(|j| j as u32)
                .collect();
            assert_eq!(nb.of(i), &want[..], "particle {i}, periodic {axes:?}");
        }
    }
}

#[test]
fn a_uniform_stress_in_a_periodic_block_accelerates_nothing() {
    let dx = 0.01;
    let el = Elastic::from_youngs(2e11, 0.3);
    let materials = vec![MotionMaterial::new(Some(el), None)];
    let mut params = MotionParams::elastic(Kernel::Cubic);
    params.artificial_stress = 0.3;
    // Compressed by 0.1% (p = K 1e-3) and a uniform deviator of the same order.
    let stressed = |state: &State| {
        let mut f = MotionFields::new(state, vec![[0.0; 3]; state.len()]);
        let s = [2.0e7, -0.5e7, -1.5e7, 0.7e7, -0.3e7, 0.4e7];
        f.stress = vec![s; state.len()];
        let mut st = state.clone();
        for rho in &mut st.density {
            *rho *= 1.001;
        }
        (st, f)
    };
    let accel = |state: &State| {
        let (st, mut f) = stressed(state);
        force(&st, &mut f, &materials, &Neighbours::build(&st), &params);
        f.acceleration
    };
    // The scale: |sigma| / (rho h), the acceleration a stress of that size gives across a
    // free face.
    let scale = 2.0e7 / (7850.0 * H_OVER_DX * dx);
    let periodic = accel(&block([7, 7, 7], dx, 0.0, [true; 3], 1));
    let worst = periodic
        .iter()
        .map(|a| a.iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .fold(0.0f64, f64::max);
    let open = accel(&block([7, 7, 7], dx, 0.0, [false; 3], 1));
    let face = open
        .iter()
        .map(|a| a.iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .fold(0.0f64, f64::max);
    eprintln!(
        "uniform stress: max |a| periodic {:.2e} of |sigma|/(rho h); the same block with free faces {:.2e}",
        worst / scale,
        face / scale
    );
    assert!(worst < 1e-10 * scale, "{worst:e} vs scale {scale:e}");
    assert!(
        face > 0.1 * scale,
        "the free faces should accelerate: {face:e}"
    );
}

#[test]
fn a_periodic_temperature_sinusoid_decays_at_exp_minus_k2_d_t() {
    // A slab periodic in x (one wavelength, 40 particles) and in y, z (6 particles): the
    // temperature T0 + A sin(k x) of an infinite body, k = 2 pi / P.
    let dx = 0.01;
    let n = [40, 6, 6];
    let mut state = block(n, dx, 0.0, [true; 3], 1);
    let (rho, c, cond) = (7850.0, 460.0, 50.0);
    let materials = vec![calor::scene::Material {
        name: "steel".into(),
        density: rho,
        specific_heat: c,
        conductivity: cond,
        elastic: None,
        expansion: None,
    }];
    let params = HeatParams {
        kernel: Kernel::Cubic,
        mean: ConductivityMean::Harmonic,
        eta_over_h: 0.1,
    };
    let period = n[0] as f64 * dx;
    let k = 2.0 * PI / period;
    let d = cond / (rho * c);
    let (t0, amp) = (300.0, 10.0);
    let x0: Vec<f64> = state.position.iter().map(|p| p[0]).collect();
    for (t, &x) in state.temperature.iter_mut().zip(&x0) {
        *t = t0 + amp * (k * x).sin();
    }
    let nb = Neighbours::build(&state);
    let m = state.mass[0];
    // The infinite lattice's rate for this mode, from the pair conductance over the lattice
    // offsets: dT/dt = lambda (T - T0), lambda = sum_o g(o) (cos(k o_x) - 1) / (m c).
    let h = H_OVER_DX * dx;
    let side = PairSide {
        volume: dx * dx * dx,
        conductivity: cond,
        h,
    };
    let lambda = lattice_offsets(dx, h)
        .iter()
        .map(|o| {
            let r2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
            pair_conductance(&params, &side, &side, r2) * ((k * o[0]).cos() - 1.0)
        })
        .sum::<f64>()
        / (m * c);
    let mut power = vec![0.0; state.len()];
    heat_exchange(&state, &materials, &nb, &params, &mut power);
    let worst = (0..state.len())
        .map(|i| (power[i] / (m * c) - lambda * amp * (k * x0[i]).sin()).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "rate: lattice lambda {lambda:.6e} vs closed form -k^2 D {:.6e} ({:.2e}); worst particle off the lattice rate by {:.1e} of |lambda| A",
        -k * k * d,
        (lambda + k * k * d) / (k * k * d),
        worst / (lambda.abs() * amp)
    );
    assert!(worst < 1e-9 * lambda.abs() * amp, "{worst:e}");

    // The standard operator feels c_inf of the true Laplacian in a full lattice (the
    // interior lattice constant, 0.985 here; docs/physics.md "The corrected Laplacian"), and
    // the mode's dispersion adds O((kh)^2), (kh)^2 = 0.042: lambda = -k^2 D c_inf (1 + O(0.01)).
    let c_inf = lattice_constant(&params, H_OVER_DX);
    let rate = -k * k * d * c_inf;
    eprintln!(
        "c_inf {c_inf:.5}: lambda / (-k^2 D c_inf) - 1 = {:.2e}",
        lambda / rate - 1.0
    );
    assert!(
        (lambda / rate - 1.0).abs() < 0.005,
        "{lambda:e} vs {rate:e}"
    );

    // Integrate to half the amplitude (explicit Euler, 400 steps well inside the stable
    // step) and compare every particle with the closed form T0 + A exp(-k^2 D c_inf t) sin kx.
    let t_end = std::f64::consts::LN_2 / (k * k * d * c_inf);
    let steps = 400;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        heat_exchange(&state, &materials, &nb, &params, &mut power);
        for (t, p) in state.temperature.iter_mut().zip(&power) {
            *t += dt * p / (m * c);
        }
    }
    let decay = (rate * t_end).exp();
    let err = (0..state.len())
        .map(|i| (state.temperature[i] - t0 - amp * decay * (k * x0[i]).sin()).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "after t = {t_end:.4e} s: worst |T - closed form| {err:.3e} K of amplitude {:.3} K ({:.2e})",
        amp * decay,
        err / (amp * decay)
    );
    assert!(err < 0.005 * amp * decay, "{err:e}");
}

#[test]
fn a_period_within_twice_the_support_is_refused_naming_the_key_and_the_smallest_period() {
    let dir = tempfile::tempdir().unwrap();
    // dx 0.01, h 0.013, support 0.026: the period must exceed 0.052; 5 particles (0.05) do not.
    let (code, _, err) = common::calor_in(
        dir.path(),
        &[
            "run",
            "elastic-wave",
            "--out",
            "out",
            "--set",
            "blocks.0.size=[1.0, 0.05, 0.06]",
            "--set",
            "mechanics.domain.max=[1.1, 0.05, 0.06]",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mechanics.domain.periodic"), "{err}");
    assert!(
        err.contains("5.200000e-2"),
        "names the smallest period: {err}"
    );
    assert!(!dir.path().join("out").exists(), "nothing written");
    for (set, key) in [
        (
            "mechanics.domain.periodic=[\"w\"]",
            "mechanics.domain.periodic.0",
        ),
        (
            "mechanics.domain.periodic=[\"y\", \"y\"]",
            "mechanics.domain.periodic.1",
        ),
    ] {
        let args = ["run", "elastic-wave", "--out", "out", "--set", set];
        let (code, _, err) = common::calor_in(dir.path(), &args);
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(key), "{set}: {err}");
        assert!(!dir.path().join("out").exists(), "nothing written");
    }
}

/// `calor run` of a slab periodic in x, y and z whose particle list starts at
/// `T0 + A sin(k x)`, every particle held (`[[velocity]] kind = "fixed"`): final.csv's
/// `(x, temperature)` at `time.end`. The material is compliant (E = 1e-4 Pa) so the acoustic
/// step limit stays above the thermal one: only conduction runs.
fn periodic_slab(backend: &str, t_end: f64, dx: f64, n: [usize; 3], amp: f64) -> Vec<(f64, f64)> {
    let dir = tempfile::tempdir().unwrap();
    let period = n.map(|k| k as f64 * dx);
    let k = 2.0 * PI / period[0];
    let mut csv = String::from("x,y,z,volume,temperature\n");
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p = [x, y, z].map(|i| (i as f64 + 0.5) * dx);
                let t = 300.0 + amp * (k * p[0]).sin();
                csv += &format!(
                    "{:?},{:?},{:?},{:?},{t:?}\n",
                    p[0],
                    p[1],
                    p[2],
                    dx * dx * dx
                );
            }
        }
    }
    std::fs::write(dir.path().join("slab.csv"), csv).unwrap();
    let scene = format!(
        r#"name = "periodic-slab"
[time]
end = {t_end:?}
[materials.m]
density = 1000.0
specific_heat = 1000.0
conductivity = 1.0
youngs_modulus = 1.0e-4
poisson_ratio = 0.3
[[particles]]
name = "slab"
file = "slab.csv"
material = "m"
[mechanics]
domain = {{ min = [0.0, 0.0, 0.0], max = [{:?}, {:?}, {:?}], periodic = ["x", "y", "z"] }}
[[velocity]]
kind = "fixed"
select = {{ part = "slab" }}
"#,
        period[0], period[1], period[2]
    );
    std::fs::write(dir.path().join("slab.toml"), scene).unwrap();
    let args = ["run", "slab.toml", "--backend", backend, "--out", "out"];
    let (code, _, err) = common::calor_in(dir.path(), &args);
    assert_eq!(code, 0, "{backend}: {err}");
    let text = std::fs::read_to_string(dir.path().join("out/final.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cx, ct) = (col("x"), col("temperature"));
    lines
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect();
            (v[cx], v[ct])
        })
        .collect()
}

/// The periodic slab through the whole run on `backend` against the closed form
/// `T0 + A exp(-k^2 D c_inf t) sin(k x)` (c_inf as in the pass test above).
fn periodic_slab_decays(backend: &str) -> Vec<(f64, f64)> {
    let (dx, n, amp) = (0.01, [40, 6, 6], 10.0);
    let d = 1.0 / (1000.0 * 1000.0);
    let k = 2.0 * PI / (n[0] as f64 * dx);
    let params = HeatParams {
        kernel: Kernel::Cubic,
        mean: ConductivityMean::Harmonic,
        eta_over_h: 0.1,
    };
    let rate = -k * k * d * lattice_constant(&params, H_OVER_DX);
    let t_end = std::f64::consts::LN_2 / -rate;
    let out = periodic_slab(backend, t_end, dx, n, amp);
    let decay = (rate * t_end).exp();
    let err = out
        .iter()
        .map(|&(x, t)| (t - 300.0 - amp * decay * (k * x).sin()).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "{backend}: periodic slab at t = {t_end:.4e}: worst |T - closed form| {err:.3e} K of amplitude {:.3} K ({:.2e})",
        amp * decay,
        err / (amp * decay)
    );
    // The operator's (kh)^2 dispersion (0.32% of the rate) and forward Euler's step error
    // (about 0.15% here): both under 0.5% of the amplitude.
    assert!(err < 0.005 * amp * decay, "{backend}: {err:e}");
    out
}

#[test]
fn a_periodic_slab_run_decays_at_the_closed_form_cpu() {
    periodic_slab_decays("cpu");
}

#[test]
fn a_periodic_slab_run_decays_at_the_closed_form_gpu_as_on_the_cpu() {
    if common::gpu().is_none() {
        return;
    }
    let g = periodic_slab_decays("gpu");
    let c = periodic_slab_decays("cpu");
    let worst = g
        .iter()
        .zip(&c)
        .map(|(a, b)| {
            assert!((a.0 - b.0).abs() < 1e-6, "final.csv rows in the same order");
            (a.1 - b.1).abs()
        })
        .fold(0.0f64, f64::max);
    eprintln!("periodic slab: GPU vs CPU temperatures differ by at most {worst:.3e} K");
    // f32 conductances with two-float temperatures: 1e-4 of the 10 K amplitude.
    assert!(worst < 1e-3, "{worst:e}");
}
