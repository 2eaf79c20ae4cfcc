// scan: exclusive prefix sum of u32 counts, the multi-level (Blelloch-style block) kind:
// scan each block of WG in shared memory, scan the block sums the same way, add them back.
// Used to turn neighbour counts into CSR offsets (the CPU twin is the running sum in
// cpu::neighbours::Neighbours::build). Standalone: it needs nothing from common.wgsl.
// Rust owner: src/gpu/scan.rs.

const WG: u32 = 256u;

// Rust: gpu::params::ScanLevel.
struct ScanLevel {
    n: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> level: ScanLevel;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> sums: array<u32>;

var<workgroup> sh: array<u32, WG>;

// Exclusive scan within each block; sums[block] = the block's total.
@compute @workgroup_size(WG)
fn scan_blocks(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let g = wid.x + wid.y * nwg.x;
    let i = g * WG + lid;
    var own = 0u;
    if (i < level.n) {
        own = data[i];
    }
    sh[lid] = own;
    // Hillis-Steele inclusive scan.
    for (var s = 1u; s < WG; s <<= 1u) {
        workgroupBarrier();
        var add = 0u;
        if (lid >= s) {
            add = sh[lid - s];
        }
        workgroupBarrier();
        sh[lid] += add;
    }
    workgroupBarrier();
    if (i < level.n) {
        data[i] = sh[lid] - own;
    }
    if (lid == WG - 1u && g < arrayLength(&sums)) {
        sums[g] = sh[lid];
    }
}

// data[i] += scanned block sum of its block.
@compute @workgroup_size(WG)
fn add_sums(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
            @builtin(local_invocation_index) lid: u32) {
    let g = wid.x + wid.y * nwg.x;
    let i = g * WG + lid;
    if (i < level.n) {
        data[i] += sums[g];
    }
}
