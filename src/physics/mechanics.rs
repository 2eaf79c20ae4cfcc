//! SPH mechanics, backend-free f64 (PHYSICS.md "Density and motion", the seed's eqs 6–7):
//! the pair terms of continuity and momentum, Monaghan's artificial viscosity, the
//! artificial stress of Gray, Monaghan & Swift (2001), the velocity gradient and its strain
//! rate and spin, the Hooke + Jaumann deviatoric stress rate, and the mechanical time-step
//! limits. Stress is positive in tension (`sigma = -p I + S`). A matrix `L` holds
//! `L[a][b] = d v_a / d x_b` (row a, column b; glam stores columns, so `L.col(b)[a]`).

use glam::{DMat3, DVec3};

use super::kernel::Kernel;

/// `grad_i W_ij = x_ij F(r_ij, h)` for `x_ij = x_i - x_j` (PHYSICS.md, Notation), so
/// `grad_j W_ji = -grad_i W_ij` to the bit.
pub fn grad_w(kernel: Kernel, x_ij: DVec3, h: f64) -> DVec3 {
    x_ij * kernel.f(x_ij.length(), h)
}

/// The outer product `a (x) b`, `[a][b] = a_a b_b`.
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Continuity (eq 6), neighbour j's term of `d rho_i/dt = sum_j m_j v_ij . grad_i W_ij`.
pub fn continuity_pair(m_j: f64, v_ij: DVec3, grad_i: DVec3) -> f64 {
    m_j * v_ij.dot(grad_i)
}

/// One particle's side of the momentum pair term (eq 7): `sigma / rho^2` and its
/// artificial stress `R` ([`artificial_stress`]; zero when the option is off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentumSide {
    pub sigma_over_rho2: DMat3,
    pub artificial: DMat3,
}

impl MomentumSide {
    pub fn new(sigma: DMat3, rho: f64, artificial: DMat3) -> MomentumSide {
        MomentumSide {
            sigma_over_rho2: sigma * (1.0 / (rho * rho)),
            artificial,
        }
    }
}

/// Momentum (eq 7, symmetric), neighbour j's term of
/// `dv_i/dt = sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I + R_ij f_ij^n) . grad_i W_ij`
/// with `R_ij = R_i + R_j` and `f_n = f_ij^n` ([`artificial_stress_factor`]). The bracket
/// is symmetric in i and j to the bit, so `m_i (term for i) = -m_j (term for j)` up to the
/// rounding of the mass products: momentum is conserved pair by pair.
pub fn momentum_pair(
    m_j: f64,
    i: &MomentumSide,
    j: &MomentumSide,
    pi_ij: f64,
    f_n: f64,
    grad_i: DVec3,
) -> DVec3 {
    let bracket = (i.sigma_over_rho2 + j.sigma_over_rho2)
        - DMat3::from_diagonal(DVec3::splat(pi_ij))
        + (i.artificial + j.artificial) * f_n;
    (bracket * grad_i) * m_j
}

/// Monaghan's artificial viscosity `Pi_ij` (>= 0): for an approaching pair
/// (`v_ij . x_ij < 0`), `mu = h v_ij . x_ij / (r^2 + eta^2)`,
/// `Pi = (-alpha c_ij mu + beta mu^2) / rho_ij` with the pair means `c_ij`, `rho_ij`; else 0.
/// `eta^2 = 0.01 h^2` as in the heat operator.
pub fn artificial_viscosity(
    alpha: f64,
    beta: f64,
    h: f64,
    v_ij: DVec3,
    x_ij: DVec3,
    c_ij: f64,
    rho_ij: f64,
) -> f64 {
    let vx = v_ij.dot(x_ij);
    if vx >= 0.0 {
        return 0.0;
    }
    let mu = h * vx / (x_ij.length_squared() + 0.01 * h * h);
    (-alpha * c_ij * mu + beta * mu * mu) / rho_ij
}

/// The bulk viscosity pressure `q` (>= 0; docs/physics.md "Bulk viscosity", LS-DYNA's
/// `*CONTROL_BULK_VISCOSITY`): for a compressing particle (`tr D < 0`)
/// `q = rho l (Q1 l (tr D)^2 - Q2 c tr D)`, else 0, added to the pressure
/// (`sigma = -(p + q) I + S`). `tr D = tr L` is the particle's own volumetric strain rate,
/// zero on isochoric (plastic) flow whatever its shear rate; `l` the particle's spacing
/// (the counterpart of the element size), `c` its sound speed.
pub fn bulk_viscosity(q1: f64, q2: f64, rho: f64, l: f64, c: f64, tr_d: f64) -> f64 {
    if tr_d >= 0.0 {
        return 0.0;
    }
    rho * l * (q1 * l * tr_d * tr_d - q2 * c * tr_d)
}

/// Gray, Monaghan & Swift (2001) defaults: `epsilon = 0.3`, `n = 4`.
pub const ARTIFICIAL_STRESS_EPSILON: f64 = 0.3;
pub const ARTIFICIAL_STRESS_EXPONENT: i32 = 4;

/// Eigenvalues and orthonormal eigenvectors (columns) of a symmetric 3x3 by cyclic Jacobi
/// rotations: `m = Q diag(l) Q^T`.
pub fn symmetric_eigen(m: DMat3) -> (DVec3, DMat3) {
    let mut a = m.transpose().to_cols_array_2d(); // a[row][col]
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum();
    for _ in 0..64 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-32 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // The rotation that zeroes a[p][q] (Numerical Recipes' jacobi).
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (kp, kq) = (row[p], row[q]);
                row[p] = c * kp - s * kq;
                row[q] = s * kp + c * kq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            a[p] = [0, 1, 2].map(|k| c * row_p[k] - s * row_q[k]);
            a[q] = [0, 1, 2].map(|k| s * row_p[k] + c * row_q[k]);
            for row in v.iter_mut() {
                let (kp, kq) = (row[p], row[q]);
                row[p] = c * kp - s * kq;
                row[q] = s * kp + c * kq;
            }
        }
    }
    let q = DMat3::from_cols_array_2d(&v).transpose();
    (DVec3::new(a[0][0], a[1][1], a[2][2]), q)
}

