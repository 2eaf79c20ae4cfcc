//! Solid material laws, backend-free f64 (PHYSICS.md "Density and motion", "Thermo-mechanical
//! coupling"): elastic constants, the elastic EOS and LS-DYNA's instantaneous thermal
//! expansion (the yield laws and the radial return are in `physics::plasticity`). Stress is
//! positive in tension; `p = -tr(sigma)/3` is positive in compression; `sigma = -p I + S`.

use glam::DMat3;

use super::curve::Curve;

/// Isotropic elastic constants, bulk modulus `K` and shear modulus `G`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Elastic {
    pub bulk: f64,
    pub shear: f64,
}

impl Elastic {
    /// From Young's modulus `E` and Poisson's ratio `nu` (valid for `E > 0`,
    /// `-1 < nu < 0.5`): `K = E / (3 (1 - 2 nu))`, `G = E / (2 (1 + nu))`.
    pub fn from_youngs(e: f64, nu: f64) -> Elastic {
        Elastic {
            bulk: e / (3.0 * (1.0 - 2.0 * nu)),
            shear: e / (2.0 * (1.0 + nu)),
        }
    }

    /// `E = 9 K G / (3 K + G)`.
    pub fn youngs(&self) -> f64 {
        9.0 * self.bulk * self.shear / (3.0 * self.bulk + self.shear)
    }

    /// `nu = (3 K - 2 G) / (2 (3 K + G))`.
    pub fn poisson(&self) -> f64 {
        (3.0 * self.bulk - 2.0 * self.shear) / (2.0 * (3.0 * self.bulk + self.shear))
    }

    /// Elastic EOS `p = K (rho / rho0 - 1)`, positive in compression.
    pub fn pressure(&self, rho: f64, rho0: f64) -> f64 {
        self.bulk * (rho / rho0 - 1.0)
    }

    /// The EOS with thermal strain (contract "Fields"): `p = K (rho / rho_T - 1)` about the
    /// rest density at the current temperature, `rho_T = rho0 exp(-3 theta)`
    /// ([`thermal_rest_density`]). This is the rate form
    /// `dp/dt = -K (rho / rho_T) (tr eps_dot - 3 MULT alpha dT/dt)` integrated exactly.
    pub fn pressure_thermal(&self, rho: f64, rho0: f64, theta: f64) -> f64 {
        self.pressure(rho, thermal_rest_density(rho0, theta))
    }

    /// Longitudinal (P-wave) sound speed of a laterally confined bar,
    /// `c = sqrt((K + 4 G / 3) / rho)`: the one the CFL limit uses.
    pub fn sound_speed(&self, rho: f64) -> f64 {
        ((self.bulk + 4.0 * self.shear / 3.0) / rho).sqrt()
    }
}

/// `S = sigma - tr(sigma)/3 I`.
pub fn deviator(m: DMat3) -> DMat3 {
    let tr = m.x_axis.x + m.y_axis.y + m.z_axis.z;
    m - DMat3::from_diagonal(glam::DVec3::splat(tr / 3.0))
}

/// `sigma = -p I + S`.
pub fn stress(pressure: f64, deviatoric: DMat3) -> DMat3 {
    deviatoric - DMat3::from_diagonal(glam::DVec3::splat(pressure))
}

/// `A : B = sum_ab A_ab B_ab`.
pub fn double_dot(a: DMat3, b: DMat3) -> f64 {
    a.x_axis.dot(b.x_axis) + a.y_axis.dot(b.y_axis) + a.z_axis.dot(b.z_axis)
}

/// The von Mises equivalent of a deviator, `J = sqrt(3/2 S : S)`.
pub fn von_mises(s: DMat3) -> f64 {
    (1.5 * double_dot(s, s)).sqrt()
}

/// LS-DYNA's instantaneous thermal expansion (`*MAT_ADD_THERMAL_EXPANSION`): coefficient
/// `alpha(T)` (a constant or a curve of temperature) times the scale factor `MULT`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ThermalExpansion {
    pub alpha: Curve,
    pub mult: f64,
}

impl ThermalExpansion {
    /// The isotropic thermal strain rate `MULT alpha(T) dT/dt` (times `I`), taken off the
    /// strain rate before the stress update ([`mechanical_strain_rate`]).
    pub fn strain_rate(&self, t: f64, dt_dt: f64) -> f64 {
        self.mult * self.alpha.eval(t) * dt_dt
    }

    /// `integral_{T0}^{T1} MULT alpha(T) dT`, exact for a piecewise-linear curve.
    pub fn log_stretch(&self, t0: f64, t1: f64) -> f64 {
        let i = if t1 >= t0 {
            self.alpha.integral(t0, t1)
        } else {
            -self.alpha.integral(t1, t0)
        };
        self.mult * i
    }

    /// The exact stretch of a free body heated uniformly from `T0` to `T1`,
    /// `exp(integral MULT alpha dT)` (the rate form integrated exactly).
    pub fn stretch(&self, t0: f64, t1: f64) -> f64 {
        self.log_stretch(t0, t1).exp()
    }

    /// Its density, `rho0 exp(-3 integral MULT alpha dT)` (mass kept, volume `stretch^3`).
    pub fn density(&self, rho0: f64, t0: f64, t1: f64) -> f64 {
        rho0 * (-3.0 * self.log_stretch(t0, t1)).exp()
    }
}

