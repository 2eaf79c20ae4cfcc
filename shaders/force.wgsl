// force (contract "Passes" 6; PHYSICS.md "Density and motion", seed eq 7, symmetric):
//   a_i = sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I + (R_i + R_j) f_ij^n) . grad_i W_ij + g
// (physics::mechanics::momentum_pair), Monaghan's Pi_ij (physics::mechanics::artificial_viscosity,
// eta^2 = 0.01 h^2, pair means of c and rho), f_ij = W(r_ij) / W(dp) (physics::mechanics::
// artificial_stress_factor, dp = dx_over_h h_ij), and in acc.w the artificial viscosity's
// dissipation rate per unit mass sum_j 1/2 m_j Pi_ij v_ij . grad_i W_ij (the energy books).
// The sides (sigma/rho^2, c, R) come from the stress_rate pass, all from state n.
// CPU twin: effects::force::cpu. Rust owner: src/effects/force/gpu.rs.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read> side_diag: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read> side_off: array<vec4<f32>>;
@group(0) @binding(17) var<storage, read> art_diag: array<vec4<f32>>;
@group(0) @binding(18) var<storage, read> art_off: array<vec4<f32>>;
@group(0) @binding(19) var<storage, read_write> acc: array<vec4<f32>>;
@group(0) @binding(22) var<uniform> motion: MotionParams;

// physics::mechanics::artificial_viscosity.
fn artificial_viscosity(h: f32, v_ij: vec3<f32>, x_ij: vec3<f32>, c_ij: f32, rho_ij: f32) -> f32 {
    let vx = dot(v_ij, x_ij);
    if (vx >= 0.0) {
        return 0.0;
    }
    let mu = h * vx / (dot(x_ij, x_ij) + 0.01 * h * h);
    return (-motion.viscosity_alpha * c_ij * mu + motion.viscosity_beta * mu * mu) / rho_ij;
}

// physics::mechanics::artificial_stress_factor, (W(r) / W(dp))^n.
fn artificial_stress_factor(r: f32, h: f32) -> f32 {
    let f = kernel_w(r, h) / kernel_w(motion.dx_over_h * h, h);
    var p = 1.0;
    for (var k = 0u; k < motion.artificial_stress_n; k++) {
        p *= f;
    }
    return p;
}

@compute @workgroup_size(WG)
fn force(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    let vi = vel[i].xyz;
    let rho_i = mat[i].w;
    let sd_i = side_diag[i];
    let so_i = side_off[i].xyz;
    let artificial = motion.artificial_stress > 0.0;
    var rd_i = vec3<f32>(0.0);
    var ro_i = vec3<f32>(0.0);
    if (artificial) {
        rd_i = art_diag[i].xyz;
        ro_i = art_off[i].xyz;
    }
    var a = vec3<f32>(0.0);
    var dissipation = 0.0;
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        let pj = pos[j];
        let x_ij = pi.xyz - pj.xyz;
        let r2 = dot(x_ij, x_ij);
        let h = pair_h(pi.w, pj.w);
        if (j == i || r2 >= 4.0 * h * h) {
            continue;
        }
        let r = sqrt(r2);
        let g = x_ij * kernel_f(r, h);
        let mj = mat[j];
        let sd_j = side_diag[j];
        let v_ij = vi - vel[j].xyz;
        let pi_ij = artificial_viscosity(h, v_ij, x_ij, 0.5 * (sd_i.w + sd_j.w), 0.5 * (rho_i + mj.w));
        var d = sd_i.xyz + sd_j.xyz - vec3<f32>(pi_ij);
        var o = so_i + side_off[j].xyz;
        if (artificial) {
            let f = artificial_stress_factor(r, h);
            d += (rd_i + art_diag[j].xyz) * f;
            o += (ro_i + art_off[j].xyz) * f;
        }
        a += sym_mul(d, o, g) * mj.x;
        dissipation += 0.5 * mj.x * pi_ij * dot(v_ij, g);
    }
    acc[i] = vec4<f32>(a + vec3<f32>(motion.gravity_x, motion.gravity_y, motion.gravity_z), dissipation);
}
