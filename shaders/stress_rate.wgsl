// stress_rate (contract "Passes" 5; PHYSICS.md "Elastic solid"): Hooke's law with the
// Jaumann rate, physics::mechanics::jaumann_stress_rate,
//   dS/dt = 2G (eps_dot - tr(eps_dot)/3 I) + Omega S - S Omega,
//   eps_dot = (L + L^T)/2, Omega = (L - L^T)/2      (physics::mechanics::strain_rate_and_spin)
// from the velocity gradient of the kicked velocities (effects::integrate_motion: kick, then
// drift). CPU twin: effects::stress_rate::cpu. Rust owner: src/effects/stress_rate/gpu.rs.

@group(0) @binding(5) var<storage, read> material: array<u32>;
@group(0) @binding(6) var<storage, read> stress_diag: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> stress_off: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> grad0: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> grad1: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> grad2: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> ds_diag: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> ds_off: array<vec4<f32>>;
@group(0) @binding(23) var<storage, read> materials: array<MotionMaterial>;

@compute @workgroup_size(WG)
fn stress_rate(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let mm = materials[material[i]];
    // L from its rows: mat3x3(rows) is L^T.
    let l = transpose(mat3x3<f32>(grad0[i].xyz, grad1[i].xyz, grad2[i].xyz));
    let eps = (l + transpose(l)) * 0.5;
    let omega = (l - transpose(l)) * 0.5;
    let sd = stress_diag[i].xyz;
    let so = stress_off[i].xyz;
    let s = sym_to_mat(sd, so);
    let spin = omega * s - s * omega;
    let tr = (eps[0].x + eps[1].y + eps[2].z) / 3.0;
    let g2 = 2.0 * mm.shear;
    // Diagonal (xx, yy, zz) and off-diagonal (xy, yz, zx): m[column][row].
    ds_diag[i] = vec4<f32>(g2 * (vec3<f32>(eps[0].x, eps[1].y, eps[2].z) - vec3<f32>(tr)) +
                           vec3<f32>(spin[0].x, spin[1].y, spin[2].z), 0.0);
    ds_off[i] = vec4<f32>(g2 * vec3<f32>(eps[1].x, eps[2].y, eps[0].z) +
                          vec3<f32>(spin[1].x, spin[2].y, spin[0].z), 0.0);
}
