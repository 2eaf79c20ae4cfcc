//! The GPU backend against its CPU twin, pass by pass and whole runs, on lavapipe in CI.
//! Tolerances are those f32 allows against f64; each is stated and justified where used
//! (most come from `calor::check`, which `calor check` prints).

mod common;

use calor::backend::{Backend, Guard};
use calor::check::{power_tolerance, EPS32};
use calor::cpu::neighbours::counting_sort;
use calor::cpu::CpuBackend;
use calor::driver::{RunOptions, CHUNK_STEPS};
use calor::gpu::params::SortGrid;
use calor::gpu::{cell_sort, GpuBackend, GpuContext, GpuOptions};
use calor::scene::{SceneSource, ValidScene};
use calor::schedule::Schedule;
use calor::setup::{self, Setup};
use rand::{Rng, SeedableRng};

fn load(text: &str, overrides: &[String]) -> ValidScene {
    calor::scene::load(
        &SceneSource {
            label: "test".into(),
            stem: "test".into(),
            text: text.into(),
        },
        overrides,
    )
    .unwrap()
}

/// Three materials with different k, rho and c; a block of `counts` particles, spacing dx.
fn scene_text(counts: [usize; 3], dx: f64, density: &str, form: &str, extra: &str) -> String {
    let size = counts.map(|c| c as f64 * dx);
    format!(
        r#"
name = "cloud"
[time]
end = 1.0
[sph]
density = "{density}"
[heat]
form = "{form}"
[materials.a]
density = 1.0
specific_heat = 1.0
conductivity = 1.0
[materials.b]
density = 2.7
specific_heat = 0.9
conductivity = 20.0
[materials.c]
density = 0.8
specific_heat = 2.1
conductivity = 0.3
[[blocks]]
name = "block"
material = "a"
origin = [0.0, 0.0, 0.0]
size = [{}, {}, {}]
dx = {dx}
temperature = 0.0
{extra}
"#,
        size[0], size[1], size[2]
    )
}

/// Jitter by up to 30% of dx per axis, mix the three materials (and their h: 1.2, 1.3,
/// 1.5 dx) at random, and give random temperatures. Keeps indices, so sets stay valid.
fn disorder(scene: &ValidScene, s: &mut Setup, seed: u64) {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let st = &mut s.state;
    for i in 0..st.len() {
        let dx = st.spacing[i];
        for a in 0..3 {
            st.position[i][a] += 0.3 * dx * rng.random_range(-1.0..=1.0);
        }
        let m = rng.random_range(0..3usize);
        st.material[i] = m as u32;
        let mat = &scene.materials[m];
        st.mass[i] = mat.density * dx * dx * dx;
        st.density[i] = mat.density;
        st.h[i] = [1.2, 1.3, 1.5][m] * dx;
        st.temperature[i] = rng.random_range(0.0..1.0) + m as f64;
    }
}

/// A disordered cloud of exactly `n` particles with empty cells: a jittered, mixed lattice
/// cut to `n`, its upper half in x moved three cell widths away (a slab of empty cells).
fn cloud(n: usize, seed: u64, density: &str, form: &str) -> (ValidScene, Setup) {
    let side = (n as f64).cbrt().ceil().max(1.0) as usize;
    let dx = 0.01;
    let scene = load(&scene_text([side, side, side], dx, density, form, ""), &[]);
    let mut s = setup::build(&scene).unwrap();
    let st = &mut s.state;
    st.position.truncate(n);
    st.mass.truncate(n);
    st.density.truncate(n);
    st.temperature.truncate(n);
    st.material.truncate(n);
    st.h.truncate(n);
    st.spacing.truncate(n);
    st.block.truncate(n);
    disorder(&scene, &mut s, seed);
    let half = side as f64 * dx / 2.0;
    for p in &mut s.state.position {
        if p[0] > half {
            p[0] += 3.0 * 2.0 * 1.5 * dx;
        }
    }
    (scene, s)
}

fn gpu_of<'a>(ctx: &'a GpuContext, scene: &ValidScene, s: &Setup) -> GpuBackend<'a> {
    GpuBackend::new(
        ctx,
        scene,
        s,
        &Schedule::build(scene),
        &GpuOptions::default(),
    )
    .unwrap()
}

const SIZES: [usize; 5] = [1, 7, 255, 257, 4099];

