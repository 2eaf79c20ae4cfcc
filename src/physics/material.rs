//! Solid material laws, backend-free f64 (PHYSICS.md "Density and motion", "Plasticity (J2)
//! and Johnson–Cook", "Thermo-mechanical coupling"): elastic constants and the elastic EOS,
//! yield stress of the bilinear and Johnson–Cook laws, J2 radial return, and LS-DYNA's
//! instantaneous thermal expansion. Stress is positive in tension; `p = -tr(sigma)/3` is
//! positive in compression; `sigma = -p I + S`.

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

/// Johnson–Cook parameters (`*MAT_JOHNSON_COOK`; PHYSICS.md, issue 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JohnsonCook {
    pub a: f64,
    pub b: f64,
    pub n: f64,
    pub c: f64,
    pub m: f64,
    pub t_melt: f64,
    pub t_room: f64,
    /// Reference plastic strain rate `ep_rate0` (1/time).
    pub rate0: f64,
}

impl JohnsonCook {
    /// `T* = (T - T_room) / (T_melt - T_room)` clipped to [0, 1].
    pub fn homologous(&self, t: f64) -> f64 {
        ((t - self.t_room) / (self.t_melt - self.t_room)).clamp(0.0, 1.0)
    }

    /// `sigma_y = (A + B ep^n) (1 + C ln(max(ep_rate / ep_rate0, 1))) (1 - T*^m)`.
    pub fn yield_stress(&self, ep: f64, rate: f64, t: f64) -> f64 {
        let strain = self.a + self.b * ep.max(0.0).powf(self.n);
        let rate = 1.0 + self.c * (rate / self.rate0).max(1.0).ln();
        let thermal = 1.0 - self.homologous(t).powf(self.m);
        strain * rate * thermal
    }
}

/// Isotropic hardening laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hardening {
    /// Bilinear (`*MAT_PLASTIC_KINEMATIC` with beta = 1): `sigma_y = sigma_y0 + E_p ep`,
    /// `E_p = E E_tan / (E - E_tan)` ([`plastic_modulus`]).
    Bilinear {
        sigma_y0: f64,
        plastic_modulus: f64,
    },
    JohnsonCook(JohnsonCook),
}

/// The plastic hardening modulus of the bilinear law, `E_p = E E_tan / (E - E_tan)`.
pub fn plastic_modulus(e: f64, e_tan: f64) -> f64 {
    e * e_tan / (e - e_tan)
}

impl Hardening {
    /// Yield stress at effective plastic strain `ep`, its rate and temperature `t` (the
    /// bilinear law reads neither rate nor temperature).
    pub fn yield_stress(&self, ep: f64, rate: f64, t: f64) -> f64 {
        match self {
            Hardening::Bilinear {
                sigma_y0,
                plastic_modulus,
            } => sigma_y0 + plastic_modulus * ep,
            Hardening::JohnsonCook(jc) => jc.yield_stress(ep, rate, t),
        }
    }
}

/// What a radial return gives: the returned deviator, the plastic strain increment and the
/// yield stress it lands on (`S : d ep_tensor = sigma_y d ep`, the plastic work per volume).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Return {
    pub deviator: DMat3,
    pub plastic_strain: f64,
    pub yield_stress: f64,
}

