// stress_rate (contract "Passes" 5; PHYSICS.md "Elastic solid"): Hooke's law with the
// Jaumann rate, physics::mechanics::jaumann_stress_rate,
//   dS/dt = 2G (eps_dot - tr(eps_dot)/3 I) + Omega S - S Omega,
//   eps_dot = (L + L^T)/2, Omega = (L - L^T)/2      (physics::mechanics::strain_rate_and_spin)
// and, from the same state n, each particle's side of the momentum pair term the force pass
// reads: sigma / rho^2 with sigma = -p I + S, p = K (rho / rho_T - 1), rho_T = rho0 exp(-3 theta)
// (physics::mechanics::MomentumSide, physics::material::Elastic::pressure), the sound speed
// c = sqrt((K + 4G/3) / rho) (in side_diag.w), and the artificial stress R of Gray, Monaghan &
// Swift 2001 when it is on (physics::mechanics::artificial_stress).
// CPU twin: effects::stress_rate::cpu. Rust owner: src/effects/stress_rate/gpu.rs.

@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> material: array<u32>;
@group(0) @binding(6) var<storage, read> stress_diag: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> stress_off: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> expansion: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> grad0: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> grad1: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> grad2: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> ds_diag: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> ds_off: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> side_diag: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read_write> side_off: array<vec4<f32>>;
@group(0) @binding(17) var<storage, read_write> art_diag: array<vec4<f32>>;
@group(0) @binding(18) var<storage, read_write> art_off: array<vec4<f32>>;
@group(0) @binding(22) var<uniform> motion: MotionParams;
@group(0) @binding(23) var<storage, read> materials: array<MotionMaterial>;

// physics::mechanics::symmetric_eigen in f32: cyclic Jacobi rotations on a (rows), the
// eigenvectors as the columns of v. Returns the eigenvalues; v is written through the pointer.
fn symmetric_eigen(d: vec3<f32>, o: vec3<f32>, v: ptr<function, array<vec3<f32>, 3>>) -> vec3<f32> {
    var a = array<vec3<f32>, 3>(vec3<f32>(d.x, o.x, o.z), vec3<f32>(o.x, d.y, o.y),
                                vec3<f32>(o.z, o.y, d.z));
    *v = array<vec3<f32>, 3>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0),
                             vec3<f32>(0.0, 0.0, 1.0));
    let scale = dot(d, d) + 2.0 * dot(o, o);
    for (var sweep = 0u; sweep < 32u; sweep++) {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        // f32: stop at an off-diagonal a few ulps of the norm (the f64 twin uses 1e-32).
        if (off <= 1e-14 * scale || off == 0.0) {
            break;
        }
        for (var k = 0u; k < 3u; k++) {
            let p = select(0u, 1u, k == 2u);
            let q = select(1u, 2u, k >= 1u);
            let apq = a[p][q];
            if (apq == 0.0) {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = select(1.0, -1.0, theta < 0.0) / (abs(theta) + sqrt(theta * theta + 1.0));
            let c = 1.0 / sqrt(t * t + 1.0);
            let s = t * c;
            for (var r = 0u; r < 3u; r++) {
                let kp = a[r][p];
                let kq = a[r][q];
                a[r][p] = c * kp - s * kq;
                a[r][q] = s * kp + c * kq;
            }
            let row_p = a[p];
            let row_q = a[q];
            a[p] = c * row_p - s * row_q;
            a[q] = s * row_p + c * row_q;
            for (var r = 0u; r < 3u; r++) {
                let kp = (*v)[r][p];
                let kq = (*v)[r][q];
                (*v)[r][p] = c * kp - s * kq;
                (*v)[r][q] = s * kp + c * kq;
            }
        }
    }
    return vec3<f32>(a[0][0], a[1][1], a[2][2]);
}

@compute @workgroup_size(WG)
fn stress_rate(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let mm = materials[material[i]];
    let rho = mat[i].w;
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

    let p = pressure_of(mm, rho, expansion[i].x);
    let inv_rho2 = 1.0 / (rho * rho);
    let sig_d = sd - vec3<f32>(p);
    side_diag[i] = vec4<f32>(sig_d * inv_rho2, sound_speed_of(mm, rho));
    side_off[i] = vec4<f32>(so * inv_rho2, 0.0);
    if (motion.artificial_stress > 0.0) {
        var q: array<vec3<f32>, 3>;
        let lam = symmetric_eigen(sig_d, so, &q);
        // R' = -epsilon sigma' / rho^2 on the tensile principal stresses, rotated back.
        let r = select(vec3<f32>(0.0), -motion.artificial_stress * lam * inv_rho2,
                       lam > vec3<f32>(0.0));
        var rd = vec3<f32>(0.0);
        var ro = vec3<f32>(0.0);
        for (var k = 0u; k < 3u; k++) {
            let e = vec3<f32>(q[0][k], q[1][k], q[2][k]);
            rd += r[k] * e * e;
            ro += r[k] * vec3<f32>(e.x * e.y, e.y * e.z, e.z * e.x);
        }
        art_diag[i] = vec4<f32>(rd, 0.0);
        art_off[i] = vec4<f32>(ro, 0.0);
    }
}
