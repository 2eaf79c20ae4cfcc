//! Boundary conditions and sources as powers on a particle (docs/physics.md, "Boundary conditions
//! and sources"). Each returns `m_i c_i dT_i/dt` contributed by the condition; positive heats.

/// Stefan–Boltzmann constant in SI units (W m^-2 K^-4); scenes in other units set their own.
pub const STEFAN_BOLTZMANN_SI: f64 = 5.670374419e-8;

/// Heat flux `q` (per area, positive into the body) on a surface share `area`.
#[inline]
pub fn flux_power(q: f64, area: f64) -> f64 {
    q * area
}

/// Convection `q = h_c (T_inf - T)` on a surface share `area`.
#[inline]
pub fn convection_power(h_c: f64, t_inf: f64, t: f64, area: f64) -> f64 {
    h_c * (t_inf - t) * area
}

/// Radiation `q = eps sigma ((T_inf + T_abs)^4 - (T + T_abs)^4)` on a surface share `area`.
#[inline]
pub fn radiation_power(
    emissivity: f64,
    sigma: f64,
    t_inf: f64,
    t: f64,
    t_abs: f64,
    area: f64,
) -> f64 {
    let a = t_inf + t_abs;
    let b = t + t_abs;
    emissivity * sigma * (a * a * a * a - b * b * b * b) * area
}

/// Volumetric source: `c dT/dt += Q / rho`, so `m c dT/dt += Q m / rho = Q V`.
#[inline]
pub fn source_power(q_volume: f64, volume: f64) -> f64 {
    q_volume * volume
}
