//! One folder per physical effect (DESIGN.md, "Effects"): `mod.rs` holds the spec (pass
//! name, fields read and written, the f32 conformance tolerance the GPU twin is held to),
//! `cpu.rs` the f64 reference twin. The motion effects (issue 8) share the per-particle
//! fields of [`motion_fields::MotionFields`].

pub mod force;
pub mod integrate_motion;
pub mod motion_fields;
pub mod rigid_motion;
pub mod stress_rate;
pub mod thermal_expansion;
pub mod velocity_gradient;

/// What a pass is: its name (the one `--explain`, `--profile` and `calor check` print), the
/// fields it reads and writes (contract "Fields" names), and how close the GPU's f32 twin
/// must come to the CPU's f64 one from the same state.
#[derive(Clone, Copy, Debug)]
pub struct Spec {
    pub name: &'static str,
    pub reads: &'static [&'static str],
    pub writes: &'static [&'static str],
    /// Largest `max_i |gpu_i - cpu_i|` of each written field, relative to the field's scale
    /// `max_i |cpu_i|` (componentwise maxima), that the conformance test accepts.
    pub f32_tolerance: f64,
}

/// The motion passes' specs in step order (`integrate_motion/mod.rs` says why `force`
/// comes before `velocity_gradient`); `rigid_motion` replaces all but `thermal_expansion`
/// in a `[motion]` scene.
pub const MOTION_SPECS: [Spec; 7] = [
    thermal_expansion::SPEC,
    force::SPEC,
    integrate_motion::VELOCITY_SPEC,
    velocity_gradient::SPEC,
    stress_rate::SPEC,
    integrate_motion::SPEC,
    rigid_motion::SPEC,
];

/// `max_i |a_i - b_i| / max_i |b_i|` over every component: the measure [`Spec::f32_tolerance`]
/// bounds (0 when both are zero everywhere).
pub fn relative_max_difference<const N: usize>(a: &[[f64; N]], b: &[[f64; N]]) -> f64 {
    let scale = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if diff == 0.0 {
        0.0
    } else {
        diff / scale
    }
}
