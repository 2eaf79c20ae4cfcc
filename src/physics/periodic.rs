//! Periodic axes of a `[mechanics] domain` (docs/physics.md, "Periodic axes"): along a
//! periodic axis the domain `[min, max)` is one period `P = max - min` of an infinite body.
//! Stored positions are never wrapped (displacements stay continuous); the neighbour grid bins
//! the coordinate wrapped into `[min, max)`, and every pair vector is the minimum image
//! `x_ij = x_i - x_j - P round((x_i - x_j) / P)`. With `P > 2 x` (the largest support `2h`),
//! which scene validation enforces, each pair has exactly one image within the support.
//!
//! Every pair pass on the CPU takes `x_ij` from `Periodic::min_image`; the WGSL mirror is
//! `min_image` in `shaders/common.wgsl`.

/// The periodic axes of a domain; an axis with `period[a] == 0` is not periodic.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Periodic {
    /// The domain's lower corner (`mechanics.domain.min`).
    pub origin: [f64; 3],
    /// `max - min` along a periodic axis, 0 along the others.
    pub period: [f64; 3],
}

impl Periodic {
    /// No periodic axis: `min_image` is the plain difference.
    pub const NONE: Periodic = Periodic {
        origin: [0.0; 3],
        period: [0.0; 3],
    };

    /// The box `[min, max)` periodic along the axes marked true.
    pub fn new(min: [f64; 3], max: [f64; 3], axes: [bool; 3]) -> Periodic {
        Periodic {
            origin: min,
            period: [0, 1, 2].map(|a| if axes[a] { max[a] - min[a] } else { 0.0 }),
        }
    }

    pub fn is_periodic(&self, axis: usize) -> bool {
        self.period[axis] > 0.0
    }

    /// Whether any axis is periodic.
    pub fn any(&self) -> bool {
        (0..3).any(|a| self.is_periodic(a))
    }

    /// The pair vector `x_i - x_j` by the minimum image along the periodic axes (exactly the
    /// plain difference along the others; antisymmetric bit for bit, since `round` is).
    #[inline]
    pub fn min_image(&self, xi: [f64; 3], xj: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| {
            let d = xi[a] - xj[a];
            let p = self.period[a];
            if p > 0.0 {
                d - p * (d / p).round()
            } else {
                d
            }
        })
    }

    /// `|x_ij|^2` of the minimum image.
    #[inline]
    pub fn dist2(&self, xi: [f64; 3], xj: [f64; 3]) -> f64 {
        let d = self.min_image(xi, xj);
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    }

    /// A coordinate wrapped into `[min, max)` along the periodic axes (what the neighbour
    /// grid bins), unchanged along the others.
    #[inline]
    pub fn wrap(&self, x: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| {
            let p = self.period[a];
            if p > 0.0 {
                let w = x[a] - p * ((x[a] - self.origin[a]) / p).floor();
                // Rounding can land exactly on max: that is min again.
                if w >= self.origin[a] + p {
                    self.origin[a]
                } else {
                    w.max(self.origin[a])
                }
            } else {
                x[a]
            }
        })
    }

    /// The smallest period the neighbour search allows for a largest support radius `2h`:
    /// more than twice the support, so a pair has one image within it.
    pub fn smallest_period(support: f64) -> f64 {
        2.0 * support
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_image_is_the_nearest_image_and_antisymmetric() {
        let p = Periodic::new([0.0, -1.0, 0.0], [1.0, 1.0, 3.0], [true, true, false]);
        let d = p.min_image([0.95, 0.9, 2.9], [0.05, -0.9, 0.1]);
        assert!((d[0] + 0.1).abs() < 1e-12, "{d:?}");
        assert!((d[1] + 0.2).abs() < 1e-12, "{d:?}");
        assert_eq!(d[2], 2.9 - 0.1);
        let e = p.min_image([0.05, -0.9, 0.1], [0.95, 0.9, 2.9]);
        assert_eq!(d.map(|x| -x), e);
        // Unwrapped positions several periods away.
        let f = p.min_image([7.95, 0.0, 0.0], [0.05, 0.0, 0.0]);
        assert!((f[0] + 0.1).abs() < 1e-12, "{f:?}");
        assert_eq!(
            Periodic::NONE.min_image([1.0, 2.0, 3.0], [0.5, 0.5, 0.5]),
            [0.5, 1.5, 2.5]
        );
    }

    #[test]
    fn wrap_lands_in_the_half_open_box() {
        let p = Periodic::new([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [true, false, true]);
        let w = p.wrap([1.25, 1.25, -0.25]);
        assert!((w[0] - 0.25).abs() < 1e-15 && w[1] == 1.25 && (w[2] - 0.75).abs() < 1e-15);
        let w = p.wrap([-1e-17, 0.0, 1.0]);
        assert!(w[0] >= 0.0 && w[0] < 1.0 && w[2] == 0.0, "{w:?}");
    }
}