/// The rest density after the isotropic thermal log strain `theta = integral MULT alpha dT`:
/// `rho0 exp(-3 theta)`.
pub fn thermal_rest_density(rho0: f64, theta: f64) -> f64 {
    rho0 * (-3.0 * theta).exp()
}

/// The mechanical strain rate: the total one less the isotropic thermal rate.
pub fn mechanical_strain_rate(strain_rate: DMat3, thermal_rate: f64) -> DMat3 {
    strain_rate - DMat3::from_diagonal(glam::DVec3::splat(thermal_rate))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    #[test]
    fn elastic_constants_round_trip_and_wave_speed() {
        let el = Elastic::from_youngs(117e9, 0.35);
        assert!(close(el.bulk, 117e9 / (3.0 * 0.3), 1e-15));
        assert!(close(el.shear, 117e9 / 2.7, 1e-15));
        assert!(close(el.youngs(), 117e9, 1e-14));
        assert!(close(el.poisson(), 0.35, 1e-14));
        // c^2 = E (1 - nu) / (rho (1 + nu)(1 - 2 nu)) for the confined bar.
        let c2: f64 = 117e9 * 0.65 / (8930.0 * 1.35 * 0.3);
        assert!(close(el.sound_speed(8930.0), c2.sqrt(), 1e-14));
        assert_eq!(el.pressure(1000.0, 1000.0), 0.0);
        assert!(close(el.pressure(1010.0, 1000.0), 0.01 * el.bulk, 1e-12));
        assert!(
            el.pressure(990.0, 1000.0) < 0.0,
            "tension is negative pressure"
        );
    }

    #[test]
    fn stress_splits_into_pressure_and_deviator() {
        let sigma = DMat3::from_cols_array(&[1.0, 2.0, 3.0, 2.0, -4.0, 5.0, 3.0, 5.0, 6.0]);
        let p = -(1.0 - 4.0 + 6.0) / 3.0;
        let s = deviator(sigma);
        assert!((s.x_axis.x + s.y_axis.y + s.z_axis.z).abs() < 1e-15);
        assert!(stress(p, s).abs_diff_eq(sigma, 1e-15));
        // Uniaxial sigma_xx = s: von Mises equals |s|.
        let uni = deviator(DMat3::from_diagonal(DVec3::new(-250.0, 0.0, 0.0)));
        assert!(close(von_mises(uni), 250.0, 1e-15));
    }

    #[test]
    fn thermal_stretch_constant_and_linear_alpha() {
        // Constant alpha: exp(MULT alpha dT).
        let c = ThermalExpansion {
            alpha: Curve::Constant(1.7e-5),
            mult: 0.5,
        };
        assert!(close(
            c.stretch(20.0, 520.0),
            (0.5 * 1.7e-5 * 500.0f64).exp(),
            1e-15
        ));
        assert!(close(
            c.stretch(520.0, 20.0),
            (-0.5 * 1.7e-5 * 500.0f64).exp(),
            1e-15
        ));
        assert!(close(
            c.density(7800.0, 20.0, 520.0),
            7800.0 * (-1.5 * 1.7e-5 * 500.0f64).exp(),
            1e-15
        ));
        // Linear alpha(T) = a + b T between the curve's points (held beyond them):
        // integral = a (T1 - T0) + b (T1^2 - T0^2) / 2.
        let (a, b) = (1e-5, 2e-8);
        let l = ThermalExpansion {
            alpha: Curve::Linear(vec![(0.0, a), (1000.0, a + b * 1000.0)]),
            mult: 0.5,
        };
        let (t0, t1) = (100.0, 900.0);
        let exact = 0.5 * (a * (t1 - t0) + b * (t1 * t1 - t0 * t0) / 2.0);
        assert!(close(l.stretch(t0, t1), exact.exp(), 1e-14));
        // The rate form integrated along the heating (fine RK4 in T) gives the same stretch:
        // d ln(s)/dt = MULT alpha(T) dT/dt.
        let (steps, mut log_s) = (1000, 0.0);
        let dtemp = (t1 - t0) / steps as f64;
        for k in 0..steps {
            let t = t0 + k as f64 * dtemp;
            let f = |t: f64| l.strain_rate(t, 1.0);
            log_s += dtemp / 6.0 * (f(t) + 4.0 * f(t + 0.5 * dtemp) + f(t + dtemp));
        }
        assert!(close(log_s.exp(), exact.exp(), 1e-14));
        // Small-strain 1 + alpha dT differs by about (alpha dT)^2 / 2.
        let small = 1.0 + exact;
        assert!(close(l.stretch(t0, t1) - small, exact * exact / 2.0, 0.01));
        // The thermal rate comes off the diagonal only.
        let e = DMat3::from_cols_array(&[1.0, 0.5, 0.0, 0.5, 2.0, 0.0, 0.0, 0.0, 3.0]);
        let m = mechanical_strain_rate(e, 0.25);
        assert_eq!(m.y_axis.x, 0.5);
        assert_eq!((m.x_axis.x, m.y_axis.y, m.z_axis.z), (0.75, 1.75, 2.75));
    }
}
