//! Orthographic cameras: the preset views `x`, `y`, `z`, `iso`, or an explicit eye/target/up,
//! fitted so the drawn particles fill the plot area with a margin.

use glam::DVec3;

pub use crate::scene::images::View;

/// A plot area in pixels, from the image's top-left corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub w: u32,
    pub h: u32,
}

/// A camera fitted to a set of particles and a plot area.
#[derive(Clone, Debug)]
pub struct Camera {
    /// Positions are uploaded relative to this point, so f32 keeps its precision.
    pub origin: DVec3,
    right: DVec3,
    up: DVec3,
    toward: DVec3,
    /// Camera-plane coordinates of the plot centre, relative to `origin`.
    centre: [f64; 2],
    half: [f64; 2],
    /// Depth 0 (nearest) lies this far along `toward` from `origin`; depth runs over `span`.
    near: f64,
    span: f64,
    plot: Rect,
}

/// The particles' bounding box, grown by `pad` on every side.
pub fn bounds(position: &[[f64; 3]], pad: f64) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in position {
        let p = DVec3::from(*p);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if position.is_empty() {
        return (DVec3::splat(-0.5), DVec3::splat(0.5));
    }
    (lo - DVec3::splat(pad), hi + DVec3::splat(pad))
}

impl Camera {
    /// Fit `view` to the box `lo..hi` in `plot`, keeping the aspect ratio, with 5% margin.
    pub fn fit(view: &View, lo: DVec3, hi: DVec3, plot: Rect) -> Option<Camera> {
        let origin = 0.5 * (lo + hi);
        let (toward, up_hint) = view.frame(origin)?;
        let right = up_hint.cross(toward).normalize();
        let up = toward.cross(right);
        let mut min = DVec3::splat(f64::INFINITY);
        let mut max = DVec3::splat(f64::NEG_INFINITY);
        for k in 0..8 {
            let corner = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ) - origin;
            let c = DVec3::new(corner.dot(right), corner.dot(up), corner.dot(toward));
            min = min.min(c);
            max = max.max(c);
        }
        let extent = (max - min).max(DVec3::splat(1e-12 * (hi - lo).length().max(1e-300)));
        // Pixels per world unit that fit both directions with a 5% margin.
        let scale = (plot.w as f64 / (1.1 * extent.x)).min(plot.h as f64 / (1.1 * extent.y));
        let margin = 0.05 * extent.z.max(extent.x.max(extent.y));
        Some(Camera {
            origin,
            right,
            up,
            toward,
            centre: [0.5 * (min.x + max.x), 0.5 * (min.y + max.y)],
            half: [0.5 * plot.w as f64 / scale, 0.5 * plot.h as f64 / scale],
            near: max.z + margin,
            span: extent.z + 2.0 * margin,
            plot,
        })
    }

    /// Clip space from positions relative to `origin` (column-major, as WGSL takes it).
    pub fn view_proj(&self) -> [[f32; 4]; 4] {
        let rows = [
            (self.right / self.half[0], -self.centre[0] / self.half[0]),
            (self.up / self.half[1], -self.centre[1] / self.half[1]),
            (-self.toward / self.span, self.near / self.span),
        ];
        let mut m = [[0f32; 4]; 4];
        for (r, (v, w)) in rows.iter().enumerate() {
            m[0][r] = v.x as f32;
            m[1][r] = v.y as f32;
            m[2][r] = v.z as f32;
            m[3][r] = *w as f32;
        }
        m[3][3] = 1.0;
        m
    }

    pub fn right(&self) -> DVec3 {
        self.right
    }
    pub fn up(&self) -> DVec3 {
        self.up
    }
    /// Depth (0..1) per world unit towards the viewer.
    pub fn depth_per_unit(&self) -> f64 {
        1.0 / self.span
    }
    /// Pixels per world unit.
    pub fn scale(&self) -> f64 {
        0.5 * self.plot.w as f64 / self.half[0]
    }

    /// Where a world point lands in the image, in pixels from the top-left corner.
    pub fn project(&self, p: [f64; 3]) -> [f64; 2] {
        let d = DVec3::from(p) - self.origin;
        let nx = (d.dot(self.right) - self.centre[0]) / self.half[0];
        let ny = (d.dot(self.up) - self.centre[1]) / self.half[1];
        [
            self.plot.x as f64 + 0.5 * (nx + 1.0) * self.plot.w as f64,
            self.plot.y as f64 + 0.5 * (1.0 - ny) * self.plot.h as f64,
        ]
    }
}
