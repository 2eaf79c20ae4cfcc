//! Face selectors: `face = "xmin"`, `face = ["xmin", "ymax"]` and `faces = "all"` (every free
//! face of a block: a face another block lies against is not free). A cylinder block has the
//! faces `end_min`, `end_max` (its end planes) and `side` (the curved surface).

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

pub const CYLINDER_FACES: [Face; 3] = [Face::EndMin, Face::EndMax, Face::Side];

pub const FACE_NAMES: &str = "xmin, xmax, ymin, ymax, zmin, zmax";

pub const CYLINDER_FACE_NAMES: &str = "end_min, end_max, side";

impl Face {
    pub fn name(self) -> &'static str {
        match self {
            Face::Xmin => "xmin",
            Face::Xmax => "xmax",
            Face::Ymin => "ymin",
            Face::Ymax => "ymax",
            Face::Zmin => "zmin",
            Face::Zmax => "zmax",
            Face::EndMin => "end_min",
            Face::EndMax => "end_max",
            Face::Side => "side",
        }
    }

    pub fn from_name(name: &str) -> Option<Face> {
        ALL_FACES
            .into_iter()
            .chain(CYLINDER_FACES)
            .find(|f| f.name() == name)
    }
}

/// `face = "xmin"` or `face = ["xmin", "ymax"]`: the faces, or a message saying what is
/// allowed (the caller adds the key).
pub fn parse_faces(v: &toml::Value) -> Result<Vec<Face>, String> {
    let one = |v: &toml::Value| -> Result<Face, String> {
        let s = v.as_str().ok_or_else(|| {
            format!(
                "expected a face name ({FACE_NAMES}; cylinders: {CYLINDER_FACE_NAMES}), got {v}"
            )
        })?;
        Face::from_name(s).ok_or_else(|| {
            format!("unknown face {s:?} (faces: {FACE_NAMES}; cylinders: {CYLINDER_FACE_NAMES})")
        })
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

/// The free faces of block `bi`: those no other block's lattice lies against. A cylinder's
/// end is tested as the face of its lattice box; its curved side is always free (a block
/// touching it would overlap the cylinder's box, which validation refuses).
pub fn free_faces(blocks: &[Block], bi: usize) -> Vec<Face> {
    let depth = 0.5 * blocks[bi].dx;
    let covered = |a: usize, upper: bool| face_covered(blocks, bi, a, upper, depth, 1e-9 * depth);
    match &blocks[bi].cylinder {
        Some(c) => CYLINDER_FACES
            .into_iter()
            .filter(|f| match f {
                Face::EndMin => !covered(c.axis, false),
                Face::EndMax => !covered(c.axis, true),
                _ => true,
            })
            .collect(),
        None => ALL_FACES
            .into_iter()
            .filter(|f| f.axis_side().is_some_and(|(a, upper)| !covered(a, upper)))
            .collect(),
    }
}

/// Whether `face` belongs to block `b`'s kind (box faces on boxes, cylinder faces on
/// cylinders); otherwise the message naming the allowed faces.
pub fn check_face_kind(block: &Block, face: Face) -> Result<(), String> {
    match (&block.cylinder, face.axis_side()) {
        (None, None) => Err(format!(
            "{} is a cylinder face but block \"{}\" is a box (faces: {FACE_NAMES})",
            face.name(),
            block.name
        )),
        (Some(_), Some(_)) => Err(format!(
            "{} is a box face but block \"{}\" is a cylinder (faces: {CYLINDER_FACE_NAMES})",
            face.name(),
            block.name
        )),
        _ => Ok(()),
    }
}
