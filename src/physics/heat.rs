//! The pairwise antisymmetric heat exchange (PHYSICS.md eq 11; seed eq 11):
//!
//! `c_i dT_i/dt = sum_j m_j / (rho_i rho_j) K_ij (T_i - T_j) (x_ij . grad_i W_ij) / (r^2 + eta^2)`.
//!
//! Multiplied by `m_i` the pair term is `g_ij (T_j - T_i)` with the symmetric conductance
//! `g_ij = -m_i m_j / (rho_i rho_j) K_ij r^2 F_ij / (r^2 + eta^2) >= 0`, because
//! `x_ij . grad_i W_ij = r^2 F_ij`. Evaluating `g_ij` with its operands in a fixed order
//! (lower particle index first) makes it bit-identical from both sides, so the power
//! `P_i = m_i c_i dT_i/dt` sums to zero up to summation round-off.

use super::Kernel;

/// How the pair conductivity `K_ij` is formed from `k_i` and `k_j`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConductivityMean {
    /// `4 k_i k_j / (k_i + k_j)` (Cleary & Monaghan): right at material interfaces.
    Harmonic,
    /// `k_i + k_j` (Jubelgas et al.).
    Arithmetic,
}

impl ConductivityMean {
    pub fn name(self) -> &'static str {
        match self {
            ConductivityMean::Harmonic => "harmonic",
            ConductivityMean::Arithmetic => "arithmetic",
        }
    }

    /// `K_ij`; both are `2k` for equal conductivities (Brookshaw).
    #[inline]
    pub fn pair(self, ka: f64, kb: f64) -> f64 {
        match self {
            ConductivityMean::Harmonic => 4.0 * ka * kb / (ka + kb),
            ConductivityMean::Arithmetic => ka + kb,
        }
    }
}

/// What one side of a pair contributes to the conductance.
#[derive(Clone, Copy, Debug)]
pub struct PairSide {
    /// `m / rho`, the particle volume.
    pub volume: f64,
    pub conductivity: f64,
    pub h: f64,
}

/// Parameters of the heat operator that do not vary per particle.
#[derive(Clone, Copy, Debug)]
pub struct HeatParams {
    pub kernel: Kernel,
    pub mean: ConductivityMean,
    /// `eta / h`; PHYSICS.md sets `eta^2 = 0.01 h^2`, so 0.1.
    pub eta_over_h: f64,
}

/// The symmetric pair conductance `g_ij >= 0` (units of power per temperature).
/// `lo` must be the side with the lower particle index so both sides get the same bits.
#[inline]
pub fn pair_conductance(p: &HeatParams, lo: &PairSide, hi: &PairSide, r2: f64) -> f64 {
    let h = super::kernel::pair_h(lo.h, hi.h);
    let eta2 = p.eta_over_h * p.eta_over_h * h * h;
    let f = p.kernel.f(r2.sqrt(), h);
    let k = p.mean.pair(lo.conductivity, hi.conductivity);
    // m_i m_j / (rho_i rho_j) = V_i V_j
    -(lo.volume * hi.volume) * k * r2 * f / (r2 + eta2)
}
