// velocity_gradient (contract "Passes" 4; PHYSICS.md "Density and motion", seed eq 6):
//   L_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij            (physics::mechanics::velocity_gradient_pair)
//   corrected: L_i M_i^-1, M_i^-1 the correction `gradient_correction` (below) stored at
//     the same positions before `force`, which reads it too (I below the cut-off)
//   continuity: drho_i/dt = sum_j m_j v_ij . grad_i W_ij   (standard; physics::mechanics::continuity_pair)
//               drho_i/dt = -rho_i tr(L_i)                  (corrected)
// with V_j = m_j / rho_j, grad_i W_ij = x_ij F(r_ij, h_ij) (physics::mechanics::grad_w).
// Writes the rows of L (L[a][b] = d v_a / d x_b) and drho/dt in row 0's w (0 for summation).
// CPU twin: effects::velocity_gradient::cpu. Rust owner: src/effects/velocity_gradient/gpu.rs.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> grad0: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read_write> grad1: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> grad2: array<vec4<f32>>;
@group(0) @binding(22) var<uniform> motion: MotionParams;
@group(0) @binding(31) var<storage, read_write> corr0: array<vec4<f32>>;
@group(0) @binding(32) var<storage, read_write> corr1: array<vec4<f32>>;
@group(0) @binding(33) var<storage, read_write> corr2: array<vec4<f32>>;
// Each particle's determinant cut-off (effects::velocity_gradient::cpu::CorrectionThresholds).
@group(0) @binding(35) var<storage, read> correction_threshold: array<f32>;

// M^-1 by the adjugate (WGSL has no inverse).
fn inverse3(m: mat3x3<f32>, det: f32) -> mat3x3<f32> {
    let a = m[0];
    let b = m[1];
    let c = m[2];
    // Rows of the inverse are the cross products of the columns, over det.
    let r0 = cross(b, c);
    let r1 = cross(c, a);
    let r2 = cross(a, b);
    return transpose(mat3x3<f32>(r0, r1, r2)) * (1.0 / det);
}

// physics::mechanics::CORRECTION_SINGULAR_FLOOR: below it the correction is regularised.
const CORRECTION_SINGULAR_FLOOR: f32 = 0.1;

// physics::mechanics::correction_moment_pair summed, M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij,
// and its inverse, as rows (effects::velocity_gradient::cpu::gradient_correction).
@compute @workgroup_size(WG)
fn gradient_correction(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                       @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    var m = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        var p: PairGeometry;
        if (!pair_in_support(i, pi, j, pos[j], &p)) {
            continue;
        }
        let x_ij = p.x_ij;
        let h = p.h;
        let g = x_ij * kernel_f(p.r, h);
        let mj = mat[j];
        let d = -x_ij * (mj.x / mj.w);
        m += mat3x3<f32>(d * g.x, d * g.y, d * g.z);
    }
    // physics::mechanics::correction with the particle's own threshold
    // (physics::mechanics::correction_threshold of its h / spacing, as the CPU's
    // CorrectionThresholds): I below the cut-off or not finite; else M^-1 when M's smallest
    // singular value s_min is at least the floor s0, and below it the regularised inverse
    // (M^T M + (s0^2 - s_min^2) I)^-1 M^T, which amplifies no direction by more than 1 / s0.
    let eye = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    var inv = eye;
    let det = determinant(m);
    if (abs(det) >= correction_threshold[i] && !not_finite(det)) {
        let mtm = transpose(m) * m;
        let floor2 = CORRECTION_SINGULAR_FLOOR * CORRECTION_SINGULAR_FLOOR;
        // s_min >= 2 |det| / |M|_F^2 (physics::mechanics::correction): a well-conditioned
        // moment skips the eigen solve.
        if (2.0 * abs(det) >= CORRECTION_SINGULAR_FLOOR * (mtm[0][0] + mtm[1][1] + mtm[2][2])) {
            inv = inverse3(m, det);
        } else {
            // s_min^2, the least eigenvalue of M^T M (motion_common.wgsl's symmetric_eigen).
            var axes: array<vec3<f32>, 3>;
            let lam = symmetric_eigen(vec3<f32>(mtm[0][0], mtm[1][1], mtm[2][2]),
                                      vec3<f32>(mtm[1][0], mtm[2][1], mtm[2][0]), &axes);
            let least = min(lam.x, min(lam.y, lam.z));
            if (least >= floor2) {
                inv = inverse3(m, det);
            } else {
                let r = mtm + eye * (floor2 - max(least, 0.0));
                inv = inverse3(r, determinant(r)) * transpose(m);
            }
        }
    }
    // Row a of M^-1 is (inv[0][a], inv[1][a], inv[2][a]).
    let t = transpose(inv);
    corr0[i] = vec4<f32>(t[0], 0.0);
    corr1[i] = vec4<f32>(t[1], 0.0);
    corr2[i] = vec4<f32>(t[2], 0.0);
}

@compute @workgroup_size(WG)
fn velocity_gradient(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                     @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    let vi = vel[i].xyz;
    let rho_i = mat[i].w;
    var l = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var drho = 0.0;
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        var p: PairGeometry;
        if (!pair_in_support(i, pi, j, pos[j], &p)) {
            continue;
        }
        let x_ij = p.x_ij;
        let h = p.h;
        let g = x_ij * kernel_f(p.r, h);
        let mj = mat[j];
        let vol = mj.x / mj.w;
        let v_ji = vel[j].xyz - vi;
        // outer(a, b) as columns a * b_b, as glam's (physics::mechanics::outer).
        let a = v_ji * vol;
        l += mat3x3<f32>(a * g.x, a * g.y, a * g.z);
        drho += mj.x * dot(-v_ji, g);
    }
    if (motion.corrected != 0u) {
        // The stored rows of M^-1 (physics::mechanics::correction).
        l = l * transpose(mat3x3<f32>(corr0[i].xyz, corr1[i].xyz, corr2[i].xyz));
        drho = -rho_i * (l[0].x + l[1].y + l[2].z);
    }
    if (motion.continuity == 0u) {
        drho = 0.0;
    }
    // Rows: row a is (L[a][0], L[a][1], L[a][2]) = (l[0][a], l[1][a], l[2][a]).
    grad0[i] = vec4<f32>(l[0].x, l[1].x, l[2].x, drho);
    grad1[i] = vec4<f32>(l[0].y, l[1].y, l[2].y, 0.0);
    grad2[i] = vec4<f32>(l[0].z, l[1].z, l[2].z, 0.0);
}
