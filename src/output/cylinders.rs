//! The deformed-cylinder measures of `summary.json` (`"cylinders"`, contract s4
//! "Deformed-cylinder measures"; docs/scenes.md, summary.json): for each cylinder block, from
//! its particles' positions, the length along its axis and the radii of its ends and of its
//! widest point, the quantities a Taylor-bar test is judged by (issue 9: final length,
//! impact-face radius, largest diameter = 2 x `radius_max`).
//!
//! A particle stands for a cube of side `dx` about its centre, so the body reaches half a
//! spacing beyond its outermost centres: `length = (max - min of the axial coordinate) + dx`,
//! and each radius is the largest centre distance from the block's original axis line plus
//! `dx / 2`. An end's radius is taken over the particles within `dx / 2` (axially) of that
//! end's extreme particle: the end layer of an undeformed lattice, and the face a rigid wall
//! flattens. Undeformed, these are the lattice's own extents (`round(length / dx) dx`, the
//! outermost lattice point's radius plus `dx / 2`), not the scene's nominal ones.

use serde::Serialize;

use crate::scene::ValidScene;
use crate::setup::State;

/// One cylinder block's measures on a state, in metres.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CylinderMeasure {
    /// The block's index in the scene.
    pub block: usize,
    pub length: f64,
    /// The radius at the end of smaller axial coordinate (`end_min`'s side) and at the other.
    pub radius_end_min: f64,
    pub radius_end_max: f64,
    /// The largest radius anywhere along the body.
    pub radius_max: f64,
}

/// The measures of every cylinder block of `scene`, in block order, with the particles at
/// `position` (scene order, as `state`'s; `state` gives each particle's block).
pub fn measure(scene: &ValidScene, state: &State, position: &[[f64; 3]]) -> Vec<CylinderMeasure> {
    scene
        .blocks
        .iter()
        .enumerate()
        .filter_map(|(b, block)| {
            let cyl = block.cylinder.as_ref()?;
            let (axis, dx) = (cyl.axis, block.dx);
            // (axial coordinate, distance from the original axis line) of each particle.
            let points: Vec<(f64, f64)> = position
                .iter()
                .zip(&state.block)
                .filter(|(_, &k)| k as usize == b)
                .map(|(x, _)| {
                    let r2: f64 = (0..3)
                        .filter(|&a| a != axis)
                        .map(|a| (x[a] - cyl.base[a]).powi(2))
                        .sum();
                    (x[axis], r2.sqrt())
                })
                .collect();
            let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
            let widest = |near: &dyn Fn(f64) -> bool| {
                points
                    .iter()
                    .filter(|p| near(p.0))
                    .map(|p| p.1)
                    .fold(0.0, f64::max)
                    + 0.5 * dx
            };
            Some(CylinderMeasure {
                block: b,
                length: hi - lo + dx,
                radius_end_min: widest(&|z| z <= lo + 0.5 * dx),
                radius_end_max: widest(&|z| z >= hi - 0.5 * dx),
                radius_max: widest(&|_| true),
            })
        })
        .collect()
}
