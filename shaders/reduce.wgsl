// reduce: per-workgroup partial reductions (a fixed tree, so results are deterministic) for
// the stable time step, the total energy and the guard; the host combines the partials
// (in f64) only when it needs the value. CPU twins: CpuBackend::stable_dt (timestep),
// State::energy, cpu::integrate's guard. Rust owner: src/gpu/reduce.rs.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> temp: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> partials: array<vec4<f32>>;

var<workgroup> sh: array<vec4<f32>, WG>;

const BIG: f32 = 3.0e38;

// Tree reduction of sh; op 0: two-float sum in (x, y); 1: min x, max y, sum z.
fn tree(lid: u32, op: u32) {
    for (var s = WG / 2u; s > 0u; s >>= 1u) {
        workgroupBarrier();
        if (lid < s) {
            let a = sh[lid];
            let b = sh[lid + s];
            if (op == 0u) {
                sh[lid] = vec4<f32>(df_add2(a.xy, b.xy), 0.0, 0.0);
            } else {
                sh[lid] = vec4<f32>(min(a.x, b.x), max(a.y, b.y), a.z + b.z, 0.0);
            }
        }
    }
}

fn write_partial(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) {
    workgroupBarrier();
    let g = group_index(wid, nwg);
    if (lid == 0u && g < arrayLength(&partials)) {
        partials[g] = sh[0];
    }
}

// State::energy: sum m c T, products split exactly with fma, summed in two floats.
@compute @workgroup_size(WG)
fn energy(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    var v = vec4<f32>(0.0);
    if (i < globals.n) {
        let mc = mat[i].x * mat[i].y;
        let t = temp[i];
        let hi = (mc * t.x) * globals.one;
        let lo = fma(mc, t.x, -hi) + mc * t.y;
        v = vec4<f32>(quick_two_sum(hi, lo), 0.0, 0.0);
    }
    sh[lid] = v;
    tree(lid, 0u);
    write_partial(wid, nwg, lid);
}

// physics::timestep::thermal_time, min rho c h^2 / k (x); y, z unused.
@compute @workgroup_size(WG)
fn thermal_time(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    var v = vec4<f32>(BIG, -BIG, 0.0, 0.0);
    if (i < globals.n) {
        let m = mat[i];
        let h = pos[i].w;
        v.x = m.w * m.y * h * h / m.z;
    }
    sh[lid] = v;
    tree(lid, 1u);
    write_partial(wid, nwg, lid);
}

// The guard: min and max temperature (x, y) of the finite ones and how many are not (z).
@compute @workgroup_size(WG)
fn bounds(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    var v = vec4<f32>(BIG, -BIG, 0.0, 0.0);
    if (i < globals.n) {
        let t = temp[i].x;
        if (not_finite(t)) {
            v.z = 1.0;
        } else {
            v.x = t;
            v.y = t;
        }
    }
    sh[lid] = v;
    tree(lid, 1u);
    write_partial(wid, nwg, lid);
}
