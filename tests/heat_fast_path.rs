//! The CPU heat pass's fast paths (one h: the pair weight's constants hoisted out of the pair
//! loop; one conductivity: `K_ij` one number) against its general path (per-pair h and
//! `K_ij`), and the division-free pair weight against eq 11 written with `Kernel::f` as it
//! stood before, on jittered two-material clouds. The stored-weight form and the once-per-pair
//! form on linked lists (`Neighbours::link`) must keep giving the same bits as the on-the-fly
//! form.

use calor::cpu::heat::{
    heat_exchange, heat_exchange_general, heat_exchange_precomputed, Conductances,
};
use calor::cpu::Neighbours;
use calor::physics::heat::{ConductivityMean, HeatParams};
use calor::physics::Kernel;
use calor::scene::Material;
use calor::setup::{dist2, Setup};
use rand::{Rng, SeedableRng};

mod common;

/// An 8^3 lattice (dx 0.1), jittered by up to 30% of dx per axis, each particle of material
/// 0 or 1 at random (rho 1 / 2.7, k `k0` / `k1`), random temperatures; every h = 1.3 dx.
fn cloud(k0: f64, k1: f64, seed: u64) -> Setup {
    let text = format!(
        "{}\n[materials.b]\ndensity = 2.7\nspecific_heat = 0.9\nconductivity = {k1}\n",
        common::cube_scene(0.8, 0.1, 1.0, 1.0, k0, 0.0, 1.0)
    );
    let scene = common::scene_from("cloud", &text);
    let mut s = calor::setup::build(&scene).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let st = &mut s.state;
    for i in 0..st.len() {
        let dx = st.spacing[i];
        for a in 0..3 {
            st.position[i][a] += 0.3 * dx * rng.random_range(-1.0..=1.0);
        }
        let m = rng.random_range(0..2usize);
        st.material[i] = m as u32;
        st.density[i] = s.materials[m].density;
        st.mass[i] = st.density[i] * dx * dx * dx;
        st.temperature[i] = rng.random_range(0.0..1.0) + m as f64;
    }
    s
}

/// The largest `|a_i - b_i|` over the largest `|b_i|`.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn params(kernel: Kernel, mean: ConductivityMean) -> HeatParams {
    HeatParams {
        kernel,
        mean,
        eta_over_h: 0.1,
    }
}

/// Eq 11 as it was written before the fast paths: `g_ij = V_i V_j K_ij (-r^2 F) / (r^2 +
/// eta^2)` with `F` from `Kernel::f` (a division per branch) and `q = r / h`.
fn eq11_with_kernel_f(s: &Setup, nb: &Neighbours, p: &HeatParams) -> Vec<f64> {
    let st = &s.state;
    let k = |i: usize| -> f64 {
        let m: &Material = &s.materials[st.material[i] as usize];
        m.conductivity
    };
    (0..st.len())
        .map(|i| {
            nb.of(i)
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    let (lo, hi) = if i < j { (i, j) } else { (j, i) };
                    let h = 0.5 * (st.h[lo] + st.h[hi]);
                    let r2 = dist2(st.position[lo], st.position[hi]);
                    let eta2 = p.eta_over_h * p.eta_over_h * h * h;
                    let shape = -r2 * p.kernel.f(r2.sqrt(), h) / (r2 + eta2);
                    let g = st.volume(lo) * st.volume(hi) * p.mean.pair(k(lo), k(hi)) * shape;
                    g * (st.temperature[j] - st.temperature[i])
                })
                .sum()
        })
        .collect()
}

fn powers(s: &Setup, p: &HeatParams) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let st = &s.state;
    let nb = Neighbours::build(st);
    let mut fast = vec![0.0; st.len()];
    heat_exchange(st, &s.materials, &nb, p, &mut fast);
    let mut general = vec![0.0; st.len()];
    heat_exchange_general(st, &s.materials, &nb, p, &mut general);
    // Linked lists: each pair's conductance once, read from both sides; the same bits.
    let mut linked_nb = nb.clone();
    linked_nb.link();
    assert!(linked_nb.linked());
    let mut linked = vec![0.0; st.len()];
    heat_exchange(st, &s.materials, &linked_nb, p, &mut linked);
    assert_eq!(fast, linked, "the linked lists give other bits");
    let c = Conductances::build(st, &s.materials, &nb, p);
    let mut stored = vec![0.0; st.len()];
    heat_exchange_precomputed(st, &nb, &c, &mut stored);
    (fast, general, stored, eq11_with_kernel_f(s, &nb, p))
}

