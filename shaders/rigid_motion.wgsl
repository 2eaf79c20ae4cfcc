// rigid_motion (contract "Passes", a [motion] scene): positions on the rigid map at t + dt,
// x = c + R(omega (t + dt)) (x0 - c) + v (t + dt), written by the host as x = R x0 + t_R (f64
// there, f32 here), and the rigid velocity v + omega x (x - c).
// CPU twin: effects::rigid_motion::cpu. Rust owner: src/effects/rigid_motion/gpu.rs.

@group(0) @binding(1) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> x0: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> rigid: RigidStep;

@compute @workgroup_size(WG)
fn rigid_motion(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let r = x0[i].xyz;
    let x = vec3<f32>(dot(rigid.r0.xyz, r), dot(rigid.r1.xyz, r), dot(rigid.r2.xyz, r)) +
            vec3<f32>(rigid.r0.w, rigid.r1.w, rigid.r2.w);
    pos[i] = vec4<f32>(x, pos[i].w);
    vel[i] = vec4<f32>(rigid.velocity.xyz + cross(rigid.omega.xyz, x - rigid.center.xyz), 0.0);
}
