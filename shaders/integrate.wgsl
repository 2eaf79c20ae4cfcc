// integrate: forward Euler T_i += dt P_i / (m_i c_i) for the particles no condition holds,
// on the two-float temperature. CPU twin: cpu::integrate::forward_euler.
// Rust owner: src/gpu/integrate.rs.

@group(0) @binding(1) var<storage, read_write> temp: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> power: array<f32>;
@group(0) @binding(3) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> held: array<u32>;
@group(1) @binding(0) var<uniform> step: Step;

@compute @workgroup_size(WG)
fn forward_euler(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                 @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n || held[i] != 0u) {
        return;
    }
    temp[i] = df_add(temp[i], step.dt * power[i] / (mat[i].x * mat[i].y));
}