/// A particle's artificial stress (Gray, Monaghan & Swift 2001; PHYSICS.md): in the frame of
/// the principal stresses, `R'_aa = -epsilon sigma'_aa / rho^2` where `sigma'_aa > 0`
/// (tension), else 0, rotated back, `R = Q R' Q^T`.
pub fn artificial_stress(sigma: DMat3, rho: f64, epsilon: f64) -> DMat3 {
    let (l, q) = symmetric_eigen(sigma);
    let r = l.to_array().map(|s| {
        if s > 0.0 {
            -epsilon * s / (rho * rho)
        } else {
            0.0
        }
    });
    q * DMat3::from_diagonal(DVec3::from_array(r)) * q.transpose()
}

/// Which factor of the pair distance the artificial stress's pair term carries
/// (`mechanics.artificial_stress_form`; docs/physics.md "Artificial stress").
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArtificialStressForm {
    /// Gray, Monaghan & Swift (2001): `f_ij^n`, 1 at the initial spacing, so it also acts
    /// on the undisturbed lattice (it softens the tensile side by a lattice constant).
    Gray,
    /// calor's variant: `max(f_ij^n - 1, 0)`, acting only on pairs closer than the initial
    /// spacing and exactly zero on the undisturbed lattice.
    Excess,
}

/// The artificial stress's pair factor, `dp` the pair's initial particle spacing: Gray's
/// `f_ij^n = (W(r_ij) / W(dp))^n`, or the excess `max(f_ij^n - 1, 0)`.
pub fn artificial_stress_factor(
    kernel: Kernel,
    r: f64,
    h: f64,
    dp: f64,
    n: i32,
    form: ArtificialStressForm,
) -> f64 {
    let f_n = (kernel.w(r, h) / kernel.w(dp, h)).powi(n);
    match form {
        ArtificialStressForm::Gray => f_n,
        ArtificialStressForm::Excess => (f_n - 1.0).max(0.0),
    }
}

/// Neighbour j's term of the velocity gradient
/// `L_i = sum_j (m_j / rho_j) (v_j - v_i) (x) grad_i W_ij`.
pub fn velocity_gradient_pair(m_j: f64, rho_j: f64, v_ji: DVec3, grad_i: DVec3) -> DMat3 {
    outer(v_ji * (m_j / rho_j), grad_i)
}

/// Strain rate `eps_dot = (L + L^T) / 2` and spin `omega = (L - L^T) / 2`.
pub fn strain_rate_and_spin(l: DMat3) -> (DMat3, DMat3) {
    let lt = l.transpose();
    ((l + lt) * 0.5, (l - lt) * 0.5)
}

/// Hooke's law with the Jaumann rate (PHYSICS.md, elastic solid):
/// `dS/dt = 2G (eps_dot - tr(eps_dot)/3 I) + omega S - S omega` (`= ... + S omega^T + omega S`,
/// omega antisymmetric), with `omega = (L - L^T)/2` from [`strain_rate_and_spin`]. That is
/// the rate of a stress carried along by the spin: a rigid rotation `v = w x x` (omega the
/// cross-product matrix of w) rotates S with the body and changes nothing in its frame.
/// `eps_dot` is the mechanical strain rate (thermal rate already taken off:
/// `material::mechanical_strain_rate`).
pub fn jaumann_stress_rate(s: DMat3, eps_dot: DMat3, omega: DMat3, shear: f64) -> DMat3 {
    super::material::deviator(eps_dot) * (2.0 * shear) + omega * s - s * omega
}

/// The CFL limit `C_cfl h / (c + |v|_max)` (PHYSICS.md, time step).
pub fn cfl_dt(c_cfl: f64, h: f64, sound_speed: f64, v_max: f64) -> f64 {
    c_cfl * h / (sound_speed + v_max)
}

/// The force limit `C_f sqrt(h / |a|_max)`; unlimited with no acceleration.
pub fn force_dt(c_f: f64, h: f64, a_max: f64) -> f64 {
    if a_max > 0.0 {
        c_f * (h / a_max).sqrt()
    } else {
        f64::INFINITY
    }
}

/// Neighbour j's term of the gradient-correction moment
/// `M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij` (Bonet & Lok 1999): for a linear field
/// `v = A x + b` the plain sum is exactly `L_i = A M_i`, so `L_i M_i^-1 = A` whatever the
/// particle arrangement (contract "Passes", `velocity_gradient`).
pub fn correction_moment_pair(m_j: f64, rho_j: f64, x_ji: DVec3, grad_i: DVec3) -> DMat3 {
    outer(x_ji * (m_j / rho_j), grad_i)
}

/// Below this fraction of the full lattice's `|det M|` a particle's moment is too
/// ill-conditioned to invert (a corner or a nearly isolated particle) and the plain gradient
/// is used for it.
pub const CORRECTION_DET_FRACTION: f64 = 1e-3;

/// The determinant cut-off of a particle whose `h / spacing` is `h_over_dx`:
/// [`CORRECTION_DET_FRACTION`] times `|det M|` of the full lattice of that ratio (the
/// `threshold` of [`correction`]; both backends take each particle's own).
pub fn correction_threshold(kernel: Kernel, h_over_dx: f64) -> f64 {
    CORRECTION_DET_FRACTION * lattice_moment(kernel, h_over_dx).determinant().abs()
}

