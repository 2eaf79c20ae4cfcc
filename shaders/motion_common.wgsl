// Shared by the motion passes (prepended after common.wgsl): the mechanics parameter structs
// and the small tensor helpers. Rust mirrors: src/gpu/params.rs (structs),
// src/physics/mechanics.rs and src/physics/material.rs (formulas).
//
// Symmetric tensors are two vec3: the diagonal (xx, yy, zz) and the off-diagonal
// (xy, yz, zx), the contract's [f64; 6] order. Stress is positive in tension.

// Scene-wide mechanics constants (Rust: gpu::params::MotionParams).
struct MotionParams {
    gravity_x: f32,
    gravity_y: f32,
    gravity_z: f32,
    viscosity_alpha: f32,
    viscosity_beta: f32,
    // Gray, Monaghan & Swift's epsilon (0: off) and exponent n.
    artificial_stress: f32,
    artificial_stress_n: u32,
    xsph: f32,
    // 1: Bonet-Lok corrected velocity gradient, 0: standard.
    corrected: u32,
    // 1: continuity density (rho += dt drho/dt), 0: summation.
    continuity: u32,
    // |det M_i| below this uses the standard gradient (1e-3 |det| of the full-lattice M).
    det_min: f32,
    // 1: a fixed domain box (a particle leaving it stops the run), 0: the grid follows.
    domain: u32,
    dom_lo_x: f32,
    dom_lo_y: f32,
    dom_lo_z: f32,
    dom_hi_x: f32,
    dom_hi_y: f32,
    dom_hi_z: f32,
    // Velocity conditions: the row length of the prescribed-velocity table.
    velocity_conditions: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
    _pad4: u32,
}

// One material's mechanical constants (Rust: gpu::params::MotionMaterial).
struct MotionMaterial {
    bulk: f32,
    shear: f32,
    // Rest density rho0.
    rest_density: f32,
    // MULT of the expansion coefficient.
    expansion_scale: f32,
    // The alpha(T) curve's points (T, alpha) in the curve table: [first, first + count);
    // count 0: no expansion, 1: a constant.
    curve_first: u32,
    curve_count: u32,
    _pad0: u32,
    _pad1: u32,
}

// One step of the motion passes, bound at a dynamic offset (Rust: gpu::params::MotionStep).
struct MotionStep {
    dt: f32,
    // The step's index in the run (what an escape reports).
    step: u32,
    // Row of this step in the prescribed-velocity table.
    slot: u32,
    _pad0: u32,
}

// The rigid map at t + dt (Rust: gpu::params::RigidStep): x = R x0 + t (rows of R in xyz,
// the translation in w), v = velocity + omega x (x - center).
struct RigidStep {
    r0: vec4<f32>,
    r1: vec4<f32>,
    r2: vec4<f32>,
    velocity: vec4<f32>,
    omega: vec4<f32>,
    center: vec4<f32>,
}

// The escape record's "no step yet".
const NO_STEP: u32 = 0xffffffffu;

// (sym(d, o)) g for a symmetric tensor.
fn sym_mul(d: vec3<f32>, o: vec3<f32>, g: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(d.x * g.x + o.x * g.y + o.z * g.z,
                     o.x * g.x + d.y * g.y + o.y * g.z,
                     o.z * g.x + o.y * g.y + d.z * g.z);
}

fn sym_to_mat(d: vec3<f32>, o: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(vec3<f32>(d.x, o.x, o.z), vec3<f32>(o.x, d.y, o.y), vec3<f32>(o.z, o.y, d.z));
}

// Rest density at the current temperature, rho0 exp(-3 theta) (the contract's rho_T), and
// the elastic EOS p = K (rho / rho_T - 1) (physics::material::Elastic::pressure).
fn pressure_of(m: MotionMaterial, rho: f32, theta: f32) -> f32 {
    let rho_t = m.rest_density * exp(-3.0 * theta);
    return m.bulk * (rho / rho_t - 1.0);
}

// physics::material::Elastic::sound_speed, c = sqrt((K + 4G/3) / rho).
fn sound_speed_of(m: MotionMaterial, rho: f32) -> f32 {
    return sqrt((m.bulk + 4.0 * m.shear / 3.0) / rho);
}
