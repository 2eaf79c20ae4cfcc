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

    /// `grad_i W_ij` for `x_ij = x_i - x_j`.
    pub fn grad(self, xij: [f64; 3], h: f64) -> [f64; 3] {
        let r = (xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2]).sqrt();
        let f = self.f(r, h);
        [xij[0] * f, xij[1] * f, xij[2] * f]
    }
}

/// Smoothing length of a pair: the mean, so that the pair's kernel is symmetric.
#[inline]
pub fn pair_h(hi: f64, hj: f64) -> f64 {
    0.5 * (hi + hj)
}
