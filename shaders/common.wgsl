// Shared by every particle pass (prepended to each pass source): the parameter structs, the
// dispatch index, the cell grid, the smoothing kernels and two-float sums.
// Rust mirrors: src/gpu/params.rs (structs), src/physics/kernel.rs (kernels).

// Threads per workgroup of every pass (src/gpu/buffers.rs WG).
const WG: u32 = 256u;
const PI: f32 = 3.14159265358979;

// Scene-wide constants, one uniform for every pass (Rust: gpu::params::Globals).
struct Globals {
    // Particles.
    n: u32,
    // Cells in the grid, dims_x * dims_y * dims_z.
    cells: u32,
    // 0: cubic spline, 1: Wendland C2 (physics::Kernel).
    kernel: u32,
    dims_x: u32,
    dims_y: u32,
    dims_z: u32,
    // 0: harmonic, 1: arithmetic (physics::heat::ConductivityMean).
    mean: u32,
    // 1 / cell side; positions are stored relative to the grid origin.
    inv_cell: f32,
    eta_over_h: f32,
    // Always 1.0: multiplying by a value the compiler cannot see keeps it from
    // reassociating the two-float sums below (which would cancel their error terms to 0).
    one: f32,
    // 1 / c_inf for the corrected Laplacian (physics::heat::lattice_constant), else 1.
    inv_c_inf: f32,
    // Lower corner of the cell grid in the positions' frame: 0 for static scenes (positions
    // are stored relative to the grid origin); a moving scene's neighbours pass rewrites it
    // (and dims, cells, inv_cell) on the device every step (shaders/neighbours.wgsl).
    lo_x: f32,
    lo_y: f32,
    lo_z: f32,
    // The period along each periodic axis of mechanics.domain, 0 along the others
    // (physics::periodic::Periodic): pair vectors are minimum images (min_image below) and
    // the grid bins positions wrapped into the period.
    period_x: f32,
    period_y: f32,
    period_z: f32,
    _pad0: u32,
}

// What one dispatch of a step needs (Rust: gpu::params::Step); bound with a dynamic offset,
// one record per step and boundary condition, so many steps fit one submission.
struct Step {
    dt: f32,
    // Curve value at this step's time (two floats: value + value_lo is the f64 value).
    value: f32,
    value_lo: f32,
    // Convection h_c, or emissivity * sigma_SB for radiation.
    coef: f32,
    t_abs: f32,
    // The boundary condition's entries: [first, first + count).
    first: u32,
    count: u32,
    // 0 flux, 1 convection, 2 radiation, 3 source, 4 prescribed temperature.
    kind: u32,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// (first, one past last) cell-order particle per cell, for the neighbour walk below.
@group(0) @binding(16) var<storage, read> cells: array<vec2<u32>>;

// Linear workgroup index of a 2-D dispatch (more than 65535 workgroups are laid out in rows).
fn group_index(wid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wid.x + wid.y * nwg.x;
}

fn thread_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return group_index(wid, nwg) * WG + lid;
}

fn periods() -> vec3<f32> {
    return vec3<f32>(globals.period_x, globals.period_y, globals.period_z);
}

// physics::periodic::Periodic::min_image: the pair vector d = x_i - x_j less the nearest
// whole number of periods along the periodic axes (the plain difference along the others).
// Every pair shader takes x_ij through this.
fn min_image(d: vec3<f32>) -> vec3<f32> {
    let p = periods();
    let on = p > vec3<f32>(0.0);
    let safe = select(vec3<f32>(1.0), p, on);
    return select(d, d - p * round(d / safe), on);
}

// A position relative to the grid's corner, wrapped into [0, P) along the periodic axes
// (physics::periodic::Periodic::wrap; the grid's corner is the domain's there).
fn wrap_in_grid(q: vec3<f32>) -> vec3<f32> {
    let p = periods();
    let on = p > vec3<f32>(0.0);
    let safe = select(vec3<f32>(1.0), p, on);
    return select(q, q - p * floor(q / safe), on);
}

