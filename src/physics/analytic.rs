//! Closed-form solutions the tests (and later the study) compare against
//! (docs/physics.md, "Closed forms the tests and `calor study` compare against").

use std::f64::consts::PI;

/// Number of series terms: enough that the next term is below 1e-17 of the first, with a
/// hard cap for `t -> 0`.
fn series_terms(a: f64, t: f64, l1: f64) -> usize {
    if t <= 0.0 {
        return 100_000;
    }
    // exp(-a (n l1)^2 t) < 1e-17  <=>  n > sqrt(39.1 / (a t)) / l1
    let n = (39.1 / (a * t)).sqrt() / l1;
    (n.ceil() as usize + 2).min(100_000)
}

/// Case 1: slab `0 <= xi <= L` with `T(0) = t_wall`, insulated at `L`, initially `t_init`.
/// `T = t_wall + (t_init - t_wall) sum_n 4/((2n+1) pi) sin(l_n xi) exp(-a l_n^2 t)`,
/// `l_n = (2n+1) pi / (2L)`.
pub fn slab_dirichlet(
    xi: f64,
    t: f64,
    length: f64,
    diffusivity: f64,
    t_wall: f64,
    t_init: f64,
) -> f64 {
    let l1 = PI / (2.0 * length);
    let terms = series_terms(diffusivity, t, l1);
    let mut s = 0.0;
    for n in 0..terms {
        let m = (2 * n + 1) as f64;
        let l = m * l1;
        s += 4.0 / (m * PI) * (l * xi).sin() * (-diffusivity * l * l * t).exp();
    }
    t_wall + (t_init - t_wall) * s
}

/// Material constants of a homogeneous body.
#[derive(Clone, Copy, Debug)]
pub struct Body {
    pub density: f64,
    pub specific_heat: f64,
    pub conductivity: f64,
}

impl Body {
    pub fn diffusivity(&self) -> f64 {
        self.conductivity / (self.density * self.specific_heat)
    }
    /// Thermal effusivity `e = sqrt(k rho c)`.
    pub fn effusivity(&self) -> f64 {
        (self.conductivity * self.density * self.specific_heat).sqrt()
    }
}

/// Case 2: constant flux `q` into the face `x = 0` of an insulated slab of length `L`,
/// initially `t_init`; `x` measured from the heated face.
/// `T = q t/(rho c L) + (q L/k) [ (3 (L-x)^2 - L^2)/(6 L^2)
///      - (2/pi^2) sum_n (1/n^2) exp(-a n^2 pi^2 t/L^2) cos(n pi x/L) ]`.
pub fn slab_flux(x: f64, t: f64, q: f64, length: f64, body: Body, t_init: f64) -> f64 {
    let a = body.diffusivity();
    let l = length;
    let terms = series_terms(a, t, PI / l).max(1);
    let mut s = 0.0;
    for n in 1..=terms {
        let nf = n as f64;
        s += (-a * nf * nf * PI * PI * t / (l * l)).exp() * (nf * PI * x / l).cos() / (nf * nf);
    }
    let lx = l - x;
    t_init
        + q * t / (body.density * body.specific_heat * l)
        + q * l / body.conductivity
            * ((3.0 * lx * lx - l * l) / (6.0 * l * l) - 2.0 / (PI * PI) * s)
}

/// Energy that a constant flux `q` puts through area `area` in time `t`: exactly `q A t`.
pub fn flux_energy(q: f64, area: f64, t: f64) -> f64 {
    q * area * t
}

/// Case 3: two semi-infinite bodies in contact at `x = 0`, body 1 on `x < 0` at `t1`,
/// body 2 on `x > 0` at `t2`. The contact temperature `(e1 T1 + e2 T2) / (e1 + e2)`.
pub fn contact_temperature(b1: Body, t1: f64, b2: Body, t2: f64) -> f64 {
    let (e1, e2) = (b1.effusivity(), b2.effusivity());
    (e1 * t1 + e2 * t2) / (e1 + e2)
}

