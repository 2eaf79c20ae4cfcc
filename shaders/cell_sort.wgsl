// cell_sort: a stable counting sort of particles by cell, O(n) work in a fixed number of
// dispatches: cell per particle and counts per cell (atomic adds: the counts do not depend
// on their order), exclusive scan of the counts (scan.wgsl) into cell starts, the cell
// start/end table, an atomic scatter into each cell's slice (slots in arbitrary order), and
// a rank pass that puts every slice in ascending particle id (the input index, or the stable
// ids a re-sort of already-permuted arrays passes in). The result is exactly the CPU's stable
// counting sort of the scene-order particles (cpu::neighbours::counting_sort), the same on
// every run and whatever order the input was in. Then the permutes of the particle arrays.
// Rust owner: src/gpu/cell_sort.rs.

// The grid the sort bins by (Rust: gpu::params::SortGrid): written by the host, or later by
// a device pass, so the sort can rerun with a new box without rebuilding anything.
struct SortGrid {
    // Lower corner of the grid in the positions' frame.
    lo_x: f32,
    lo_y: f32,
    lo_z: f32,
    // 1 / cell side.
    inv_cell: f32,
    dims_x: u32,
    dims_y: u32,
    dims_z: u32,
    // dims_x * dims_y * dims_z, at most the cell table's length.
    cells: u32,
    // Particles to sort.
    n: u32,
    // 1: ties in a cell go by ids[i] (a re-sort), 0: by the input index i.
    tie_by_id: u32,
    // Periods of the periodic axes (0: not periodic): positions are binned wrapped into them.
    period_x: f32,
    period_y: f32,
    period_z: f32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
}

@group(0) @binding(1) var<uniform> grid: SortGrid;
// The positions sorted by (xyz; w unused here).
@group(0) @binding(2) var<storage, read> sort_pos: array<vec4<f32>>;
// Cell of each input particle.
@group(0) @binding(3) var<storage, read_write> cell_of: array<u32>;
// Particles per cell, then (scanned in place) the first sorted position of each; entry
// `cells` ends as n.
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;
// Next free slot of each cell during the scatter.
@group(0) @binding(5) var<storage, read_write> cursor: array<atomic<u32>>;
// Input index of each slot after the scatter (each cell's slice in arbitrary order).
@group(0) @binding(6) var<storage, read_write> slots: array<u32>;
// The result: (cell, input index) per sorted position.
@group(0) @binding(7) var<storage, read_write> keys: array<vec2<u32>>;
// (first, one past last) sorted position per cell.
@group(0) @binding(8) var<storage, read_write> cell_table: array<vec2<u32>>;

// Stable id of each input particle (tie_by_id = 1).
@group(0) @binding(9) var<storage, read> ids: array<u32>;
// The permutes: dst[s] = src[keys[s].y], one pair of arrays per dispatch.
@group(0) @binding(10) var<storage, read> src4: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> dst4: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read> src2: array<vec2<f32>>;
@group(0) @binding(13) var<storage, read_write> dst2: array<vec2<f32>>;
@group(0) @binding(14) var<storage, read> src1: array<u32>;
@group(0) @binding(15) var<storage, read_write> dst1: array<u32>;

// The cell of a position: floor((p - lo) / cell) clamped into the grid (the CPU's
// CellGrid::coord; Rust's f32 twin: gpu::params::SortGrid::cell_of, same operations).
fn grid_cell(p: vec3<f32>) -> u32 {
    let lo = vec3<f32>(grid.lo_x, grid.lo_y, grid.lo_z);
    let period = vec3<f32>(grid.period_x, grid.period_y, grid.period_z);
    let on = period > vec3<f32>(0.0);
    let r = p - lo;
    let w = select(r, r - period * floor(r / select(vec3<f32>(1.0), period, on)), on);
    let q = floor(max(w * grid.inv_cell, vec3<f32>(0.0)));
    let dims = vec3<u32>(grid.dims_x, grid.dims_y, grid.dims_z);
    let c = min(vec3<u32>(q), dims - vec3<u32>(1u));
    return c.x + grid.dims_x * (c.y + grid.dims_y * c.z);
}

// cell_of[i] and counts[cell] += 1 (counts cleared before).
@compute @workgroup_size(WG)
fn count_cells(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= grid.n) {
        return;
    }
    let c = grid_cell(sort_pos[i].xyz);
    cell_of[i] = c;
    atomicAdd(&counts[c], 1u);
}

// After the scan: cells[c] = (start c, start c + 1), and the scatter cursors at the starts.
@compute @workgroup_size(WG)
fn cell_ranges(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let c = thread_index(wid, nwg, lid);
    if (c >= grid.cells) {
        return;
    }
    let first = atomicLoad(&counts[c]);
    cell_table[c] = vec2<u32>(first, atomicLoad(&counts[c + 1u]));
    atomicStore(&cursor[c], first);
}

// Each particle takes a slot in its cell's slice (which slot depends on timing).
@compute @workgroup_size(WG)
fn scatter(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= grid.n) {
        return;
    }
    slots[atomicAdd(&cursor[cell_of[i]], 1u)] = i;
}

// The particle in slot s goes to its cell's start plus the number of particles of lower
// index in the same cell: a stable order whatever the scatter did. O(particles per cell)
// per particle; cells are one pair support wide, so that is the neighbour count's order.
@compute @workgroup_size(WG)
fn rank_in_cell(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s >= grid.n) {
        return;
    }
    let i = slots[s];
    let c = cell_of[i];
    let range = cell_table[c];
    let own = tie_key(i);
    var rank = 0u;
    for (var t = range.x; t < range.y; t++) {
        rank += u32(tie_key(slots[t]) < own);
    }
    keys[range.x + rank] = vec2<u32>(c, i);
}

// What orders particles within a cell: the stable id, or the input index.
fn tie_key(i: u32) -> u32 {
    if (grid.tie_by_id != 0u) {
        return ids[i];
    }
    return i;
}

// dst[s] = src[keys[s].y] for vec4, vec2 and u32 arrays.
@compute @workgroup_size(WG)
fn permute_vec4(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s < grid.n) {
        dst4[s] = src4[keys[s].y];
    }
}

@compute @workgroup_size(WG)
fn permute_vec2(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s < grid.n) {
        dst2[s] = src2[keys[s].y];
    }
}

@compute @workgroup_size(WG)
fn permute_u32(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s < grid.n) {
        dst1[s] = src1[keys[s].y];
    }
}

// The order of a first sort, whose inputs are in scene order: dst1[s] = keys[s].y.
@compute @workgroup_size(WG)
fn order_of_keys(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                 @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s < grid.n) {
        dst1[s] = keys[s].y;
    }
}