/// `M` of an interior particle of a full cubic lattice of spacing 1 and `h = h_over_dx`:
/// `sum_j (x_j - x_i) (x) grad_i W_ij` over the lattice points within the support (0.99348 I
/// for the cubic spline at 1.3, 0.97890 I for Wendland C2). Scale-free: the sum is the same
/// for every spacing.
pub fn lattice_moment(kernel: Kernel, h_over_dx: f64) -> DMat3 {
    let k = (Kernel::SUPPORT * h_over_dx).ceil() as i32;
    let mut m = DMat3::ZERO;
    for x in -k..=k {
        for y in -k..=k {
            for z in -k..=k {
                let x_ji = DVec3::new(x as f64, y as f64, z as f64);
                if x_ji == DVec3::ZERO || x_ji.length() >= Kernel::SUPPORT * h_over_dx {
                    continue;
                }
                m += correction_moment_pair(1.0, 1.0, x_ji, grad_w(kernel, -x_ji, h_over_dx));
            }
        }
    }
    m
}

/// The least singular value the correction inverts as it stands: a moment whose smallest
/// singular value is below it (neighbours nearly in one plane or on one line, as on a thin
/// lip of a crushed bar) is regularised so that `|M^-1 g| <= |g| / 0.1` for every `g`
/// (docs/physics.md "Velocity gradient"). A flat free face (half the support) has about 0.5.
pub const CORRECTION_SINGULAR_FLOOR: f64 = 0.1;

/// A particle's gradient correction (contract s3 "Energy-consistent corrected force", field
/// `correction`): `M^-1` when `|det M| >= threshold` and the smallest singular value
/// `s_min` of `M` is at least [`CORRECTION_SINGULAR_FLOOR`] `s0`; below the floor the
/// regularised inverse `(M^T M + (s0^2 - s_min^2) I)^-1 M^T`, which is `M^-1` at the floor
/// (continuous) and amplifies no direction by more than `1 / s0`; `I` (the plain gradient)
/// below the determinant cut-off (`threshold` = [`CORRECTION_DET_FRACTION`] times the full
/// lattice's `|det M|`).
pub fn correction(moment: DMat3, threshold: f64) -> DMat3 {
    let det = moment.determinant();
    if !(det.abs() >= threshold && det.is_finite()) {
        return DMat3::IDENTITY;
    }
    let mtm = moment.transpose() * moment;
    // s_min = |det| / (s_a s_b) >= 2 |det| / |M|_F^2: a well-conditioned moment (every
    // interior particle's) passes the floor without the eigen solve.
    if 2.0 * det.abs() >= CORRECTION_SINGULAR_FLOOR * (mtm.x_axis.x + mtm.y_axis.y + mtm.z_axis.z) {
        return moment.inverse();
    }
    let floor2 = CORRECTION_SINGULAR_FLOOR * CORRECTION_SINGULAR_FLOOR;
    let least = symmetric_eigen(mtm).0.min_element();
    if least >= floor2 {
        moment.inverse()
    } else {
        let shift = DMat3::from_diagonal(DVec3::splat(floor2 - least.max(0.0)));
        (mtm + shift).inverse() * moment.transpose()
    }
}

/// The corrected velocity gradient `L M^-1` when `|det M| >= threshold`, else `L` itself:
/// `L` times [`correction`].
pub fn corrected_gradient(l: DMat3, moment: DMat3, threshold: f64) -> DMat3 {
    l * correction(moment, threshold)
}

/// One particle's side of the energy-consistent corrected momentum pair
/// ([`consistent_momentum_pair`]): `sigma_i C_i` with `C_i = (M_i^-1)^T`, the matrix that
/// turns `grad_i W_ij` into the corrected gradient `g_i = C_i grad_i W_ij` the velocity
/// gradient sums (`L_i = sum_j V_j (v_j - v_i) (x) g_i = (sum ...) M_i^-1`), its density and
/// its artificial stress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorrectedSide {
    pub sigma_correction: DMat3,
    pub rho: f64,
    pub artificial: DMat3,
}

impl CorrectedSide {
    /// `correction` is the particle's `M^-1` (or `I`), as [`correction`] returns it.
    pub fn new(sigma: DMat3, rho: f64, correction: DMat3, artificial: DMat3) -> CorrectedSide {
        CorrectedSide {
            sigma_correction: sigma * correction.transpose(),
            rho,
            artificial,
        }
    }
}

/// The energy-consistent corrected momentum pair (Bonet & Lok 1999; docs/physics.md
/// "Energy-consistent corrected force"), neighbour j's term of
/// `a_i = f_i / m_i`, `f_i = sum_j V_i V_j (sigma_i C_i + sigma_j C_j) grad_i W_ij`, plus the
/// same artificial viscosity and artificial stress terms as eq 7
/// (`m_j (-Pi_ij I + R_ij f_ij^n) . grad_i W_ij`). It is the dual of the corrected velocity
/// gradient: summed over every pair, `sum_i v_i . f_i = -sum_i V_i sigma_i : L_i` for any
/// velocities, so the stress power the strain energy books is exactly the work the forces
/// take out of the kinetic energy. The bracket is symmetric in i and j to the bit and
/// `grad_j W_ji = -grad_i W_ij`, so momentum is conserved pair by pair.
pub fn consistent_momentum_pair(
    m_j: f64,
    i: &CorrectedSide,
    j: &CorrectedSide,
    pi_ij: f64,
    f_n: f64,
    grad_i: DVec3,
) -> DVec3 {
    let bracket = (i.sigma_correction + j.sigma_correction) * (1.0 / (i.rho * j.rho))
        - DMat3::from_diagonal(DVec3::splat(pi_ij))
        + (i.artificial + j.artificial) * f_n;
    (bracket * grad_i) * m_j
}

