//! Perceptually uniform colormaps as 256-entry lookup tables (from `colorous`), shared by the
//! particle shader (uploaded as a uniform array) and the colour bar (drawn on the host), so
//! both show exactly the same colours.

/// Entries in every lookup table.
pub const LUT_SIZE: usize = 256;

pub use crate::scene::images::Colormap;

impl Colormap {
    fn gradient(self) -> colorous::Gradient {
        match self {
            Colormap::Inferno => colorous::INFERNO,
            Colormap::Turbo => colorous::TURBO,
            Colormap::Viridis => colorous::VIRIDIS,
        }
    }

    /// The table as 8-bit RGB: entry `i` is the colour at `i / 255`, so the ends are the
    /// colormap's ends (`eval_rational(i, n)` samples `i / n` and would miss the top).
    pub fn lut(self) -> Vec<[u8; 3]> {
        let g = self.gradient();
        (0..LUT_SIZE)
            .map(|i| {
                let c = g.eval_continuous(i as f64 / (LUT_SIZE - 1) as f64);
                [c.r, c.g, c.b]
            })
            .collect()
    }

    /// The table entry for a normalised value `u` in `[0, 1]` (clamped), rounding to the
    /// nearest entry exactly as `render_particles.wgsl` does.
    pub fn index(u: f64) -> usize {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        (u * (LUT_SIZE - 1) as f64 + 0.5) as usize
    }

    /// The continuous colour for `u` in `[0, 1]`, independent of the table (for tests).
    pub fn eval(self, u: f64) -> [u8; 3] {
        let c = self.gradient().eval_continuous(u.clamp(0.0, 1.0));
        [c.r, c.g, c.b]
    }
}
