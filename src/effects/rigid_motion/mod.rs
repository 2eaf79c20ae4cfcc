//! `rigid_motion` (a `[motion] kind = "rigid"` scene): every particle follows the rigid map
//! of its reference position, `x(t + dt) = c + R(w (t + dt)) (x0 - c) + v (t + dt)`, with the
//! velocity `v + w x (x - c - v t)` (`physics::mechanics::rigid_map`). Nothing deforms:
//! the density, masses and conductances of a pair stay what they were, only the pair's
//! orientation turns, so conduction in the moving body is the static body's (to round-off).
//!
//! f32 tolerance 1e-6 of the largest `|x|`: a rotation matrix from f32 sin/cos (a few ulp)
//! times `x0 - c`, plus `v t`; positions are stored in f32.

pub mod cpu;

pub const SPEC: super::Spec = super::Spec {
    name: "rigid_motion",
    reads: &["reference"],
    writes: &["position", "velocity"],
    f32_tolerance: 1e-6,
};