/// The CPU's stable counting sort of the cells `grid` gives `pos` (f32, as the WGSL):
/// `(cells of each input, cell start table, sorted keys)`.
fn cpu_sort(grid: &SortGrid, pos: &[[f32; 4]]) -> (Vec<u32>, Vec<u32>, Vec<[u32; 2]>) {
    let cells: Vec<u32> = pos
        .iter()
        .map(|p| grid.cell_of([p[0], p[1], p[2]]))
        .collect();
    let (start, sorted) = counting_sort(&cells, grid.cells as usize);
    let keys = sorted.iter().map(|&i| [cells[i as usize], i]).collect();
    (cells, start, keys)
}

#[test]
fn sort_matches_cpu_counting_sort_exactly() {
    let Some(ctx) = common::gpu() else { return };
    for n in SIZES.into_iter().chain([100_000]) {
        let (scene, s) = cloud(n, n as u64, "rest", "on_the_fly");
        let gpu = gpu_of(ctx, &scene, &s);
        // The CPU's counting sort of the same f32 cell indices (cell_of mirrors the WGSL).
        let grid = cell_sort::grid(&s.state);
        let g = cell_sort::sort_grid(&grid, n as u32);
        assert_eq!(
            (g.dims_x, g.dims_y, g.dims_z, g.cells, g.inv_cell),
            (
                gpu.globals.dims_x,
                gpu.globals.dims_y,
                gpu.globals.dims_z,
                gpu.globals.cells,
                gpu.globals.inv_cell
            ),
            "the sort bins by the grid the passes search"
        );
        let pos: Vec<[f32; 4]> = s
            .state
            .position
            .iter()
            .map(|p| {
                let r = [0, 1, 2].map(|a| (p[a] - grid.origin[a]) as f32);
                [r[0], r[1], r[2], 0.0]
            })
            .collect();
        let (_, start, expect) = cpu_sort(&g, &pos);
        let sorted: Vec<u32> = expect.iter().map(|k| k[1]).collect();
        assert_eq!(gpu.order(), &sorted[..], "n = {n}: particle order");
        let table = gpu.cell_table().unwrap();
        let mut empty = 0;
        for c in 0..g.cells as usize {
            assert_eq!(table[c], [start[c], start[c + 1]], "n = {n}: cell {c}");
            empty += (start[c + 1] == start[c]) as usize;
        }
        if n >= 255 {
            assert!(empty > 0, "n = {n}: the cloud should have empty cells");
        }
        // The sort alone, three times in one submission (it reruns with no host step in
        // between): the same keys as the CPU's.
        let (keys, table) = cell_sort::sort_on_device(ctx, &pos, &[g], 3)
            .unwrap()
            .remove(0);
        assert_eq!(keys, expect, "n = {n}: sorted keys after three runs");
        assert_eq!(table, gpu.cell_table().unwrap(), "n = {n}: cell table");
        // Re-sorting particles already in cell order is the identity (what a re-sort after
        // a step that moved nothing across a cell face must give).
        let in_order: Vec<[f32; 4]> = sorted.iter().map(|&i| pos[i as usize]).collect();
        let (again, _) = cell_sort::sort_on_device(ctx, &in_order, &[g], 1)
            .unwrap()
            .remove(0);
        assert!(
            again.iter().enumerate().all(|(s, k)| k[1] == s as u32),
            "n = {n}: re-sorting a sorted cloud moved particles"
        );
    }
}

#[test]
fn sort_takes_its_grid_box_as_a_parameter() {
    let Some(ctx) = common::gpu() else { return };
    // Positions in the scene's own frame and a box that does not start at 0, with particles
    // outside it on both sides (they clamp into the edge cells, as on the CPU), then the
    // box moved by a third of a cell and narrowed: every case is the CPU's order exactly.
    let n = 3000;
    let (_, s) = cloud(n, 5, "rest", "on_the_fly");
    let pos: Vec<[f32; 4]> = s
        .state
        .position
        .iter()
        .map(|p| [p[0] as f32 - 0.37, p[1] as f32 + 1.25, p[2] as f32, 0.0])
        .collect();
    let base = SortGrid {
        lo_x: -0.36,
        lo_y: 1.26,
        lo_z: 0.013,
        inv_cell: 1.0 / 0.031,
        dims_x: 9,
        dims_y: 4,
        dims_z: 5,
        cells: 180,
        n: n as u32,
        ..Default::default()
    };
    let shifted = SortGrid {
        lo_x: base.lo_x + 0.01,
        dims_x: 5,
        cells: 100,
        ..base
    };
    // One sort object, rerun with each box (set on the device, nothing rebuilt).
    let results = cell_sort::sort_on_device(ctx, &pos, &[base, shifted, base], 2).unwrap();
    for (g, (keys, table)) in [base, shifted, base].into_iter().zip(results) {
        let (_, start, expect) = cpu_sort(&g, &pos);
        assert_eq!(keys, expect, "{g:?}");
        let want: Vec<[u32; 2]> = (0..g.cells as usize)
            .map(|c| [start[c], start[c + 1]])
            .collect();
        assert_eq!(table, want, "{g:?}");
        assert!(
            start.windows(2).any(|w| w[1] - w[0] > 20),
            "some cells should hold many particles (clamped)"
        );
    }
}