/// Case 3, the whole profile: `T_c + (T_side - T_c) erf(|x| / (2 sqrt(a_side t)))`.
pub fn contact_profile(x: f64, t: f64, b1: Body, t1: f64, b2: Body, t2: f64) -> f64 {
    let tc = contact_temperature(b1, t1, b2, t2);
    let (body, side) = if x < 0.0 { (b1, t1) } else { (b2, t2) };
    tc + (side - tc) * libm::erf(x.abs() / (2.0 * (body.diffusivity() * t).sqrt()))
}

/// Case 4: a Gaussian pulse `T = background + A exp(-r^2 / (2 sigma^2))` at t = 0 in an
/// unbounded body. With `sigma^2 = 2 a t0`:
/// `A (t0/(t0+t))^(3/2) exp(-r^2 / (4 a (t0+t)))`.
pub fn gaussian_pulse(
    r: f64,
    t: f64,
    amplitude: f64,
    sigma: f64,
    diffusivity: f64,
    background: f64,
) -> f64 {
    let t0 = sigma * sigma / (2.0 * diffusivity);
    let tt = t0 + t;
    background + amplitude * (t0 / tt).powf(1.5) * (-r * r / (4.0 * diffusivity * tt)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_dirichlet_limits() {
        // Wall value at xi = 0, initial value inside at t -> 0, wall value everywhere late.
        assert!((slab_dirichlet(0.0, 0.01, 1.0, 1.0, 1.0, 0.0) - 1.0).abs() < 1e-12);
        assert!(slab_dirichlet(0.5, 1e-6, 1.0, 1.0, 1.0, 0.0).abs() < 1e-6);
        assert!((slab_dirichlet(0.7, 50.0, 1.0, 1.0, 1.0, 0.0) - 1.0).abs() < 1e-12);
        // Early time: semi-infinite solution erfc(xi / (2 sqrt(a t))).
        let t: f64 = 1e-3;
        for xi in [0.01, 0.03, 0.05] {
            let erfc = 1.0 - libm::erf(xi / (2.0 * t.sqrt()));
            assert!((slab_dirichlet(xi, t, 1.0, 1.0, 1.0, 0.0) - erfc).abs() < 1e-9);
        }
    }

    #[test]
    fn slab_flux_energy_and_flux() {
        let b = Body {
            density: 2.0,
            specific_heat: 3.0,
            conductivity: 0.5,
        };
        let (q, l, t) = (4.0, 1.0, 0.3);
        // Energy per area: integral of rho c T dx = q t.
        let n = 20_000;
        let e: f64 = (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) * l / n as f64;
                b.density * b.specific_heat * slab_flux(x, t, q, l, b, 0.0) * l / n as f64
            })
            .sum();
        assert!((e - q * t).abs() < 1e-6 * q * t, "{e}");
        // Fourier's law at the heated face: -k dT/dx = q.
        let d = 1e-6;
        let g = (slab_flux(2.0 * d, t, q, l, b, 0.0) - slab_flux(d, t, q, l, b, 0.0)) / d;
        assert!((-b.conductivity * g - q).abs() < 1e-3 * q, "{g}");
    }

    #[test]
    fn contact_and_pulse() {
        let b1 = Body {
            density: 1.0,
            specific_heat: 1.0,
            conductivity: 100.0,
        };
        let b2 = Body {
            density: 1.0,
            specific_heat: 1.0,
            conductivity: 1.0,
        };
        let tc = contact_temperature(b1, 1.0, b2, 0.0);
        assert!((tc - 10.0 / 11.0).abs() < 1e-15);
        assert!((contact_profile(-1e-12, 0.1, b1, 1.0, b2, 0.0) - tc).abs() < 1e-9);
        assert!((contact_profile(1e-12, 0.1, b1, 1.0, b2, 0.0) - tc).abs() < 1e-9);
        // Heat balance of the pulse: integral of T over space stays A (2 pi sigma^2)^(3/2).
        let (a, s, amp) = (0.7, 0.1, 2.0);
        let t = 0.01;
        let n = 4000;
        let rmax = 1.5;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * rmax / n as f64;
                4.0 * PI * r * r * gaussian_pulse(r, t, amp, s, a, 0.0) * rmax / n as f64
            })
            .sum();
        let expect = amp * (2.0 * PI * s * s).powf(1.5);
        assert!((integral - expect).abs() < 1e-9 * expect);
    }
}
