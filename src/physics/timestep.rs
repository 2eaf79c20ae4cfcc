//! Time-step rules (docs/physics.md, eq 12).

/// Above this `C_th` forward Euler is near or past its stability limit on a perfect lattice
/// (about 0.33 cubic, 0.29–0.31 Wendland C2); the solver warns.
pub const C_TH_WARN: f64 = 0.3;

/// Largest `C_th` a scene may set: beyond it every lattice is unstable.
pub const C_TH_MAX: f64 = 1.0;

/// `rho c h^2 / k` for one particle: the thermal time scale.
#[inline]
pub fn thermal_time(density: f64, specific_heat: f64, h: f64, conductivity: f64) -> f64 {
    density * specific_heat * h * h / conductivity
}

/// `dt_th = C_th min_i (rho_i c_i h_i^2 / k_i)` over an iterator of per-particle time scales.
pub fn thermal_dt(c_th: f64, times: impl Iterator<Item = f64>) -> f64 {
    c_th * times.fold(f64::INFINITY, f64::min)
}
