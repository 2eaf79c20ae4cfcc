//! Face selectors: `face = "xmin"`, `face = ["xmin", "ymax"]` and `faces = "all"` (every free
//! face of a block: a face another block lies against is not free).

use super::schema::Face;
use super::valid::Block;

pub const ALL_FACES: [Face; 6] = [
    Face::Xmin,
    Face::Xmax,
    Face::Ymin,
    Face::Ymax,
    Face::Zmin,
    Face::Zmax,
];

pub const FACE_NAMES: &str = "xmin, xmax, ymin, ymax, zmin, zmax";

impl Face {
    pub fn name(self) -> &'static str {
        match self {
            Face::Xmin => "xmin",
            Face::Xmax => "xmax",
            Face::Ymin => "ymin",
            Face::Ymax => "ymax",
            Face::Zmin => "zmin",
            Face::Zmax => "zmax",
        }
    }

    pub fn from_name(name: &str) -> Option<Face> {
        ALL_FACES.into_iter().find(|f| f.name() == name)
    }
}

/// `face = "xmin"` or `face = ["xmin", "ymax"]`: the faces, or a message saying what is
/// allowed (the caller adds the key).
pub fn parse_faces(v: &toml::Value) -> Result<Vec<Face>, String> {
    let one = |v: &toml::Value| -> Result<Face, String> {
        let s = v
            .as_str()
            .ok_or_else(|| format!("expected a face name ({FACE_NAMES}), got {v}"))?;
        Face::from_name(s).ok_or_else(|| format!("unknown face {s:?} (faces: {FACE_NAMES})"))
    };
    let faces = match v {
        toml::Value::Array(a) => a.iter().map(one).collect::<Result<Vec<_>, _>>()?,
        other => vec![one(other)?],
    };
    if faces.is_empty() {
        return Err(format!(
            "an empty list selects nothing (faces: {FACE_NAMES})"
        ));
    }
    for (k, f) in faces.iter().enumerate() {
        if faces[..k].contains(f) {
            return Err(format!("{} is listed twice", f.name()));
        }
    }
    Ok(faces)
}

/// Whether another block's lattice overlaps the slab `depth` deep just outside face (`axis`,
/// `upper`) of block `bi`, over the face's extent, by more than `tol` (blocks that share only
/// an edge or a corner line do not). Face selectors ask with half a spacing (a block lying
/// against the face); the corrected Laplacian with the kernel support (a block its images
/// would reach into).
pub fn face_covered(
    blocks: &[Block],
    bi: usize,
    axis: usize,
    upper: bool,
    depth: f64,
    tol: f64,
) -> bool {
    let (lo, hi) = blocks[bi].bounds();
    let (mut slab_lo, mut slab_hi) = (lo, hi);
    if upper {
        slab_lo[axis] = hi[axis];
        slab_hi[axis] = hi[axis] + depth;
    } else {
        slab_lo[axis] = lo[axis] - depth;
        slab_hi[axis] = lo[axis];
    }
    blocks.iter().enumerate().any(|(ci, c)| {
        let (clo, chi) = c.bounds();
        ci != bi && (0..3).all(|d| clo[d] < slab_hi[d] - tol && chi[d] > slab_lo[d] + tol)
    })
}

/// The free faces of block `bi`: those no other block's lattice lies against.
pub fn free_faces(blocks: &[Block], bi: usize) -> Vec<Face> {
    let depth = 0.5 * blocks[bi].dx;
    ALL_FACES
        .into_iter()
        .filter(|f| {
            let (a, upper) = f.axis_side();
            !face_covered(blocks, bi, a, upper, depth, 1e-9 * depth)
        })
        .collect()
}