#[test]
fn resort_after_motion_is_the_cpus_sort_of_the_moved_cloud() {
    let Some(ctx) = common::gpu() else { return };
    for n in [1, 255, 4099] {
        let (_, s) = cloud(n, 7 + n as u64, "rest", "on_the_fly");
        let grid = cell_sort::grid(&s.state);
        let g = cell_sort::sort_grid(&grid, n as u32);
        let cell = 1.0 / g.inv_cell;
        let before: Vec<[f32; 4]> = s
            .state
            .position
            .iter()
            .map(|p| {
                let r = [0, 1, 2].map(|a| (p[a] - grid.origin[a]) as f32);
                [r[0], r[1], r[2], 0.0]
            })
            .collect();
        // Every particle moves by up to 1.5 cells per axis (many change cells, some leave the
        // box and clamp into its edge cells); w carries the scene index along.
        let mut rng = rand_pcg::Pcg64::seed_from_u64(n as u64);
        let after: Vec<[f32; 4]> = before
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let d = [0, 1, 2].map(|_| 1.5 * cell * rng.random_range(-1.0f32..=1.0));
                [p[0] + d[0], p[1] + d[1], p[2] + d[2], i as f32]
            })
            .collect();
        let (ids, pos, table) = cell_sort::resort_on_device(ctx, &before, &after, &g).unwrap();
        let (cells, start, expect) = cpu_sort(&g, &after);
        let sorted: Vec<u32> = expect.iter().map(|k| k[1]).collect();
        assert_eq!(ids, sorted, "n = {n}: ids after the re-sort");
        for (s, &i) in sorted.iter().enumerate() {
            assert_eq!(
                pos[s], after[i as usize],
                "n = {n}: position {s} moved with its id"
            );
        }
        let want: Vec<[u32; 2]> = (0..g.cells as usize)
            .map(|c| [start[c], start[c + 1]])
            .collect();
        assert_eq!(table, want, "n = {n}: cell table");
        // The motion did reorder: the first sort's order is not the second's.
        let (cells_before, _, first) = cpu_sort(&g, &before);
        let changed = (0..n).filter(|&i| cells[i] != cells_before[i]).count();
        if n > 1 {
            assert!(
                changed > n / 4,
                "n = {n}: only {changed} particles changed cells"
            );
            assert_ne!(first, expect);
        }
    }
}

#[test]
fn passes_match_cpu_on_disordered_clouds() {
    let Some(ctx) = common::gpu() else { return };
    for n in SIZES {
        for (density, form) in [("summation", "precomputed"), ("rest", "on_the_fly")] {
            let (scene, s) = cloud(n, 7 + n as u64, density, form);
            let r = calor::check::check_setup(&scene, s, 20, ctx, &GpuOptions::default()).unwrap();
            println!("n = {n}, {density}, {form}\n{}", r.table());
            assert!(r.ok(), "n = {n}, {density}, {form}:\n{}", r.table());
        }
    }
    // 1e5 particles, fewer steps (the CPU twin is the slow side here).
    let (scene, s) = cloud(100_000, 3, "summation", "on_the_fly");
    let r = calor::check::check_setup(&scene, s, 2, ctx, &GpuOptions::default()).unwrap();
    println!("{}", r.table());
    assert!(r.ok(), "n = 1e5:\n{}", r.table());
}

