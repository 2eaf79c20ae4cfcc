//! Orthographic cameras: the preset views `x`, `y`, `z`, `iso`, or an explicit eye/target/up,
//! fitted so the drawn particles fill the plot area with a margin.

use glam::DVec3;

/// Where the camera looks from.
#[derive(Clone, Debug, PartialEq)]
pub enum View {
    /// Looking down the x axis from +x: y to the right, z up.
    X,
    /// Looking down the y axis from -y: x to the right, z up.
    Y,
    /// Looking down the z axis from +z: x to the right, y up.
    Z,
    /// From (+1, -1, +1): x to the lower right, y to the upper right, z up.
    Iso,
    /// From `eye` towards `target` (the particles' centre when absent), `up` upwards.
    Custom {
        eye: [f64; 3],
        target: Option<[f64; 3]>,
        up: [f64; 3],
    },
}

impl View {
    pub const NAMES: &'static str = "x, y, z, iso";

    pub fn from_name(name: &str) -> Option<View> {
        match name {
            "x" => Some(View::X),
            "y" => Some(View::Y),
            "z" => Some(View::Z),
            "iso" => Some(View::Iso),
            _ => None,
        }
    }

    /// The name images of this view are filed under.
    pub fn name(&self) -> &'static str {
        match self {
            View::X => "x",
            View::Y => "y",
            View::Z => "z",
            View::Iso => "iso",
            View::Custom { .. } => "custom",
        }
    }

    /// Unit vector towards the viewer and the up hint, given the scene's centre; `None` when
    /// they are degenerate (eye on the target, or up along the line of sight).
    fn frame(&self, centre: DVec3) -> Option<(DVec3, DVec3)> {
        let (toward, up) = match self {
            View::X => (DVec3::X, DVec3::Z),
            View::Y => (DVec3::NEG_Y, DVec3::Z),
            View::Z => (DVec3::Z, DVec3::Y),
            View::Iso => (DVec3::new(1.0, -1.0, 1.0), DVec3::Z),
            View::Custom { eye, target, up } => (
                DVec3::from(*eye) - target.map_or(centre, DVec3::from),
                DVec3::from(*up),
            ),
        };
        let toward = toward.try_normalize()?;
        let up = up.try_normalize()?;
        if toward.cross(up).length() < 1e-6 {
            return None;
        }
        Some((toward, up))
    }

    /// Whether eye, target and up make a camera. Without a target the particles' centre is
    /// the target, known only when drawing, so only `up` can be checked here.
    pub fn is_valid(&self) -> bool {
        match self {
            View::Custom {
                target: None, up, ..
            } => DVec3::from(*up).try_normalize().is_some(),
            _ => self.frame(DVec3::ZERO).is_some(),
        }
    }
}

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
