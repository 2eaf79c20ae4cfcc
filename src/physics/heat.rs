//! The pairwise antisymmetric heat exchange (docs/physics.md, eq 11):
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
    /// `eta / h`; docs/physics.md sets `eta^2 = 0.01 h^2`, so 0.1.
    pub eta_over_h: f64,
}

/// The symmetric pair conductance `g_ij >= 0` (units of power per temperature).
/// `lo` must be the side with the lower particle index so both sides get the same bits.
#[inline]
pub fn pair_conductance(p: &HeatParams, lo: &PairSide, hi: &PairSide, r2: f64) -> f64 {
    let h = super::kernel::pair_h(lo.h, hi.h);
    let k = p.mean.pair(lo.conductivity, hi.conductivity);
    // m_i m_j / (rho_i rho_j) = V_i V_j
    (lo.volume * hi.volume) * k * pair_shape(p, h, r2)
}

/// Which discrete Laplacian the heat exchange uses (`heat.laplacian`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Laplacian {
    /// Eq 11 as it stands: first order at free surfaces (kernel truncation).
    Standard,
    /// Eq 11 with image (mirror) weights across planar adiabatic block faces and the
    /// interior lattice normalisation (docs/physics.md, "The corrected Laplacian"; `docs/accuracy.md`).
    Corrected,
}

impl Laplacian {
    pub fn name(self) -> &'static str {
        match self {
            Laplacian::Standard => "standard",
            Laplacian::Corrected => "corrected",
        }
    }
}

/// The shape of the pair weight, `phi(r^2) = -r^2 F(r) / (r^2 + eta^2) >= 0`
/// (docs/physics.md's `F_ij r^2`), so that `g_ij = V_i V_j K_ij phi`.
#[inline]
pub fn pair_shape(p: &HeatParams, h: f64, r2: f64) -> f64 {
    ShapeConstants::new(p, h).shape(r2)
}

/// What `pair_shape` needs of the pair's smoothing length, worked out once per pair, or once
/// per pass when every particle has the same h (the CPU's fast path): both give the same bits.
#[derive(Clone, Copy, Debug)]
pub struct ShapeConstants {
    kernel: Kernel,
    inv_h: f64,
    norm: f64,
    eta2: f64,
}

impl ShapeConstants {
    #[inline]
    pub fn new(p: &HeatParams, h: f64) -> ShapeConstants {
        ShapeConstants {
            kernel: p.kernel,
            inv_h: 1.0 / h,
            norm: p.kernel.norm(h),
            eta2: p.eta_over_h * p.eta_over_h * h * h,
        }
    }

    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// `phi(r^2) = sigma(h) psi(q) / (r^2 + eta^2)` (`Kernel::minus_r2_f_over_norm`): one
    /// square root and one division per pair.
    #[inline]
    pub fn shape(&self, r2: f64) -> f64 {
        self.shape_for(self.kernel, r2)
    }

    /// `shape` with the kernel (which must be `self.kernel()`) passed as a constant, so a
    /// pair loop specialised per kernel has no branch on it: the same bits.
    #[inline(always)]
    pub fn shape_for(&self, kernel: Kernel, r2: f64) -> f64 {
        debug_assert_eq!(kernel, self.kernel);
        let q = r2.sqrt() * self.inv_h;
        self.norm * kernel.minus_r2_f_over_norm(q) / (r2 + self.eta2)
    }
}

/// The interior lattice constant `c_inf = sum_j V_j F_ij r_ij^2 / 3` on a full cubic lattice
/// (0.985 for the cubic spline at h = 1.3 dx, eta = 0.1 h): what fraction of the true
/// Laplacian the standard operator feels in the interior.
pub fn lattice_constant(p: &HeatParams, h_over_dx: f64) -> f64 {
    let n = (2.0 * h_over_dx).ceil() as i64;
    let mut s = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r2 = (i * i + j * j + k * k) as f64;
                s += pair_shape(p, h_over_dx, r2) * r2;
            }
        }
    }
    // In units of dx (V_j = 1); phi(0) = 0 drops the self term.
    s / 3.0
}

/// Planes of a block's adiabatic faces, `[axis][min, max]`; `None` where the face is not
/// mirrored (held by a temperature condition, or touching another block).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MirrorPlanes(pub [[Option<f64>; 2]; 3]);

impl MirrorPlanes {
    /// The planes both sides see (same axis, side and position): the image planes of a
    /// pair. Symmetric in `self` and `other`, so both sides of the pair get the same planes.
    pub fn shared(&self, other: &MirrorPlanes) -> MirrorPlanes {
        let mut out = MirrorPlanes::default();
        for a in 0..3 {
            for s in 0..2 {
                if let (Some(p), Some(q)) = (self.0[a][s], other.0[a][s]) {
                    if p.to_bits() == q.to_bits() {
                        out.0[a][s] = Some(p);
                    }
                }
            }
        }
        out
    }
}

/// The free planes each particle sees (docs/accuracy.md): `views` holds the distinct sets,
/// `view_of[i]` which one particle i sees. A pair's image planes are
/// `views[view_of[i]].shared(&views[view_of[j]])`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MirrorViews {
    pub views: Vec<MirrorPlanes>,
    pub view_of: Vec<u32>,
}

impl MirrorViews {
    /// The image planes of the pair (i, j), identical for (j, i).
    pub fn pair(&self, i: usize, j: usize) -> MirrorPlanes {
        let (a, b) = (self.view_of[i] as usize, self.view_of[j] as usize);
        if a == b {
            self.views[a]
        } else {
            self.views[a].shared(&self.views[b])
        }
    }
}

/// Sum of the pair shape over the pair itself and its images across the block's mirror
/// planes: for each axis the identity or a reflection in one of its two planes (products of
/// reflections near edges and corners). `|x_i - R x_j| = |x_j - R x_i|` and every operation
/// is symmetric in i and j, so both sides get identical bits and energy stays exact.
pub fn mirrored_shape(
    p: &HeatParams,
    h: f64,
    xi: [f64; 3],
    xj: [f64; 3],
    planes: &MirrorPlanes,
) -> f64 {
    let support2 = 4.0 * h * h;
    // Per axis: the identity offset, and the offsets of the images.
    let mut options = [[0.0f64; 3]; 3];
    let mut counts = [1usize; 3];
    for a in 0..3 {
        let d = xi[a] - xj[a];
        options[a][0] = d * d;
        for plane in planes.0[a].iter().flatten() {
            let e = (xi[a] + xj[a]) - 2.0 * plane;
            options[a][counts[a]] = e * e;
            counts[a] += 1;
        }
    }
    let mut s = 0.0;
    for ix in 0..counts[0] {
        for iy in 0..counts[1] {
            for iz in 0..counts[2] {
                let r2 = options[0][ix] + options[1][iy] + options[2][iz];
                if r2 < support2 {
                    s += pair_shape(p, h, r2);
                }
            }
        }
    }
    s
}
