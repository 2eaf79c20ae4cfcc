//! What a scene asks of images (`[[output.images]]`, `docs/images.md`): the checked requests
//! and their options. They live with the scene, not in `render/`, so scene types do not depend
//! on the renderer (issue 8 §1); `render` re-exports them and draws them.

use glam::DVec3;

pub use crate::snapshot::FieldName;

/// Smallest image, width and height in pixels (the colour bar and header need the room).
pub const MIN_SIZE: [u32; 2] = [160, 96];
/// Largest image side in pixels.
pub const MAX_SIZE: u32 = 8192;
/// Most isotherm levels one image draws (the shader's uniform holds this many).
pub const MAX_CONTOURS: usize = 16;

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
    pub(crate) fn frame(&self, centre: DVec3) -> Option<(DVec3, DVec3)> {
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Colormap {
    #[default]
    Inferno,
    Turbo,
    Viridis,
}

impl Colormap {
    pub const NAMES: &'static str = "inferno, turbo, viridis";

    pub fn from_name(name: &str) -> Option<Colormap> {
        match name {
            "inferno" => Some(Colormap::Inferno),
            "turbo" => Some(Colormap::Turbo),
            "viridis" => Some(Colormap::Viridis),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Colormap::Inferno => "inferno",
            Colormap::Turbo => "turbo",
            Colormap::Viridis => "viridis",
        }
    }
}

/// Only particles within half a spacing of the plane `x[axis] = at` are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    pub axis: usize,
    pub at: f64,
}

impl Slice {
    pub fn axis_from_name(name: &str) -> Option<usize> {
        match name {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => None,
        }
    }
}

/// How one image looks.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Width and height in pixels, within `overlay::MIN_SIZE..=overlay::MAX_SIZE`.
    pub size: [u32; 2],
    pub view: View,
    pub colormap: Colormap,
    /// Fixed colour range; `None`: automatic (see the module comment).
    pub range: Option<(f64, f64)>,
    pub slice: Option<Slice>,
    /// Isotherm levels, in temperature units.
    pub contours: Vec<f64>,
    /// The field the particles are coloured by (`temperature` unless the scene says).
    pub field: FieldName,
    /// The unit shown in the caption "<field> [unit]".
    pub unit: String,
}

pub const DEFAULT_SIZE: [u32; 2] = [640, 360];
pub const DEFAULT_UNIT: &str = "T";

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            size: DEFAULT_SIZE,
            view: View::Iso,
            colormap: Colormap::Inferno,
            range: None,
            slice: None,
            contours: Vec::new(),
            field: FieldName::Temperature,
            unit: DEFAULT_UNIT.into(),
        }
    }
}

/// Which output times an image entry is drawn at.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageTimes {
    End,
    All,
    At(Vec<f64>),
}

/// One `[[output.images]]` entry, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageRequest {
    /// File stem: images are `images/<name>_<NNNNN>.png`.
    pub name: String,
    pub times: ImageTimes,
    pub options: RenderOptions,
}