/// J2 radial return (PHYSICS.md "Plasticity"): the trial deviator `s_trial` (the elastic
/// Jaumann update), shear modulus `g`, effective plastic strain `ep` before the step, step
/// `dt` (the plastic rate is `d ep / dt`) and temperature `t`. With `J = sqrt(3/2 S*:S*)`:
/// elastic when `J <= sigma_y(ep, 0, T)`; else `d ep` solves the consistency condition
/// `J - 3 G d ep = sigma_y(ep + d ep, d ep / dt, T)` (closed form for the bilinear law,
/// `d ep = (J - sigma_y) / (3G + E_p)`; safeguarded Newton for Johnson–Cook, whose
/// `sigma_y` grows with `d ep`, so the root is unique in `[0, J / 3G]`), and
/// `S = S* sigma_y / J` lies on the yield surface.
pub fn radial_return(law: &Hardening, s_trial: DMat3, g: f64, ep: f64, dt: f64, t: f64) -> Return {
    let j = von_mises(s_trial);
    let static_yield = law.yield_stress(ep, 0.0, t);
    if j <= static_yield {
        return Return {
            deviator: s_trial,
            plastic_strain: 0.0,
            yield_stress: static_yield,
        };
    }
    let dep = match law {
        Hardening::Bilinear {
            plastic_modulus, ..
        } => (j - static_yield) / (3.0 * g + plastic_modulus),
        Hardening::JohnsonCook(_) => {
            let rate = |d: f64| if dt > 0.0 { d / dt } else { 0.0 };
            let f = |d: f64| j - 3.0 * g * d - law.yield_stress(ep + d, rate(d), t);
            // f(0) > 0 > f(J / 3G) (a yield stress is never negative): bracket and refine.
            let (mut lo, mut hi) = (0.0, j / (3.0 * g));
            let mut d = 0.5 * (lo + hi);
            for _ in 0..200 {
                let fd = f(d);
                if fd > 0.0 {
                    lo = d;
                } else {
                    hi = d;
                }
                if hi - lo <= 1e-15 * hi || fd.abs() <= 1e-15 * j {
                    break;
                }
                // Newton step with a central-difference slope, kept inside the bracket.
                let step = 1e-7 * (hi - lo);
                let slope = (f(d + step) - f(d - step)) / (2.0 * step);
                let newton = d - fd / slope;
                d = if slope < 0.0 && newton > lo && newton < hi {
                    newton
                } else {
                    0.5 * (lo + hi)
                };
            }
            d
        }
    };
    let rate = if dt > 0.0 { dep / dt } else { 0.0 };
    let sigma_y = law.yield_stress(ep + dep, rate, t);
    Return {
        deviator: s_trial * (sigma_y / j),
        plastic_strain: dep,
        yield_stress: sigma_y,
    }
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

    /// OFHC copper (Johnson & Cook 1983), values computed independently (Python, f64).
    fn ofhc() -> JohnsonCook {
        JohnsonCook {
            a: 90e6,
            b: 292e6,
            n: 0.31,
            c: 0.025,
            m: 1.09,
            t_melt: 1356.0,
            t_room: 295.0,
            rate0: 1.0,
        }
    }

    #[test]
    fn johnson_cook_curve_values() {
        let jc = ofhc();
        let cases = [
            (0.0, 0.0, 295.0, 90e6),
            (0.1, 1000.0, 500.0, 227720132.05602688),
            (0.5, 1e4, 800.0, 222194974.1034466),
            // A rate below ep_rate0 does not soften; T below T_room does not harden.
            (1.0, 0.5, 295.0, 382e6),
            (0.3, 10.0, 200.0, 307797508.4254931),
            // Above the melting point: no strength.
            (0.2, 100.0, 1400.0, 0.0),
        ];
        for (ep, rate, t, want) in cases {
            let got = jc.yield_stress(ep, rate, t);
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1.0),
                "ep {ep}, rate {rate}, T {t}: {got} vs {want}"
            );
        }
        assert_eq!(jc.homologous(100.0), 0.0);
        assert_eq!(jc.homologous(2000.0), 1.0);
    }

    fn trial() -> DMat3 {
        // A general deviator (symmetric, traceless), J about 866e6.
        deviator(DMat3::from_cols_array(&[
            500e6, 200e6, -100e6, 200e6, -300e6, 150e6, -100e6, 150e6, 50e6,
        ]))
    }

    #[test]
    fn bilinear_return_lands_exactly_on_the_yield_surface() {
        let (e, nu, e_tan) = (117e9, 0.35, 0.1e9);
        let g = Elastic::from_youngs(e, nu).shear;
        let ep_mod = plastic_modulus(e, e_tan);
        let law = Hardening::Bilinear {
            sigma_y0: 0.4e9,
            plastic_modulus: ep_mod,
        };
        let s = trial();
        let j = von_mises(s);
        let ep0 = 0.05;
        let r = radial_return(&law, s, g, ep0, 1e-8, 300.0);
        let sy = 0.4e9 + ep_mod * ep0;
        let dep = (j - sy) / (3.0 * g + ep_mod);
        assert!(close(r.plastic_strain, dep, 1e-15));
        assert!(close(r.yield_stress, sy + ep_mod * dep, 1e-15));
        assert!(close(von_mises(r.deviator), r.yield_stress, 1e-15));
        // Consistency: the return takes off exactly 3G dep of J.
        assert!(close(j - 3.0 * g * dep, r.yield_stress, 1e-12));
        // Radial: same direction as the trial.
        assert!((r.deviator * (j / r.yield_stress)).abs_diff_eq(s, 1e-6 * j));
        // Inside the surface: untouched.
        let inside = s * (0.9 * sy / j);
        let r = radial_return(&law, inside, g, ep0, 1e-8, 300.0);
        assert_eq!((r.deviator, r.plastic_strain), (inside, 0.0));
        // Perfectly plastic (tangent 0): back to sigma_y0 exactly.
        let pp = Hardening::Bilinear {
            sigma_y0: 0.4e9,
            plastic_modulus: 0.0,
        };
        let r = radial_return(&pp, s, g, 0.0, 1e-8, 300.0);
        assert!(close(von_mises(r.deviator), 0.4e9, 1e-15));
        assert!(close(r.plastic_strain, (j - 0.4e9) / (3.0 * g), 1e-15));
    }

    #[test]
    fn johnson_cook_return_solves_consistency_with_its_own_rate() {
        let jc = ofhc();
        let law = Hardening::JohnsonCook(jc);
        let g = Elastic::from_youngs(124e9, 0.34).shear;
        let s = trial();
        let j = von_mises(s);
        for (ep0, dt, t) in [(0.0, 1e-8, 295.0), (0.3, 1e-6, 600.0), (1.2, 1e-3, 1000.0)] {
            let r = radial_return(&law, s, g, ep0, dt, t);
            assert!(r.plastic_strain > 0.0);
            // On the yield surface at the rate it implies, and consistent with 3G dep.
            let sy = jc.yield_stress(ep0 + r.plastic_strain, r.plastic_strain / dt, t);
            assert!(close(r.yield_stress, sy, 1e-15));
            assert!(close(von_mises(r.deviator), sy, 1e-14));
            // Measured: |residual| / J below 3e-16 (the solver stops at 1e-15).
            assert!(
                (j - 3.0 * g * r.plastic_strain - sy).abs() <= 1e-14 * j,
                "ep0 {ep0}: residual {}",
                j - 3.0 * g * r.plastic_strain - sy
            );
        }
        // Above melting there is no strength: everything returns to zero.
        let r = radial_return(&law, s, g, 0.1, 1e-6, 1400.0);
        assert!(von_mises(r.deviator) == 0.0 && close(r.plastic_strain, j / (3.0 * g), 1e-12));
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