#[test]
fn forms_agree_bitwise_and_pair_conductances_are_symmetric() {
    let Some(ctx) = common::gpu() else { return };
    let (scene_p, s) = cloud(4099, 11, "summation", "precomputed");
    let (scene_f, _) = cloud(4099, 11, "summation", "on_the_fly");
    let mut pre = gpu_of(ctx, &scene_p, &s);
    let mut fly = gpu_of(ctx, &scene_f, &s);
    assert!(pre.precomputed() && !fly.precomputed());
    let a = pre.heat_power().unwrap();
    let b = fly.heat_power().unwrap();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    // g_ij and g_ji: the same bits (lower scene index first on both sides).
    let (start, index, g) = pre.conductance_table().unwrap().unwrap();
    let mut checked = 0;
    for i in 0..s.state.len() {
        for k in start[i] as usize..start[i + 1] as usize {
            let j = index[k] as usize;
            let back = (start[j] as usize..start[j + 1] as usize)
                .find(|&m| index[m] as usize == i)
                .expect("neighbour lists are symmetric");
            assert_eq!(g[k].to_bits(), g[back].to_bits(), "pair ({i}, {j})");
            checked += 1;
        }
    }
    assert!(checked > 100_000, "{checked} entries");
    // So the powers cancel to the f32 round-off of the per-particle sums: each P_i is a sum
    // of <= ~100 terms, off by <= 100 EPS32 of sum_j |g_ij dT| (bounded here by the sum of
    // |P_i| terms' magnitudes, computed on the device values).
    let t = pre.temperatures().unwrap();
    let order = pre.order().to_vec();
    let mut terms = 0.0;
    for i in 0..s.state.len() {
        for k in start[i] as usize..start[i + 1] as usize {
            let j = index[k] as usize;
            terms += (g[k] as f64 * (t[order[j] as usize] - t[order[i] as usize])).abs();
        }
    }
    let sum: f64 = a.iter().sum();
    assert!(
        sum.abs() <= 100.0 * EPS32 * terms,
        "sum P = {sum:e}, pair terms {terms:e}"
    );
}

#[test]
fn boundary_conditions_and_sources_match_cpu() {
    let Some(ctx) = common::gpu() else { return };
    let bcs = r#"
[[boundary]]
name = "held"
kind = "temperature"
select = { block = "block", face = "xmin" }
temperature = [[0.0, 1.0], [0.001, 3.0]]
[[boundary]]
name = "curve"
kind = "load_curve"
select = { block = "block", face = "xmax" }
temperature = [[0.0, 0.5], [0.002, -1.0]]
[[boundary]]
name = "flux"
kind = "flux"
select = { block = "block", face = "ymin" }
q = [[0.0, 10.0], [0.001, 40.0]]
[[boundary]]
name = "convection"
kind = "convection"
select = { block = "block", face = "ymax" }
h = 50.0
t_inf = 4.0
[[boundary]]
name = "radiation"
kind = "radiation"
select = { block = "block", face = "zmin" }
emissivity = 0.8
t_inf = 300.0
t_abs = 273.15
[[boundary]]
name = "source"
kind = "source"
select = { block = "block", min = [0.03, 0.03, 0.02], max = [0.07, 0.07, 0.05] }
power = [[0.0, 1000.0], [0.002, 0.0]]
"#;
    for (density, form) in [("rest", "precomputed"), ("summation", "on_the_fly")] {
        let scene = load(&scene_text([12, 10, 8], 0.01, density, form, bcs), &[]);
        let mut s = setup::build(&scene).unwrap();
        disorder(&scene, &mut s, 5);
        let r = calor::check::check_setup(&scene, s, 300, ctx, &GpuOptions::default()).unwrap();
        println!("{}", r.table());
        assert!(r.ok(), "{density}, {form}:\n{}", r.table());
        assert_eq!(
            r.rows
                .iter()
                .filter(|r| {
                    let pass = r.field.split(' ').next().unwrap_or("");
                    pass.ends_with("_boundary") || pass == "volumetric_source"
                })
                .count(),
            4,
            "one row per power condition"
        );
    }
}

/// Overrides that shorten a built-in scene to about `steps` steps.
fn shorten(name: &str, end: f64) -> Vec<String> {
    let text = calor::scene::builtin::get(name).unwrap().text;
    let mut o = vec![format!("time.end={end}"), "output.times=[]".to_string()];
    if text.contains("every") {
        o.push(format!("output.every={}", end / 2.0));
    }
    o
}

