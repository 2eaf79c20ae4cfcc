// density: summation rho_i = sum_j m_j W_ij, self included (docs/physics.md, "Particles and density").
// CPU twin: cpu::density::density_summation. Rust owner: src/gpu/density.rs.
// Particle arrays are in cell order; mat = (m, c, k, rho), pos = (x, y, z, h).

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> mat: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> rho: array<f32>;

@compute @workgroup_size(WG)
fn density(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    var sum = mat[i].x * kernel_w(0.0, pi.w);
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        if (j == i) {
            continue;
        }
        let pj = pos[j];
        let d = min_image(pi.xyz - pj.xyz);
        let r2 = d.x * d.x + d.y * d.y + d.z * d.z;
        let h = pair_h(pi.w, pj.w);
        if (r2 < 4.0 * h * h) {
            sum += mat[j].x * kernel_w(sqrt(r2), h);
        }
    }
    rho[i] = sum;
}

// Stores the summed density as the particle's rho (a separate pass: density reads mat).
@compute @workgroup_size(WG)
fn store(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    mat[i].w = rho[i];
}
