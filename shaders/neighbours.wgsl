// neighbours for moving particles (contract "Passes" 1): the grid box from a device min/max
// reduction of the positions (or the scene's fixed domain, written once by the host), the
// counting cell sort (cell_sort.wgsl) and permutes of every named field, then each scene id's
// cell-order index and the boundary entries remapped through it. Cells are at least the pair
// support wide and grown by 1.25 until the grid fits the cell table (the CPU's
// cpu::neighbours::CellGrid::new rule, with the table's capacity for its 8 n bound), so a
// particle is never clamped into an edge cell while the grid follows the particles.
// Rust owner: src/gpu/neighbours.rs.

// What the grid fit needs (Rust: gpu::params::GridFit).
struct GridFit {
    // Workgroup partials of the bounds pass.
    groups: u32,
    // Cells the table holds.
    capacity: u32,
    // The pair support, 2 h_max (1 + cell margin): the smallest cell side.
    cell_min: f32,
    _pad0: u32,
}

// Mirrors boundary.wgsl's Entry: the cell-order particle and its scene id.
struct Entry {
    particle: u32,
    holder: u32,
    area: f32,
    id: u32,
}

// The sort's box (cell_sort.wgsl's SortGrid, Rust gpu::params::SortGrid).
struct SortGrid {
    lo_x: f32,
    lo_y: f32,
    lo_z: f32,
    inv_cell: f32,
    dims_x: u32,
    dims_y: u32,
    dims_z: u32,
    cells: u32,
    n: u32,
    tie_by_id: u32,
    period_x: f32,
    period_y: f32,
    period_z: f32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
}

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
// Per workgroup: lowest finite corner (2 g), highest (2 g + 1).
@group(0) @binding(2) var<storage, read_write> bounds: array<vec4<f32>>;
@group(0) @binding(3) var<uniform> fit: GridFit;
// The new grid, copied into the globals and the sort's uniform by the host's plan.
@group(0) @binding(4) var<storage, read_write> fitted_globals: Globals;
@group(0) @binding(5) var<storage, read_write> fitted_sort: SortGrid;
@group(0) @binding(6) var<storage, read> orig: array<u32>;
@group(0) @binding(7) var<storage, read_write> sorted_of: array<u32>;
@group(0) @binding(8) var<storage, read_write> entries: array<Entry>;

const BIG: f32 = 3.0e38;

var<workgroup> lo_sh: array<vec3<f32>, WG>;
var<workgroup> hi_sh: array<vec3<f32>, WG>;

fn tree(lid: u32) {
    for (var s = WG / 2u; s > 0u; s >>= 1u) {
        workgroupBarrier();
        if (lid < s) {
            lo_sh[lid] = min(lo_sh[lid], lo_sh[lid + s]);
            hi_sh[lid] = max(hi_sh[lid], hi_sh[lid + s]);
        }
    }
    workgroupBarrier();
}

@compute @workgroup_size(WG)
fn bounds_partial(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                  @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    var lo = vec3<f32>(BIG);
    var hi = vec3<f32>(-BIG);
    if (i < globals.n) {
        let p = pos[i].xyz;
        // A non-finite position is the confine pass's to report; it must not blow up the box.
        if (!(not_finite(p.x) || not_finite(p.y) || not_finite(p.z))) {
            lo = p;
            hi = p;
        }
    }
    lo_sh[lid] = lo;
    hi_sh[lid] = hi;
    tree(lid);
    let g = group_index(wid, nwg);
    if (lid == 0u) {
        bounds[2u * g] = vec4<f32>(lo_sh[0], 0.0);
        bounds[2u * g + 1u] = vec4<f32>(hi_sh[0], 0.0);
    }
}

// One workgroup: the partials combined, then the grid (thread 0).
@compute @workgroup_size(WG)
fn fit_grid(@builtin(local_invocation_index) lid: u32) {
    var lo = vec3<f32>(BIG);
    var hi = vec3<f32>(-BIG);
    for (var g = lid; g < fit.groups; g += WG) {
        lo = min(lo, bounds[2u * g].xyz);
        hi = max(hi, bounds[2u * g + 1u].xyz);
    }
    lo_sh[lid] = lo;
    hi_sh[lid] = hi;
    tree(lid);
    if (lid != 0u) {
        return;
    }
    lo = lo_sh[0];
    hi = hi_sh[0];
    if (lo.x > hi.x) {
        // No finite position: any grid will do.
        lo = vec3<f32>(0.0);
        hi = vec3<f32>(0.0);
    }
    let extent = max(hi - lo, vec3<f32>(0.0));
    var cell = fit.cell_min;
    var dims = vec3<u32>(1u);
    for (var k = 0u; k < 512u; k++) {
        let d = floor(extent / cell) + vec3<f32>(1.0);
        if (d.x * d.y * d.z <= f32(fit.capacity)) {
            dims = vec3<u32>(d);
            break;
        }
        cell *= 1.25;
    }
    var gl = globals;
    gl.lo_x = lo.x;
    gl.lo_y = lo.y;
    gl.lo_z = lo.z;
    gl.inv_cell = 1.0 / cell;
    gl.dims_x = dims.x;
    gl.dims_y = dims.y;
    gl.dims_z = dims.z;
    gl.cells = dims.x * dims.y * dims.z;
    fitted_globals = gl;
    fitted_sort = SortGrid(lo.x, lo.y, lo.z, 1.0 / cell, dims.x, dims.y, dims.z, gl.cells,
                           globals.n, 1u, 0.0, 0.0, 0.0, 0u, 0u, 0u);
}

// sorted_of[scene id] = cell-order index, after the permute of orig.
@compute @workgroup_size(WG)
fn order_index(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s < globals.n) {
        sorted_of[orig[s]] = s;
    }
}

// Boundary entries follow their particles: particle = sorted_of[id].
@compute @workgroup_size(WG)
fn remap_entries(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                 @builtin(local_invocation_index) lid: u32) {
    let e = thread_index(wid, nwg, lid);
    if (e < arrayLength(&entries)) {
        entries[e].particle = sorted_of[entries[e].id];
    }
}
