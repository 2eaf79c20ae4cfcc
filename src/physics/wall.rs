//! Rigid planar wall (LS-DYNA `*RIGIDWALL_PLANAR`; issue 9): the contact map both backends
//! use (`effects/rigid_wall`; docs/physics.md "Rigid planar wall").
//!
//! The wall acts on the kick's velocity, before the rates and the drift use it: a particle
//! at `x_n` whose drift `x_n + dt v` would cross the plane gets the normal velocity that puts
//! it exactly on the plane, `v_n <- -d_n / dt` (`d_n >= 0` its distance; on the plane, 0), so
//! no particle ends a step behind a wall and the velocity gradient, stress rate and positions
//! all see the same constrained velocity (a position projection after the drift would leave
//! the stress of a compression that never happened: measured, 18% of the impact energy went
//! unbooked). The normal impulse per mass is `j_n = v_n' - v_n > 0`. Coulomb friction removes
//! tangential velocity up to `mu j_n`: `v_t <- v_t max(0, 1 - mu j_n / |v_t|)` (sticking when
//! `|v_t| <= mu j_n`), so a body pressed onto the wall by `m g` per step decelerates at
//! `mu g` while it slides.

use glam::DVec3;

/// One validated `[[wall]]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RigidWall {
    /// `wall.N`, for messages.
    pub key: String,
    pub name: String,
    /// A point of the plane.
    pub point: [f64; 3],
    /// Unit normal, from the wall towards the body (the allowed side).
    pub normal: [f64; 3],
    /// Coulomb coefficient `mu >= 0`.
    pub friction: f64,
}

impl RigidWall {
    /// Signed distance of `x` from the plane, positive on the body's side.
    pub fn distance(&self, x: [f64; 3]) -> f64 {
        (DVec3::from_array(x) - DVec3::from_array(self.point)).dot(DVec3::from_array(self.normal))
    }

    /// The contact of a particle at `x` with velocity `v` over a step `dt`: `None` when its
    /// drift stays on the body's side, else its velocity after the normal and friction
    /// impulses (module docs).
    pub fn contact(&self, x: [f64; 3], v: [f64; 3], dt: f64) -> Option<[f64; 3]> {
        let n = DVec3::from_array(self.normal);
        let v = DVec3::from_array(v);
        let d = self.distance(x).max(0.0);
        let vn = v.dot(n);
        if d + dt * vn >= 0.0 {
            return None;
        }
        let vn_wall = -d / dt;
        let jn = vn_wall - vn;
        let vt = v - vn * n;
        let speed_t = vt.length();
        let keep = if speed_t > 0.0 {
            (1.0 - self.friction * jn / speed_t).max(0.0)
        } else {
            0.0
        };
        Some((vn_wall * n + keep * vt).to_array())
    }
}