#[test]
fn every_builtin_scene_cpu_vs_gpu() {
    let Some(ctx) = common::gpu() else { return };
    for b in calor::scene::builtin::ALL {
        // The conduction scenes of static bodies (the moving scenes' CPU/GPU runs:
        // tests/motion.rs).
        if calor::load_scene(b.name, &[]).unwrap().moves() {
            continue;
        }
        // About 200 steps each (gaussian: its whole run, 19 steps).
        let end = match b.name {
            "gaussian" => 0.005,
            "two-blocks" => 0.0014,
            _ => 0.0034,
        };
        let scene = calor::load_scene(b.name, &shorten(b.name, end)).unwrap();
        let s = setup::build(&scene).unwrap();
        let schedule = Schedule::build(&scene);
        let dir = tempfile::tempdir().unwrap();
        let opts = |sub: &str| RunOptions {
            out_dir: dir.path().join(sub),
            progress: false,
            backend_choice: None,
        };
        let mut cpu = CpuBackend::new(&scene, s.clone(), &schedule);
        let sc = calor::driver::run(&scene, &s, &mut cpu, &opts("cpu"))
            .unwrap()
            .summary;
        let mut gpu = GpuBackend::new(ctx, &scene, &s, &schedule, &GpuOptions::default()).unwrap();
        let sg = calor::driver::run(&scene, &s, &mut gpu, &opts("gpu"))
            .unwrap()
            .summary;
        assert_eq!(sc.steps, sg.steps, "{}", b.name);
        assert!(sc.steps >= 19, "{}: {} steps", b.name, sc.steps);
        assert_eq!(sg.backend, "gpu");
        assert!(sg.adapter.is_some() && sg.gpu_bytes.unwrap() > 0);
        for f in ["final.csv", "probes.csv", "summary.json"] {
            assert!(dir.path().join("gpu").join(f).exists(), "{}: {f}", b.name);
        }
        // Temperatures: the error of the change T(N) - T(0) stays within a few times the
        // power tolerance (check::check's reasoning); plus the f32 rounding of the
        // initial T the GPU starts from (EPS32 of max |T|, two-float, so ~EPS32^2: the
        // 4 EPS32 term is margin for the f32 inputs of the power conditions).
        let tc = cpu.temperatures().unwrap();
        let tg = gpu.temperatures().unwrap();
        let t0 = &s.state.temperature;
        let change = tc
            .iter()
            .zip(t0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let t_max = tc.iter().map(|t| t.abs()).fold(0.0, f64::max);
        let diff = tc
            .iter()
            .zip(&tg)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let tol = 4.0 * power_tolerance(&s.state) * change + 4.0 * EPS32 * t_max;
        println!(
            "{}: {} steps, max |dT| = {diff:.3e} (tolerance {tol:.3e}), GPU energy error {:.2e}",
            b.name, sg.steps, sg.energy_error_relative
        );
        assert!(
            diff <= tol,
            "{}: max |T_cpu - T_gpu| = {diff:e} > {tol:e}",
            b.name
        );
        // The heat each condition put in, same reasoning, relative to the energy in.
        for (a, c) in sc.boundaries.iter().zip(&sg.boundaries) {
            let rel = (a.energy_in - c.energy_in).abs() / a.energy_in.abs().max(f64::MIN_POSITIVE);
            assert!(
                rel <= 4.0 * power_tolerance(&s.state),
                "{}: {} energy in {rel:e}",
                b.name,
                a.name
            );
        }
        // The GPU's own energy balance (two-float bookkeeping): as tight as the CPU's
        // f64 one is not possible; f32 round-off of the power sums, 1e-6.
        assert!(
            sg.energy_error_relative <= 1e-6,
            "{}: {:e}",
            b.name,
            sg.energy_error_relative
        );
    }
}

#[test]
fn gpu_results_are_bit_identical_run_after_run() {
    let Some(ctx) = common::gpu() else { return };
    let (scene, s) = cloud(4099, 21, "summation", "precomputed");
    let run = |opts: &GpuOptions| {
        let mut g = GpuBackend::new(ctx, &scene, &s, &Schedule::build(&scene), opts).unwrap();
        let dt = g.stable_dt(0.1).unwrap();
        // More than one submission (CHUNK_STEPS per advance).
        g.advance(0.0, dt, CHUNK_STEPS + 44, &Guard { bounds: None })
            .unwrap();
        let t: Vec<u64> = g
            .temperatures()
            .unwrap()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        (t, g.energy().unwrap().to_bits(), g.order().to_vec())
    };
    let a = run(&GpuOptions::default());
    let b = run(&GpuOptions::default());
    assert!(a == b, "two runs differ");
    // Dispatches laid out as 2-D grids (3 workgroups per row) give the same bits.
    let c = run(&GpuOptions {
        max_groups_per_dim: Some(3),
        ..Default::default()
    });
    assert!(a == c, "the 2-D dispatch layout changes the results");
}

#[test]
fn isolated_body_conserves_energy_over_1e4_steps() {
    let Some(ctx) = common::gpu() else { return };
    // The noise scene on 8^3 particles: no conditions, free faces.
    // (Its probe at 0.105 lies outside the smaller cube.)
    let scene = calor::load_scene(
        "noise",
        &[
            "blocks.0.size=[0.08, 0.08, 0.08]".to_string(),
            "probes=[]".to_string(),
        ],
    )
    .unwrap();
    let s = setup::build(&scene).unwrap();
    let mut gpu = gpu_of(ctx, &scene, &s);
    let dt = gpu.stable_dt(scene.c_th).unwrap();
    let e0 = gpu.energy().unwrap();
    // No conditions: the watchdog's bounds do not widen with time.
    let guard =
        calor::driver::Watchdog::new(&scene, &s, &s.state.temperature, gpu.epsilon()).guard(0.0);
    let steps = 10_000;
    let mut done = 0;
    while done < steps {
        let k = CHUNK_STEPS.min(steps - done);
        assert!(gpu
            .advance(done as f64 * dt, dt, k, &guard)
            .unwrap()
            .is_none());
        done += k;
    }
    let e1 = gpu.energy().unwrap();
    let drift = (e1 - e0).abs() / e0.abs();
    // What f32 allows: the pair terms cancel exactly in pairs (symmetric g, checked
    // bitwise above), so E changes only by the f32 round-off of each P_i's sum and of the
    // increment dt P_i / (m_i c_i) (relative EPS32 of the heat moved per step); the
    // two-float T keeps every increment. Over 1e4 steps of heat moved well below E per
    // step that is far below the 1e4 EPS32 = 6e-4 a plain f32 T would allow; 1e-6 holds
    // with margin (measured: printed).
    println!("isolated body: |E(1e4) - E(0)| / E(0) = {drift:.3e} over {steps} steps");
    assert!(drift <= 1e-6, "drift {drift:e}");
}

#[test]
fn held_slab_books_balance_over_1e5_steps_of_flow_through() {
    let Some(ctx) = common::gpu() else { return };
    // A slab 10 x 2 x 2 particles held at T = 1 at xmin and T = 0 at xmax: after the
    // transient the same heat flows in at one end and out at the other every step, so the
    // body's energy stays put while both books grow without bound. 1e5 steps at C_th = 0.3.
    let text = r#"
name = "flow-through"
[time]
end = 20.0
c_th = 0.3
[materials.m]
density = 1.0
specific_heat = 1.0
conductivity = 1.0
[[blocks]]
name = "slab"
material = "m"
origin = [0.0, 0.0, 0.0]
size = [0.2, 0.04, 0.04]
dx = 0.02
[[boundary]]
kind = "temperature"
select = { block = "slab", face = "xmin" }
temperature = 1.0
[[boundary]]
kind = "temperature"
select = { block = "slab", face = "xmax" }
temperature = 0.0
[output]
every = 1.0
"#;
    let scene = load(text, &[]);
    let s = setup::build(&scene).unwrap();
    let mut gpu = gpu_of(ctx, &scene, &s);
    let dir = tempfile::tempdir().unwrap();
    let summary = calor::driver::run(
        &scene,
        &s,
        &mut gpu,
        &RunOptions {
            out_dir: dir.path().to_path_buf(),
            progress: false,
            backend_choice: None,
        },
    )
    .unwrap()
    .summary;
    assert!(summary.steps >= 98_000, "{} steps", summary.steps);
    // At every output time the books balance to 1e-6 of the heat that has passed through
    // (sum of |heat in| per condition: a lower bound of the gross). Before the device books
    // were folded into f64 on the host each chunk, a per-entry accumulator past 2^-10 kept
    // only ~2e-4 of each step's heat: 1.65e-6 at t = 2, growing; now 1e-8 (printed).
    let e0 = summary.energy_history[0].thermal_energy;
    let mut worst: f64 = 0.0;
    for row in &summary.energy_history[1..] {
        let net: f64 = row.heat_in.iter().sum();
        let passed: f64 = row.heat_in.iter().map(|e| e.abs()).sum();
        let err = (row.thermal_energy - e0 - net).abs() / passed;
        worst = worst.max(err);
    }
    println!(
        "flow-through: {} steps, worst balance {worst:.2e} of the heat passed, energy_error_relative {:.2e}, gross {:.4e}",
        summary.steps, summary.energy_error_relative, summary.energy_gross
    );
    assert!(worst <= 1e-6, "balance {worst:e}");
    assert!(summary.energy_error_relative <= 1e-6);
    // The heat that passed through: in at one end, out at the other, at the steady rate
    // (the CPU's, 4.963e-3, to f32 round-off).
    let b = &summary.boundaries;
    assert!((b[0].heat_rate + b[1].heat_rate).abs() <= 1e-6 * b[0].heat_rate);
    assert!(
        summary.energy_gross >= 0.19,
        "gross {}",
        summary.energy_gross
    );
    let cpu = calor::run_cpu(
        &load(text, &["time.end=2.0".into()]),
        &RunOptions {
            out_dir: dir.path().join("cpu"),
            progress: false,
            backend_choice: None,
        },
    )
    .unwrap()
    .summary;
    let rate = cpu.boundaries[0].heat_rate;
    assert!(
        (b[0].heat_rate / rate - 1.0).abs() < 1e-5,
        "{} vs {rate}",
        b[0].heat_rate
    );
}

#[test]
fn flux_bar_gains_q_a_t() {
    let Some(ctx) = common::gpu() else { return };
    // bar-flux at dx = 0.02 (5 x 5 x 50 particles), its whole run to t = 0.1.
    let scene = calor::load_scene("bar-flux", &["blocks.0.dx=0.02".to_string()]).unwrap();
    let s = setup::build(&scene).unwrap();
    let mut gpu = gpu_of(ctx, &scene, &s);
    let dir = tempfile::tempdir().unwrap();
    let summary = calor::driver::run(
        &scene,
        &s,
        &mut gpu,
        &RunOptions {
            out_dir: dir.path().to_path_buf(),
            progress: false,
            backend_choice: None,
        },
    )
    .unwrap()
    .summary;
    let q_a_t = calor::physics::analytic::flux_energy(1.0, 0.1 * 0.1, scene.end_time);
    let gained = summary.energy_final - summary.energy_initial;
    let rel = (gained - q_a_t).abs() / q_a_t;
    let rel_in = (summary.energy_boundary_in - q_a_t).abs() / q_a_t;
    println!(
        "flux bar: {} steps, gained {gained:.9e}, q A t = {q_a_t:.9e}, rel {rel:.2e}, booked {rel_in:.2e}",
        summary.steps
    );
    assert!(summary.steps > 1000);
    assert!(rel <= 1e-5, "energy gained off by {rel:e}");
    assert!(rel_in <= 1e-5, "energy booked off by {rel_in:e}");
}

#[test]
fn a_scene_too_big_for_the_device_is_a_clear_error() {
    let Some(ctx) = common::gpu() else { return };
    // 1e6 particles with the precomputed table: ~300 MB of conductances, beyond lavapipe's
    // 128 MiB storage binding (and most devices' limits are checked the same way).
    let limit = ctx.limits().max_storage_buffer_binding_size;
    let side = 100usize;
    let scene = load(&scene_text([side; 3], 0.01, "rest", "precomputed", ""), &[]);
    let need = (side.pow(3) as f64 * calor::schedule::lattice_neighbours(1.3) * 4.0) as u64;
    if need <= limit {
        eprintln!("device allows {limit} bytes per binding; the table fits, nothing to check");
        return;
    }
    let s = setup::build(&scene).unwrap();
    let err = GpuBackend::new(
        ctx,
        &scene,
        &s,
        &Schedule::build(&scene),
        &GpuOptions::default(),
    )
    .err()
    .expect("must not fit");
    let msg = err.to_string();
    assert!(
        msg.contains("bytes") && msg.contains("allows") && msg.contains(&limit.to_string()),
        "{msg}"
    );
}

#[test]
#[ignore = "1e6 particles, on-the-fly form: about 2.5 minutes on lavapipe (2 cores)"]
fn a_million_particles_on_lavapipe() {
    let Some(ctx) = common::gpu() else { return };
    let scene = load(
        &scene_text(
            [100; 3],
            0.01,
            "rest",
            "on_the_fly",
            r#"
[[initial]]
kind = "uniform"
temperature = 1.0
[[initial]]
kind = "noise"
amplitude = 0.5
seed = 3
"#,
        ),
        &[],
    );
    let s = setup::build(&scene).unwrap();
    let mut gpu = gpu_of(ctx, &scene, &s);
    let dt = gpu.stable_dt(0.1).unwrap();
    let e0 = gpu.energy().unwrap();
    let t = std::time::Instant::now();
    let steps = 20;
    assert!(gpu
        .advance(
            0.0,
            dt,
            steps,
            &Guard {
                bounds: Some((0.5 - 1e-4, 1.5 + 1e-4))
            }
        )
        .unwrap()
        .is_none());
    let secs = t.elapsed().as_secs_f64();
    let e1 = gpu.energy().unwrap();
    println!(
        "1e6 particles: {steps} steps in {secs:.2} s = {:.3e} particle-steps/s, {} MiB on the device, energy drift {:.2e}",
        1e6 * steps as f64 / secs,
        gpu.gpu_bytes() >> 20,
        ((e1 - e0) / e0).abs()
    );
    assert!(((e1 - e0) / e0).abs() <= 1e-6);
}

#[test]
fn guard_trips_at_the_cpus_step_and_keeps_the_last_good_state() {
    let Some(ctx) = common::gpu() else { return };
    // The Gaussian pulse at C_th = 0.5, past forward Euler's limit (~0.33): the shortest
    // modes grow every step and leave the maximum-principle bounds after a few (mid-chunk,
    // so the GPU's step-by-step replay is what finds the step).
    let scene = calor::load_scene(
        "gaussian",
        &[
            "time.c_th=0.5".to_string(),
            "time.end=0.05".to_string(),
            "blocks.0.dx=0.08".to_string(),
        ],
    )
    .unwrap();
    let s = setup::build(&scene).unwrap();
    let schedule = Schedule::build(&scene);
    let dir = tempfile::tempdir().unwrap();
    let opts = |sub: &str| RunOptions {
        out_dir: dir.path().join(sub),
        progress: false,
        backend_choice: None,
    };
    let step_of = |e: calor::Error| match e {
        calor::Error::Unstable { step, .. } => step,
        other => panic!("expected an instability, got {other}"),
    };
    let mut cpu = CpuBackend::new(&scene, s.clone(), &schedule);
    let cpu_step = step_of(calor::driver::run(&scene, &s, &mut cpu, &opts("cpu")).unwrap_err());
    let mut gpu = gpu_of(ctx, &scene, &s);
    let gpu_step = step_of(calor::driver::run(&scene, &s, &mut gpu, &opts("gpu")).unwrap_err());
    // The growth is exponential, so f32 against f64 crosses the bound at the same step, or
    // one off when a value lands within round-off of it.
    assert!(cpu_step > 1 && cpu_step < 200, "cpu step {cpu_step}");
    assert!(
        cpu_step.abs_diff(gpu_step) <= 1,
        "cpu {cpu_step}, gpu {gpu_step}"
    );
    // The GPU kept the last good state: every temperature within the guard's bounds.
    let bounds = calor::driver::Watchdog::new(&scene, &s, &s.state.temperature, gpu.epsilon())
        .guard(scene.end_time)
        .bounds
        .unwrap();
    let t = gpu.temperatures().unwrap();
    assert!(t.iter().all(|&x| x >= bounds.0 && x <= bounds.1));
}

#[test]
fn on_the_fly_form_keeps_at_most_64_bytes_per_particle() {
    let Some(ctx) = common::gpu() else { return };
    // 1e5 particles (fixed-size buffers such as the step records are then ~1 B/particle):
    // positions 16, materials 16, two-float T 8, power 4, held 4, order 4, guard backup 8,
    // the cell table and reduction partials; the sort's and the neighbour count's buffers
    // are freed after setup.
    let scene = load(
        &scene_text([46; 3], 1.0 / 46.0, "rest", "on_the_fly", ""),
        &[],
    );
    let s = setup::build(&scene).unwrap();
    let n = s.state.len();
    let gpu = gpu_of(ctx, &scene, &s);
    assert!(!gpu.precomputed());
    let per = gpu.gpu_bytes() as f64 / n as f64;
    println!("on_the_fly, {n} particles: {per:.2} bytes/particle resident");
    assert!(per <= 64.0, "{per:.2} bytes/particle");
    assert!(
        per >= 60.0,
        "{per:.2} bytes/particle: some resident field is not counted"
    );
}