// Integer cell coordinates of a position, clamped into the grid (mirrors
// cpu::neighbours::CellGrid::coord; Rust's f32 twin: gpu::params::SortGrid::cell_of). Along a
// periodic axis the last cell takes the rest of the period (grid::CellGrid::with_periodic).
fn cell_coord(p: vec3<f32>) -> vec3<u32> {
    let lo = vec3<f32>(globals.lo_x, globals.lo_y, globals.lo_z);
    let q = floor(max(wrap_in_grid(p - lo) * globals.inv_cell, vec3<f32>(0.0)));
    let dims = vec3<u32>(globals.dims_x, globals.dims_y, globals.dims_z);
    return min(vec3<u32>(q), dims - vec3<u32>(1u));
}

// Linear cell index, x fastest (CellGrid::index).
fn cell_index(c: vec3<u32>) -> u32 {
    return c.x + globals.dims_x * (c.y + globals.dims_y * c.z);
}

// The cell c + d (d in -1..=1) along an axis of `dim` cells, or -1: outside the grid, or
// along a periodic axis wrapped around, skipping an offset that reaches a cell already
// visited (a period of one or two cells), as the CPU's windows do.
fn walk_axis(c: u32, d: i32, dim: u32, periodic: bool) -> i32 {
    let n = i32(dim);
    let v = i32(c) + d;
    if (!periodic) {
        return select(v, -1, v < 0 || v >= n);
    }
    if ((n == 1 && d != 0) || (n == 2 && d == 1)) {
        return -1;
    }
    return (v + n) % n;
}

// Row q (0..18) of the 27 cells around cell c: for (dy, dz) = row q / 2, the cells
// (x - 1 ..= x + 1, y + dy, z + dz) clipped to the grid (or wrapped along a periodic axis),
// as (first, last) cell index, or 0xffffffff outside the grid. A row's cells are consecutive
// in the sort, so its particles are one contiguous range cells[first].x .. cells[last].y,
// visited in the same order as cell by cell. A row that wraps around a periodic x is two
// runs: q % 2 picks the run (q % 2 = 1 is empty otherwise).
fn neighbour_row(c: vec3<u32>, q: u32) -> vec2<u32> {
    let none = vec2<u32>(0xffffffffu);
    let r = q / 2u;
    let run = q % 2u;
    let y = walk_axis(c.y, i32(r % 3u) - 1, globals.dims_y, globals.period_y > 0.0);
    let z = walk_axis(c.z, i32(r / 3u) - 1, globals.dims_z, globals.period_z > 0.0);
    if (y < 0 || z < 0) {
        return none;
    }
    let nx = i32(globals.dims_x);
    var x0 = i32(c.x) - 1;
    var x1 = i32(c.x) + 1;
    if (globals.period_x > 0.0 && nx >= 3 && (x0 < 0 || x1 >= nx)) {
        // Wrapped: the run inside the grid, then the cell across the period's end.
        if (x0 < 0) {
            if (run == 0u) {
                x0 = 0;
            } else {
                x0 = nx - 1;
                x1 = nx - 1;
            }
        } else {
            if (run == 0u) {
                x1 = nx - 1;
            } else {
                x0 = 0;
                x1 = 0;
            }
        }
    } else {
        // Clipped (a periodic x of one or two cells: all of them, once).
        if (run == 1u) {
            return none;
        }
        x0 = max(x0, 0);
        x1 = min(x1, nx - 1);
    }
    let base = globals.dims_x * (u32(y) + globals.dims_y * u32(z));
    return vec2<u32>(base + u32(x0), base + u32(x1));
}

// The 27-cell neighbour walk, the one copy every particle pass uses:
//     var walk = neighbours_of(pi.xyz);
//     while (next_neighbour(&walk)) { let j = walk.j; ... }
// visits every cell-order particle of the 3 x 3 x 3 cells around the position's cell (the
// particle itself included: callers skip j == i), row by row in ascending index, so the
// order of every sum is fixed by the sort (deterministic, and the same in every pass).
struct NeighbourWalk {
    c: vec3<u32>,
    // Next row of neighbour_row to open.
    q: u32,
    // The current candidate, the next one of the open row, and the row's end.
    j: u32,
    next: u32,
    end: u32,
}

fn neighbours_of(p: vec3<f32>) -> NeighbourWalk {
    return NeighbourWalk(cell_coord(p), 0u, 0u, 0u, 0u);
}

fn next_neighbour(w: ptr<function, NeighbourWalk>) -> bool {
    while ((*w).next >= (*w).end && (*w).q < 18u) {
        let row = neighbour_row((*w).c, (*w).q);
        (*w).q += 1u;
        if (row.x != 0xffffffffu) {
            (*w).next = cells[row.x].x;
            (*w).end = cells[row.y].y;
        }
    }
    if ((*w).next < (*w).end) {
        (*w).j = (*w).next;
        (*w).next += 1u;
        return true;
    }
    return false;
}

