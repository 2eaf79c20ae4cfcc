//! SPH smoothing kernels, 3-D, support 2h (docs/physics.md, Kernels).

use std::f64::consts::PI;

/// The smoothing kernel family. Both have compact support `2h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// M4 cubic spline (the default).
    Cubic,
    /// Wendland C2.
    Wendland,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Cubic => "cubic",
            Kernel::Wendland => "wendland",
        }
    }

    /// Support radius in units of h.
    pub const SUPPORT: f64 = 2.0;

    /// `W(r, h)`.
    pub fn w(self, r: f64, h: f64) -> f64 {
        let q = r / h;
        match self {
            Kernel::Cubic => {
                let s = 1.0 / (PI * h * h * h);
                if q < 1.0 {
                    s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
                } else if q < 2.0 {
                    let t = 2.0 - q;
                    s * 0.25 * t * t * t
                } else {
                    0.0
                }
            }
            Kernel::Wendland => {
                if q < 2.0 {
                    let s = 21.0 / (16.0 * PI * h * h * h);
                    let t = 1.0 - 0.5 * q;
                    s * t * t * t * t * (2.0 * q + 1.0)
                } else {
                    0.0
                }
            }
        }
    }

    /// `F(r, h) = W'(r) / r <= 0`, finite at `r = 0`; `grad_i W_ij = x_ij F_ij`.
    pub fn f(self, r: f64, h: f64) -> f64 {
        let q = r / h;
        let h2 = h * h;
        match self {
            Kernel::Cubic => {
                let s = 1.0 / (PI * h * h2);
                if q < 1.0 {
                    // dW/dq = s (-3 q + 2.25 q^2); F = dW/dq / (h^2 q)
                    s * (-3.0 + 2.25 * q) / h2
                } else if q < 2.0 {
                    let t = 2.0 - q;
                    -s * 0.75 * t * t / (h2 * q)
                } else {
                    0.0
                }
            }
            Kernel::Wendland => {
                if q < 2.0 {
                    // dW/dq = -5 s q (1 - q/2)^3
                    let s = 21.0 / (16.0 * PI * h * h2);
                    let t = 1.0 - 0.5 * q;
                    -5.0 * s * t * t * t / h2
                } else {
                    0.0
                }
            }
        }
    }

    /// The normalisation `sigma(h)` of `W = sigma(h) w(q)`: `1 / (pi h^3)` for the cubic,
    /// `21 / (16 pi h^3)` for Wendland C2.
    #[inline]
    pub fn norm(self, h: f64) -> f64 {
        match self {
            Kernel::Cubic => 1.0 / (PI * h * h * h),
            Kernel::Wendland => 21.0 / (16.0 * PI * h * h * h),
        }
    }

    /// `psi(q) = -r^2 F(r, h) / sigma(h) >= 0` with `q = r / h`: the heat exchange's pair
    /// weight needs `r^2 F` only, and in this form it costs no division (the branches of `f`
    /// multiplied by `-r^2 = -q^2 h^2`). Zero for `q >= 2`; branch-free (`select`), so a
    /// loop of them vectorises and does not mispredict on the `q < 1` boundary.
    #[inline(always)]
    pub fn minus_r2_f_over_norm(self, q: f64) -> f64 {
        match self {
            Kernel::Cubic => {
                // q < 1: q^2 (3 - 2.25 q); 1 <= q < 2: 0.75 (2 - q)^2 q.
                let inner = q * q * (3.0 - 2.25 * q);
                let t = (2.0 - q).max(0.0);
                let outer = 0.75 * t * t * q;
                select(q < 1.0, inner, outer)
            }
            Kernel::Wendland => {
                // 5 q^2 (1 - q/2)^3.
                let t = (1.0 - 0.5 * q).max(0.0);
                5.0 * q * q * t * t * t
            }
        }
    }

    /// `grad_i W_ij` for `x_ij = x_i - x_j`.
    pub fn grad(self, xij: [f64; 3], h: f64) -> [f64; 3] {
        let r = (xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2]).sqrt();
        let f = self.f(r, h);
        [xij[0] * f, xij[1] * f, xij[2] * f]
    }
}

/// `if c { a } else { b }` written with bit masks: the same value, but it stays a select for
/// the optimiser (LLVM turns a float `if` whose arms are used once into a branch, which stops
/// a batch of pair weights from vectorising: measured 1.6x slower heat pass).
#[inline(always)]
pub fn select(c: bool, a: f64, b: f64) -> f64 {
    let mask = (c as u64).wrapping_neg();
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// Smoothing length of a pair: the mean, so that the pair's kernel is symmetric.
#[inline]
pub fn pair_h(hi: f64, hj: f64) -> f64 {
    0.5 * (hi + hj)
}