/// A symmetric tensor from its six components `(xx, yy, zz, xy, yz, zx)` (the storage of
/// the deviatoric stress and its rate).
pub fn sym_from6(s: [f64; 6]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(s[0], s[3], s[5]),
        DVec3::new(s[3], s[1], s[4]),
        DVec3::new(s[5], s[4], s[2]),
    )
}

/// The six components `(xx, yy, zz, xy, yz, zx)` of a symmetric tensor (the upper triangle;
/// a Jaumann rate of a symmetric S is symmetric, so nothing is lost).
pub fn sym_to6(m: DMat3) -> [f64; 6] {
    [
        m.x_axis.x, m.y_axis.y, m.z_axis.z, m.y_axis.x, m.z_axis.y, m.x_axis.z,
    ]
}

/// A matrix from its row-major array `r[3 a + b] = L[a][b]` (the storage of the velocity
/// gradient).
pub fn mat_from_rows(r: [f64; 9]) -> DMat3 {
    DMat3::from_cols_array(&r).transpose()
}

/// The row-major array `r[3 a + b] = L[a][b]` of a matrix.
pub fn mat_to_rows(m: DMat3) -> [f64; 9] {
    m.transpose().to_cols_array()
}

/// XSPH (PHYSICS.md, Density and motion), neighbour j's term of the position velocity's
/// correction `epsilon_x sum_j (m_j / rho_ij) v_ji W_ij` (without epsilon_x), `rho_ij` the
/// pair mean.
pub fn xsph_pair(m_j: f64, rho_ij: f64, v_ji: DVec3, w_ij: f64) -> DVec3 {
    v_ji * (m_j / rho_ij * w_ij)
}

/// One particle's side of the viscous dissipation (contract "Energy books"): neighbour j's
/// term of `sum_j 1/2 m_j Pi_ij v_ij . grad_i W_ij` (>= 0: `Pi_ij > 0` only for approaching
/// pairs, where `v_ij . grad_i W_ij > 0`). Times `m_i` and summed over i it is exactly the
/// kinetic energy the viscous force takes out per unit time.
pub fn viscous_dissipation_pair(m_j: f64, pi_ij: f64, v_ij: DVec3, grad_i: DVec3) -> f64 {
    0.5 * m_j * pi_ij * v_ij.dot(grad_i)
}

/// `J - 1 - ln J` of the mechanical volume ratio `J = V / V_T = K / (K + p)` (the EOS
/// `p = K (1/J - 1)`), as `ln(1 + q) - q / (1 + q)`, `q = p / K`; by its series where the
/// two terms would cancel.
fn volumetric_potential(q: f64) -> f64 {
    if q.abs() < 1e-3 {
        // q^2/2 - 2q^3/3 + 3q^4/4 - 4q^5/5 + 5q^6/6: the next term is below 1e-18 q^2.
        q * q * (0.5 + q * (-2.0 / 3.0 + q * (0.75 + q * (-0.8 + q * (5.0 / 6.0)))))
    } else {
        q.ln_1p() - q / (1.0 + q)
    }
}

/// The elastic potential per thermal rest volume `V_T = m / rho_T` (docs/physics.md "Energy
/// books"): `psi = S:S / (4G) + K (J - 1 - ln J)`, `J = V / V_T = rho_T / rho`. Its volumetric
/// part is the exact potential of the EOS `p = K (rho / rho_T - 1)`:
/// `d(V_T psi_vol) = -p dV` at fixed `theta`, so the strain energy changes by exactly the
/// stress power the forces take from the kinetic energy (`p^2 / (2K)` per current volume, the
/// contract's form, is its small-strain limit and books an error `tr(L) SE` per unit time,
/// which a large thermal expansion accumulates). Zero for a modulus that is zero (a material
/// that carries no stress).
pub fn elastic_potential(s: DMat3, pressure: f64, bulk: f64, shear: f64) -> f64 {
    let dev = if shear > 0.0 {
        super::material::double_dot(s, s) / (4.0 * shear)
    } else {
        0.0
    };
    let vol = if bulk > 0.0 {
        bulk * volumetric_potential(pressure / bulk)
    } else {
        0.0
    };
    dev + vol
}