// physics::kernel::pair_h: the pair's smoothing length, the mean.
fn pair_h(a: f32, b: f32) -> f32 {
    return 0.5 * (a + b);
}

// physics::kernel::Kernel::w, W(r, h), support 2h.
fn kernel_w(r: f32, h: f32) -> f32 {
    let q = r / h;
    if (globals.kernel == 0u) {
        let s = 1.0 / (PI * h * h * h);
        if (q < 1.0) {
            return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
        } else if (q < 2.0) {
            let t = 2.0 - q;
            return s * 0.25 * t * t * t;
        }
        return 0.0;
    }
    if (q < 2.0) {
        let s = 21.0 / (16.0 * PI * h * h * h);
        let t = 1.0 - 0.5 * q;
        return s * t * t * t * t * (2.0 * q + 1.0);
    }
    return 0.0;
}

// physics::kernel::Kernel::f, F = W'(r) / r <= 0, finite at r = 0.
fn kernel_f(r: f32, h: f32) -> f32 {
    let q = r / h;
    let h2 = h * h;
    if (globals.kernel == 0u) {
        let s = 1.0 / (PI * h * h2);
        if (q < 1.0) {
            return s * (-3.0 + 2.25 * q) / h2;
        } else if (q < 2.0) {
            let t = 2.0 - q;
            return -s * 0.75 * t * t / (h2 * q);
        }
        return 0.0;
    }
    if (q < 2.0) {
        let s = 21.0 / (16.0 * PI * h * h2);
        let t = 1.0 - 0.5 * q;
        return -5.0 * s * t * t * t / h2;
    }
    return 0.0;
}

// Two-float arithmetic (hi + lo, about 48 significant bits): temperatures and energy
// accumulators keep increments far below an f32 ulp, so the flux bar gains q A t to ~1e-7
// instead of losing them to rounding. Knuth's TwoSum uses additions only (no contraction);
// every intermediate goes through `* globals.one` so that a shader compiler allowed to
// reassociate (Mesa's is, for SPIR-V without NoContraction) cannot fold e = b - ((a + b) - a)
// to 0: measured on lavapipe, the plain form lost every lo part.
fn two_sum(a: f32, b: f32) -> vec2<f32> {
    let one = globals.one;
    let s = (a + b) * one;
    let bb = (s - a) * one;
    let av = (s - bb) * one;
    let e = ((a - av) * one) + ((b - bb) * one);
    return vec2<f32>(s, e);
}

fn quick_two_sum(a: f32, b: f32) -> vec2<f32> {
    let one = globals.one;
    let s = (a + b) * one;
    let e = (b - ((s - a) * one)) * one;
    return vec2<f32>(s, e);
}

// (hi, lo) + b.
fn df_add(a: vec2<f32>, b: f32) -> vec2<f32> {
    let s = two_sum(a.x, b);
    return quick_two_sum(s.x, s.y + a.y);
}

// (hi, lo) + (hi, lo).
fn df_add2(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let s = two_sum(a.x, b.x);
    return quick_two_sum(s.x, s.y + (a.y + b.y));
}

// Whether an f32 is infinite or NaN, by its exponent bits (comparisons with NaN may be
// optimised away).
fn not_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

// One pair of a neighbour walk seen from particle i (position in .xyz, h in .w): the
// minimum-image x_ij (physics::periodic::min_image), r_ij and h_ij. False for i itself and
// outside the support 2 h_ij. Every motion pair loop starts here, so the pair vector is
// written once (a copy that skipped min_image once put the periodic wave 20% fast).
struct PairGeometry {
    x_ij: vec3<f32>,
    r: f32,
    h: f32,
}

fn pair_in_support(i: u32, pi: vec4<f32>, j: u32, pj: vec4<f32>, out: ptr<function, PairGeometry>) -> bool {
    let x_ij = min_image(pi.xyz - pj.xyz);
    let r2 = dot(x_ij, x_ij);
    let h = pair_h(pi.w, pj.w);
    if (j == i || r2 >= 4.0 * h * h) {
        return false;
    }
    *out = PairGeometry(x_ij, sqrt(r2), h);
    return true;
}
