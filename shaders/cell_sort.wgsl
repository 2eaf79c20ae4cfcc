// cell_sort: cell index per particle, a bitonic sort of (cell, particle) keys, the cell
// start/end tables, and the physical reordering of the particle arrays by cell.
// CPU twin: cpu::neighbours::CellList (a stable counting sort by cell, so sorting by the
// pair (cell, index) gives the same order). No atomics: the order is fully determined.
// Rust owner: src/gpu/cell_sort.rs.

// One compare-exchange stage of the bitonic network (Rust: gpu::params::SortStage).
struct SortStage {
    k: u32,
    j: u32,
    _pad0: u32,
    _pad1: u32,
}

// Scene-order inputs, uploaded once.
@group(0) @binding(1) var<storage, read> pos_in: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> keys: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read_write> cells: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read> mat_in: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> temp_in: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read> held_in: array<u32>;
// Cell-order particle arrays, the ones every later pass uses.
@group(0) @binding(7) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> mat: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> temp: array<vec2<f32>>;
@group(0) @binding(10) var<storage, read_write> held: array<u32>;
@group(0) @binding(11) var<storage, read_write> orig: array<u32>;
@group(1) @binding(0) var<uniform> stage: SortStage;

// keys[i] = (cell of particle i, i); the padding up to n_pad sorts last.
@compute @workgroup_size(WG)
fn cell_keys(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n_pad) {
        return;
    }
    if (i < globals.n) {
        keys[i] = vec2<u32>(cell_index(cell_coord(pos_in[i].xyz)), i);
    } else {
        keys[i] = vec2<u32>(0xffffffffu, 0xffffffffu);
    }
}

// One stage (k, j) of the bitonic sorting network, one thread per compared pair.
@compute @workgroup_size(WG)
fn bitonic(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) lid: u32) {
    let t = thread_index(wid, nwg, lid);
    if (t >= globals.n_pad / 2u) {
        return;
    }
    let j = stage.j;
    let i = ((t & ~(j - 1u)) << 1u) | (t & (j - 1u));
    let l = i | j;
    let a = keys[i];
    let b = keys[l];
    let ascending = (i & stage.k) == 0u;
    let a_after_b = a.x > b.x || (a.x == b.x && a.y > b.y);
    if (a_after_b == ascending) {
        keys[i] = b;
        keys[l] = a;
    }
}

// First sorted position whose cell is >= c (keys are sorted, padding sorts last).
fn lower_bound(c: u32) -> u32 {
    var lo = 0u;
    var hi = globals.n;
    while (lo < hi) {
        let mid = (lo + hi) / 2u;
        if (keys[mid].x < c) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// cells[c] = (first, one past last) sorted position of cell c, by binary search, one thread
// per cell: empty cells get (s, s) at the right place, so consecutive cells' particles
// form one contiguous range (CellList::cell_start, exactly).
@compute @workgroup_size(WG)
fn cell_ranges(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let c = thread_index(wid, nwg, lid);
    if (c >= globals.cells) {
        return;
    }
    cells[c] = vec2<u32>(lower_bound(c), lower_bound(c + 1u));
}

// Gather positions and material constants into cell order; orig maps back to scene order.
@compute @workgroup_size(WG)
fn reorder_geometry(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                    @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s >= globals.n) {
        return;
    }
    let o = keys[s].y;
    orig[s] = o;
    pos[s] = pos_in[o];
    mat[s] = mat_in[o];
}

// Gather temperatures and held flags into cell order.
@compute @workgroup_size(WG)
fn reorder_state(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                 @builtin(local_invocation_index) lid: u32) {
    let s = thread_index(wid, nwg, lid);
    if (s >= globals.n) {
        return;
    }
    let o = keys[s].y;
    temp[s] = temp_in[o];
    held[s] = held_in[o];
}