/// One particle's `work_thermal_expansion` over a step that raises its thermal strain by
/// `dtheta` (contract s3 "Books"): the change of its strain energy `V_T psi` that the thermal
/// strain alone makes, `dtheta d(V_T psi)/dtheta` at fixed density and stress
/// (`dV_T = 3 V_T dtheta`): `3 dtheta V_T (K ln(1 + p/K) + S:S / (4G))`, whose small-strain
/// limit is the contract's `3 dtheta V p`. Evaluated at the pressure `force` reads in the
/// same step (`rho_n`, `theta_{n+1}`): the kick-drift-consistent point (docs/physics.md
/// "Energy books"). Positive when heating a compressed particle: the heat then stores
/// strain energy that no force put in.
pub fn thermal_expansion_work(
    rest_volume: f64,
    dtheta: f64,
    s: DMat3,
    pressure: f64,
    bulk: f64,
    shear: f64,
) -> f64 {
    let dev = if shear > 0.0 {
        super::material::double_dot(s, s) / (4.0 * shear)
    } else {
        0.0
    };
    let vol = if bulk > 0.0 {
        bulk * (pressure / bulk).ln_1p()
    } else {
        0.0
    };
    3.0 * dtheta * rest_volume * (vol + dev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::material::{deviator, double_dot, stress, Elastic};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
    }

    /// A lattice of spacing dx around the origin, out to the kernel's support.
    fn lattice(dx: f64, h: f64) -> Vec<DVec3> {
        let k = (2.0 * h / dx).ceil() as i32;
        let mut v = Vec::new();
        for x in -k..=k {
            for y in -k..=k {
                for z in -k..=k {
                    let p = DVec3::new(x as f64, y as f64, z as f64) * dx;
                    if p.length() < 2.0 * h && p != DVec3::ZERO {
                        v.push(p);
                    }
                }
            }
        }
        v
    }

    #[test]
    fn grad_w_is_antisymmetric_and_points_inward() {
        let x = DVec3::new(0.3, -0.2, 0.5);
        let g = grad_w(Kernel::Cubic, x, 0.4);
        assert_eq!(grad_w(Kernel::Cubic, -x, 0.4), -g);
        // W decreases with r: grad_i W_ij points from i towards j, i.e. against x_ij.
        assert!(g.dot(x) < 0.0);
        let [a, b, c] = Kernel::Cubic.grad(x.to_array(), 0.4);
        assert_eq!(g, DVec3::new(a, b, c));
    }

    /// Interior particle of a cubic lattice, h = 1.3 dx, a linear velocity field `v = A x`:
    /// the SPH sums are exactly `L = A M` and `d rho/dt = -rho tr(A M)` with the lattice's
    /// second moment `M = -sum_j V_j F_ij x_ij (x) x_ij` (to round-off: that is the formula),
    /// and `M` is close to I (measured 0.99348 I for the cubic spline, 0.97890 I for
    /// Wendland C2 at this h: the first-order consistency error of the plain gradient).
    #[test]
    fn continuity_and_velocity_gradient_of_a_linear_field_on_a_lattice() {
        for (kernel, moment) in [(Kernel::Cubic, 0.99348), (Kernel::Wendland, 0.97890)] {
            let (dx, rho) = (0.01, 2700.0);
            let h = 1.3 * dx;
            let m = rho * dx * dx * dx;
            // A general velocity gradient (stretch, shear and spin).
            let a = DMat3::from_cols_array(&[0.3, 0.1, -0.2, 0.05, -0.1, 0.4, 0.2, 0.0, 0.15]);
            let mut drho = 0.0;
            let mut l = DMat3::ZERO;
            let mut second = DMat3::ZERO;
            for xj in lattice(dx, h) {
                // x_i = 0, so x_ij = -x_j; v_i = 0, v_j = A x_j.
                let x_ij = -xj;
                let g = grad_w(kernel, x_ij, h);
                let v_ji = a * xj;
                drho += continuity_pair(m, -v_ji, g);
                l += velocity_gradient_pair(m, rho, v_ji, g);
                second -= outer(x_ij, x_ij) * (m / rho * kernel.f(x_ij.length(), h));
            }
            let am = a * second;
            let tr = am.x_axis.x + am.y_axis.y + am.z_axis.z;
            assert!(
                rel(drho, -rho * tr) < 1e-12,
                "{kernel:?}: {drho} vs {}",
                -rho * tr
            );
            assert!(l.abs_diff_eq(am, 1e-12), "{kernel:?}: {l:?} vs {am:?}");
            assert!(
                second.abs_diff_eq(DMat3::from_diagonal(DVec3::splat(moment)), 1e-5),
                "{kernel:?}: {second:?}"
            );
        }
    }

    #[test]
    fn momentum_pair_term_is_antisymmetric() {
        let k = Kernel::Wendland;
        let h = 0.013;
        let (xi, xj) = (
            DVec3::new(0.001, 0.002, -0.003),
            DVec3::new(0.009, -0.004, 0.002),
        );
        let (mi, mj) = (2.7e-3, 1.1e-3);
        let sig_i = stress(
            3e6,
            deviator(DMat3::from_cols_array(&[
                1e6, 2e5, 0.0, 2e5, -3e5, 1e5, 0.0, 1e5, 4e5,
            ])),
        );
        let sig_j = stress(-1e6, DMat3::from_diagonal(DVec3::new(2e5, -1e5, -1e5)));
        let (rho_i, rho_j) = (2700.0, 1100.0);
        let side_i = MomentumSide::new(sig_i, rho_i, artificial_stress(sig_i, rho_i, 0.3));
        let side_j = MomentumSide::new(sig_j, rho_j, artificial_stress(sig_j, rho_j, 0.3));
        let (vi, vj) = (DVec3::new(5.0, 0.0, 1.0), DVec3::new(-3.0, 2.0, 0.0));
        let c = 0.5 * (5000.0 + 3000.0);
        let pi_ij = artificial_viscosity(1.0, 1.0, h, vi - vj, xi - xj, c, 0.5 * (rho_i + rho_j));
        let pi_ji = artificial_viscosity(1.0, 1.0, h, vj - vi, xj - xi, c, 0.5 * (rho_j + rho_i));
        assert!(pi_ij > 0.0 && pi_ij == pi_ji);
        let f = artificial_stress_factor(
            k,
            (xi - xj).length(),
            h,
            0.01,
            4,
            ArtificialStressForm::Gray,
        );
        let a_i = momentum_pair(mj, &side_i, &side_j, pi_ij, f, grad_w(k, xi - xj, h));
        let a_j = momentum_pair(mi, &side_j, &side_i, pi_ji, f, grad_w(k, xj - xi, h));
        let (pi, pj) = (a_i * mi, a_j * mj);
        assert!(pi.length() > 0.0);
        assert!(
            (pi + pj).length() <= 4.0 * f64::EPSILON * pi.length(),
            "{pi:?} vs {pj:?}"
        );
        // Pressure alone pushes the pair apart: a_i along x_ij.
        let p_only = MomentumSide::new(stress(1e6, DMat3::ZERO), 1000.0, DMat3::ZERO);
        let a = momentum_pair(1.0, &p_only, &p_only, 0.0, 0.0, grad_w(k, xi - xj, h));
        assert!(a.dot(xi - xj) > 0.0);
    }

    #[test]
    fn bulk_viscosity_closed_form_and_expansion() {
        let (rho, l, c) = (8930.0, 6e-4, 4700.0);
        let tr_d = -2e4;
        let want = rho * l * (1.5 * l * 4e8 + 0.06 * c * 2e4);
        assert!(rel(bulk_viscosity(1.5, 0.06, rho, l, c, tr_d), want) < 1e-15);
        // Linear and quadratic parts separately.
        assert!(
            rel(
                bulk_viscosity(0.0, 0.06, rho, l, c, tr_d),
                rho * l * 0.06 * c * 2e4
            ) < 1e-15
        );
        assert!(
            rel(
                bulk_viscosity(1.5, 0.0, rho, l, c, tr_d),
                rho * l * l * 1.5 * 4e8
            ) < 1e-15
        );
        // Expanding or isochoric: none.
        assert_eq!(bulk_viscosity(1.5, 0.06, rho, l, c, 2e4), 0.0);
        assert_eq!(bulk_viscosity(1.5, 0.06, rho, l, c, 0.0), 0.0);
    }

    #[test]
    fn artificial_viscosity_closed_form_and_receding_pairs() {
        let (h, c, rho) = (0.02, 1500.0, 1000.0);
        let x = DVec3::new(0.01, 0.0, 0.0);
        let v = DVec3::new(-2.0, 0.0, 0.0);
        let mu = h * (-0.02) / (1e-4 + 0.01 * h * h);
        let want = (-c * mu + 2.0 * mu * mu) / rho;
        assert!(rel(artificial_viscosity(1.0, 2.0, h, v, x, c, rho), want) < 1e-15);
        assert_eq!(artificial_viscosity(1.0, 2.0, h, -v, x, c, rho), 0.0);
        // Sliding past each other (v perpendicular to x): no viscosity.
        let slide = DVec3::new(0.0, 3.0, 0.0);
        assert_eq!(artificial_viscosity(1.0, 2.0, h, slide, x, c, rho), 0.0);
    }

    #[test]
    fn symmetric_eigen_decomposes_exactly() {
        let m = DMat3::from_cols_array(&[4.0, 1.0, -2.0, 1.0, 2.0, 0.5, -2.0, 0.5, -3.0]);
        let (l, q) = symmetric_eigen(m);
        assert!((q * DMat3::from_diagonal(l) * q.transpose()).abs_diff_eq(m, 1e-13));
        assert!((q.transpose() * q).abs_diff_eq(DMat3::IDENTITY, 1e-14));
        // Trace and the sum of principal minors are invariants.
        assert!(rel(l.x + l.y + l.z, 3.0) < 1e-14);
        // Repeated eigenvalues and a diagonal matrix.
        let d = DMat3::from_diagonal(DVec3::new(2.0, 2.0, -1.0));
        let (l, q) = symmetric_eigen(d);
        assert_eq!((l, q), (DVec3::new(2.0, 2.0, -1.0), DMat3::IDENTITY));
    }

    #[test]
    fn artificial_stress_acts_on_tension_only_in_the_principal_frame() {
        let (rho, eps) = (1000.0, ARTIFICIAL_STRESS_EPSILON);
        // Rotated principal stresses (+s, -s, 0): only the tensile one gets R.
        let s = 2e6;
        let angle = 0.7f64;
        let q = DMat3::from_rotation_z(angle) * DMat3::from_rotation_x(0.3);
        let sigma = q * DMat3::from_diagonal(DVec3::new(s, -s, 0.0)) * q.transpose();
        let r = artificial_stress(sigma, rho, eps);
        let want =
            q * DMat3::from_diagonal(DVec3::new(-eps * s / (rho * rho), 0.0, 0.0)) * q.transpose();
        assert!(r.abs_diff_eq(want, 1e-12 * eps * s / (rho * rho)), "{r:?}");
        // Pure compression: none.
        let comp = DMat3::from_diagonal(DVec3::new(-1e6, -2e6, -3e6));
        assert_eq!(artificial_stress(comp, rho, eps), DMat3::ZERO);
        // f(dp) = 1, larger closer in, 0 beyond the support.
        let (h, dp) = (0.013, 0.01);
        let factor = |r, form| {
            artificial_stress_factor(Kernel::Cubic, r, h, dp, ARTIFICIAL_STRESS_EXPONENT, form)
        };
        let f = |r| factor(r, ArtificialStressForm::Gray);
        assert!(rel(f(dp), 1.0) < 1e-15);
        assert!(f(0.5 * dp) > 1.0 && f(1.5 * dp) < 1.0 && f(2.0 * h) == 0.0);
        // The excess form: Gray's less 1 where that is positive, nothing at and beyond dp.
        let excess = |r| factor(r, ArtificialStressForm::Excess);
        assert_eq!(excess(0.5 * dp), f(0.5 * dp) - 1.0);
        assert_eq!(
            (excess(dp), excess(1.5 * dp), excess(2.0 * h)),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn pure_shear_rate_gives_2g_eps_dot_dt() {
        let g = Elastic::from_youngs(2e6, 0.3975).shear;
        let (gamma_dot, dt) = (0.4, 1e-5);
        // v_x = 2 gamma_dot y, v_y = 2 gamma_dot x: L symmetric, eps_xy = 2 gamma_dot, no spin.
        let mut l = DMat3::ZERO;
        l.y_axis.x = 2.0 * gamma_dot;
        l.x_axis.y = 2.0 * gamma_dot;
        let (e, w) = strain_rate_and_spin(l);
        assert_eq!(w, DMat3::ZERO);
        let ds = jaumann_stress_rate(DMat3::ZERO, e, w, g) * dt;
        assert!(rel(ds.y_axis.x, 2.0 * g * 2.0 * gamma_dot * dt) < 1e-15);
        assert!(rel(ds.x_axis.y, ds.y_axis.x) < 1e-15);
        assert_eq!((ds.x_axis.x, ds.y_axis.y, ds.z_axis.z), (0.0, 0.0, 0.0));
        // Simple shear v_x = gamma y splits into the same strain rate plus a spin; from zero
        // stress the spin does nothing.
        let mut simple = DMat3::ZERO;
        simple.y_axis.x = 4.0 * gamma_dot;
        let (e2, w2) = strain_rate_and_spin(simple);
        assert_eq!(e2, e);
        assert_eq!(
            jaumann_stress_rate(DMat3::ZERO, e2, w2, g),
            jaumann_stress_rate(DMat3::ZERO, e, w, g)
        );
        // A volumetric rate makes no deviatoric stress.
        let vol = DMat3::from_diagonal(DVec3::splat(0.1));
        assert!(jaumann_stress_rate(DMat3::ZERO, vol, DMat3::ZERO, g)
            .abs_diff_eq(DMat3::ZERO, 1e-15 * 2.0 * g * 0.1));
    }

    /// A stressed body in rigid rotation, `v = w x x`: L is the cross-product matrix of w,
    /// no strain rate, and the Jaumann update carries S with the body: `R^T S(t) R = S0`
    /// for `R = exp(t omega)`. Integrated with RK4 over a quarter turn.
    #[test]
    fn uniform_rotation_leaves_the_stress_unchanged_in_its_frame() {
        let w = DVec3::new(0.3, -0.5, 1.1);
        let cross = DMat3::from_cols(
            DVec3::new(0.0, w.z, -w.y),
            DVec3::new(-w.z, 0.0, w.x),
            DVec3::new(w.y, -w.x, 0.0),
        );
        let x = DVec3::new(0.2, 0.7, -0.4);
        assert!((cross * x - w.cross(x)).length() < 1e-15);
        let (e, omega) = strain_rate_and_spin(cross);
        assert!(e.abs_diff_eq(DMat3::ZERO, 1e-16));
        let g = 4.3e10;
        let s0 = deviator(DMat3::from_cols_array(&[
            3e8, 1e8, -5e7, 1e8, -1e8, 2e7, -5e7, 2e7, 4e7,
        ]));
        // The rate at t = 0 is exactly d/dt (R S0 R^T) = omega S0 - S0 omega.
        assert_eq!(
            jaumann_stress_rate(s0, e, omega, g),
            omega * s0 - s0 * omega
        );
        let turn = 0.5 * std::f64::consts::PI / w.length();
        let steps = 2000;
        let dt = turn / steps as f64;
        let f = |s: DMat3| jaumann_stress_rate(s, e, omega, g);
        let mut s = s0;
        for _ in 0..steps {
            let k1 = f(s);
            let k2 = f(s + k1 * (0.5 * dt));
            let k3 = f(s + k2 * (0.5 * dt));
            let k4 = f(s + k3 * dt);
            s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        let r = DMat3::from_axis_angle(w.normalize(), w.length() * turn);
        let back = r.transpose() * s * r;
        let size = double_dot(s0, s0).sqrt();
        assert!(
            back.abs_diff_eq(s0, 1e-12 * size),
            "{:?}",
            (back - s0) * (1.0 / size)
        );
        assert!(rel(double_dot(s, s), double_dot(s0, s0)) < 1e-12);
        // And it did rotate in the lab frame.
        assert!(!s.abs_diff_eq(s0, 0.1 * size));
    }

    #[test]
    fn mechanical_time_step_limits() {
        let el = Elastic::from_youngs(117e9, 0.35);
        let c = el.sound_speed(8930.0);
        let h = 1.3e-4;
        assert!(rel(cfl_dt(0.3, h, c, 227.0), 0.3 * h / (c + 227.0)) < 1e-15);
        assert!(cfl_dt(0.3, h, c, 227.0) < cfl_dt(0.3, h, c, 0.0));
        assert_eq!(force_dt(0.25, h, 0.0), f64::INFINITY);
        assert!(rel(force_dt(0.25, h, 1e9), 0.25 * (h / 1e9f64).sqrt()) < 1e-15);
    }

    #[test]
    fn lattice_moment_and_storage() {
        // The same moments the lattice sums above measure.
        for (kernel, moment) in [(Kernel::Cubic, 0.99348), (Kernel::Wendland, 0.97890)] {
            let m = lattice_moment(kernel, 1.3);
            assert!(m.abs_diff_eq(DMat3::from_diagonal(DVec3::splat(moment)), 1e-5));
        }
        // A singular moment keeps the plain gradient; a good one is inverted.
        let l = DMat3::from_cols_array(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0]);
        let flat = DMat3::from_diagonal(DVec3::new(1.0, 1.0, 1e-9));
        assert_eq!(corrected_gradient(l, flat, 1e-3), l);
        let m = DMat3::from_diagonal(DVec3::new(0.5, 0.8, 0.9));
        assert!(corrected_gradient(l * m, m, 1e-3).abs_diff_eq(l, 1e-14));
        // Storage round trips.
        let s = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(sym_to6(sym_from6(s)), s);
        assert_eq!(sym_from6(s), sym_from6(s).transpose());
        let r = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        assert_eq!(mat_to_rows(mat_from_rows(r)), r);
        // L[0][1] = r[1]: d v_x / d y is column y's x component.
        assert_eq!(mat_from_rows(r).y_axis.x, 2.0);
        // Elastic potential: S:S/(4G) + K (J - 1 - ln J), J = K / (K + p); none without the
        // modulus; p^2 / (2K) in the small-strain limit, on both sides of the series' switch.
        let dev = sym_from6([1.0, -1.0, 0.0, 0.5, 0.0, 0.0]);
        let (k, p) = (4.0, 2.0);
        let j: f64 = k / (k + p);
        assert!(
            rel(
                elastic_potential(dev, p, k, 0.25),
                2.5 + k * (j - 1.0 - j.ln())
            ) < 1e-15
        );
        assert_eq!(elastic_potential(dev, 0.0, 0.0, 0.0), 0.0);
        for q in [-0.5, -2e-3, -9.9e-4, 1e-6, 9.9e-4, 2e-3, 3.0] {
            let j: f64 = 1.0 / (1.0 + q);
            let want = j - 1.0 - j.ln();
            assert!(
                rel(elastic_potential(DMat3::ZERO, q, 1.0, 0.0), want) < 1e-9,
                "{q}"
            );
        }
        let small = elastic_potential(DMat3::ZERO, 1e-5, 1.0, 0.0);
        assert!(rel(small, 0.5e-10) < 2e-5);
        // d(V_T psi_vol)/dV at fixed V_T is -p: the potential of the EOS.
        let (vt, dv) = (2.0, 1e-7);
        let energy = |v: f64| vt * elastic_potential(DMat3::ZERO, k * (vt / v - 1.0), k, 0.0);
        let v = 1.9;
        let p = k * (vt / v - 1.0);
        assert!(rel((energy(v + dv) - energy(v - dv)) / (2.0 * dv), -p) < 1e-6);
    }

    /// `U diag(s) V^T` with two fixed, unrelated rotations for `U` and `V`.
    fn with_singular_values(s: DVec3) -> DMat3 {
        let u = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
        let v = DMat3::from_axis_angle(DVec3::new(-0.3, 0.4, 1.0).normalize(), 1.9);
        u * DMat3::from_diagonal(s) * v.transpose()
    }

    #[test]
    fn correction_is_the_inverse_above_the_singular_floor() {
        let threshold = correction_threshold(Kernel::Cubic, 1.3);
        let m = with_singular_values(DVec3::new(0.98, 0.5, 0.11));
        assert_eq!(correction(m, threshold), m.inverse());
        let lattice = lattice_moment(Kernel::Cubic, 1.3);
        assert_eq!(correction(lattice, threshold), lattice.inverse());
    }

    #[test]
    fn the_eigen_free_test_never_passes_a_moment_below_the_floor() {
        // correction's shortcut 2 |det| / |M|_F^2 >= s0 must imply s_min >= s0: over a sweep
        // of singular values, every moment it passes has s_min >= s0, and it passes the
        // undisturbed lattice's.
        let mut passed = 0;
        for a in [1.0, 0.6, 0.3, 0.15] {
            for b in [1.0, 0.5, 0.2, 0.1, 0.05] {
                for c in [0.9, 0.4, 0.12, 0.1, 0.08, 0.01] {
                    let m = with_singular_values(DVec3::new(a, b, c));
                    let mtm = m.transpose() * m;
                    let trace = mtm.x_axis.x + mtm.y_axis.y + mtm.z_axis.z;
                    if 2.0 * m.determinant().abs() >= CORRECTION_SINGULAR_FLOOR * trace {
                        passed += 1;
                        assert!(a.min(b).min(c) >= CORRECTION_SINGULAR_FLOOR, "{a} {b} {c}");
                    }
                }
            }
        }
        assert!(passed > 10, "{passed}");
        let lattice = lattice_moment(Kernel::Cubic, 1.3);
        let trace = (lattice.transpose() * lattice).to_cols_array()[0..9]
            .iter()
            .step_by(4)
            .sum::<f64>();
        assert!(2.0 * lattice.determinant().abs() >= CORRECTION_SINGULAR_FLOOR * trace);
    }

    #[test]
    fn correction_amplifies_no_direction_by_more_than_one_over_the_floor() {
        let threshold = correction_threshold(Kernel::Cubic, 1.3);
        // A thin lip's moment (measured on a crushed Taylor bar: 0.874 .. 0.003): above the
        // determinant cut-off, so its plain inverse would amplify one direction 333-fold.
        let m = with_singular_values(DVec3::new(0.874, 0.6, 0.003));
        assert!(m.determinant().abs() >= threshold);
        assert!(m.inverse().abs().to_cols_array().iter().any(|&c| c > 50.0));
        let c = correction(m, threshold);
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let a = k as f64 * 0.37;
            let b = k as f64 * 0.11;
            let g = DVec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos());
            worst = worst.max((c * g).length());
        }
        assert!(worst <= 1.0 / CORRECTION_SINGULAR_FLOOR, "{worst}");
        // Each singular direction u_k goes to v_k s_k / (s_k^2 + s0^2 - s_min^2): the
        // well-determined ones keep nearly their exact 1 / s_k, the lip's direction is damped.
        let v = DMat3::from_axis_angle(DVec3::new(-0.3, 0.4, 1.0).normalize(), 1.9);
        let u = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
        let s = [0.874, 0.6, 0.003];
        let shift = CORRECTION_SINGULAR_FLOOR.powi(2) - s[2] * s[2];
        for (k, sk) in s.iter().enumerate() {
            let want = v.col(k) * (sk / (sk * sk + shift));
            assert!((c * u.col(k) - want).length() < 1e-9, "{k}");
        }
    }

    #[test]
    fn correction_is_continuous_at_the_singular_floor() {
        let threshold = correction_threshold(Kernel::Cubic, 1.3);
        let s0 = CORRECTION_SINGULAR_FLOOR;
        let above = correction(
            with_singular_values(DVec3::new(0.9, 0.6, s0 * (1.0 + 1e-9))),
            threshold,
        );
        let below = correction(
            with_singular_values(DVec3::new(0.9, 0.6, s0 * (1.0 - 1e-9))),
            threshold,
        );
        let gap = (above - below)
            .abs()
            .to_cols_array()
            .into_iter()
            .fold(0.0, f64::max);
        assert!(gap < 1e-6, "{gap}");
    }
}