#[test]
fn fast_paths_equal_the_general_path_on_jittered_two_material_clouds() {
    // k 1 and 20: one h, per-pair K_ij (harmonic and arithmetic); k 3 and 3: one h and one K.
    for (k0, k1) in [(1.0, 20.0), (3.0, 3.0)] {
        let s = cloud(k0, k1, 7);
        for kernel in [Kernel::Cubic, Kernel::Wendland] {
            for mean in [ConductivityMean::Harmonic, ConductivityMean::Arithmetic] {
                let p = params(kernel, mean);
                let (fast, general, stored, before) = powers(&s, &p);
                let d = relative(&fast, &general);
                let e = relative(&fast, &before);
                println!(
                    "k {k0}/{k1} {} {}: fast vs general {d:.1e}, vs eq 11 with Kernel::f {e:.1e}",
                    kernel.name(),
                    mean.name()
                );
                assert!(d <= 1e-13, "fast vs general path: {d:e}");
                assert!(e <= 1e-12, "vs the operator written with Kernel::f: {e:e}");
                assert_eq!(fast, stored, "the stored weights give other bits");
                assert!(fast.iter().any(|&x| x.abs() > 0.0));
            }
        }
    }
}

#[test]
fn mixed_smoothing_lengths_take_the_general_path_with_the_same_result() {
    // h varies (1.2 and 1.5 dx by material): no fast path applies, and the result is eq 11.
    let mut s = cloud(1.0, 20.0, 11);
    for i in 0..s.state.len() {
        s.state.h[i] = [1.2, 1.5][s.state.material[i] as usize] * s.state.spacing[i];
    }
    let p = params(Kernel::Cubic, ConductivityMean::Harmonic);
    let (fast, general, stored, before) = powers(&s, &p);
    assert_eq!(fast, general);
    assert_eq!(fast, stored);
    let e = relative(&fast, &before);
    println!("mixed h: vs eq 11 with Kernel::f {e:.1e}");
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn heat_pass_is_bit_identical_across_thread_counts() {
    let s = cloud(1.0, 20.0, 3);
    let p = params(Kernel::Cubic, ConductivityMean::Harmonic);
    let mut nb = Neighbours::build(&s.state);
    nb.link();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut out = vec![0.0; s.state.len()];
        pool.install(|| heat_exchange(&s.state, &s.materials, &nb, &p, &mut out));
        out
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}

#[test]
fn neighbour_lists_equal_a_brute_force_search() {
    // Mixed h (the general support test) and one h (the one-number support), on a jittered
    // cloud whose upper half in x is moved away (empty cells, a wide grid), and on a cloud far
    // from the origin (the cell margin against rounding).
    for (mixed, shift) in [(true, 0.0), (false, 0.0), (false, 1e4)] {
        let mut s = cloud(1.0, 20.0, 5);
        let st = &mut s.state;
        for i in 0..st.len() {
            if mixed {
                st.h[i] = [1.2, 1.5][st.material[i] as usize] * st.spacing[i];
            }
            if st.position[i][0] > 0.4 {
                st.position[i][0] += 0.7;
            }
            for a in 0..3 {
                st.position[i][a] += shift;
            }
        }
        let nb = Neighbours::build(st);
        let mut pairs = 0;
        for i in 0..st.len() {
            let brute: Vec<u32> = (0..st.len())
                .filter(|&j| {
                    let s = 2.0 * 0.5 * (st.h[i] + st.h[j]);
                    j != i && dist2(st.position[i], st.position[j]) < s * s
                })
                .map(|j| j as u32)
                .collect();
            assert_eq!(
                nb.of(i),
                &brute[..],
                "particle {i} (mixed h {mixed}, shift {shift})"
            );
            pairs += brute.len();
        }
        assert_eq!(nb.pairs(), pairs);
        assert!(pairs > 20 * st.len(), "{pairs} pairs");
    }
}
