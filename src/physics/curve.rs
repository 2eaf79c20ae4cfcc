//! Time curves: a constant, or a piecewise-linear table held constant beyond its ends.

/// `T(t)`, `q(t)`, ...: constant or piecewise linear in time.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Curve {
    Constant(f64),
    /// Points `(t, value)` with strictly increasing `t`, at least two.
    Linear(Vec<(f64, f64)>),
}

impl Curve {
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Curve::Constant(v) => *v,
            Curve::Linear(p) => {
                if t <= p[0].0 {
                    return p[0].1;
                }
                let last = p[p.len() - 1];
                if t >= last.0 {
                    return last.1;
                }
                // First point strictly after t; p[k - 1].0 <= t < p[k].0.
                let k = p.partition_point(|&(tk, _)| tk <= t);
                let (t0, v0) = p[k - 1];
                let (t1, v1) = p[k];
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// `dT/dt` just after `t` (the slope of the segment a forward step from `t` uses); 0 on
    /// a constant and beyond the ends.
    pub fn slope(&self, t: f64) -> f64 {
        match self {
            Curve::Constant(_) => 0.0,
            Curve::Linear(p) => {
                let k = p.partition_point(|&(tk, _)| tk <= t);
                if k == 0 || k == p.len() {
                    return 0.0;
                }
                let (t0, v0) = p[k - 1];
                let (t1, v1) = p[k];
                (v1 - v0) / (t1 - t0)
            }
        }
    }

    /// Smallest and largest value the curve takes.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Curve::Constant(v) => (*v, *v),
            Curve::Linear(p) => p
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, v)| {
                    (lo.min(v), hi.max(v))
                }),
        }
    }

    /// Exact integral over `[a, b]` (piecewise linear, so the trapezoid rule per piece is exact).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        match self {
            Curve::Constant(v) => v * (b - a),
            Curve::Linear(p) => {
                let mut knots = vec![a];
                knots.extend(p.iter().map(|&(t, _)| t).filter(|&t| t > a && t < b));
                knots.push(b);
                knots
                    .windows(2)
                    .map(|w| 0.5 * (self.eval(w[0]) + self.eval(w[1])) * (w[1] - w[0]))
                    .sum()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_interpolates_and_clamps() {
        let c = Curve::Linear(vec![(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)]);
        assert_eq!(c.eval(-1.0), 0.0);
        assert_eq!(c.eval(0.5), 1.0);
        assert_eq!(c.eval(1.0), 2.0);
        assert_eq!(c.eval(2.0), 2.0);
        assert_eq!(c.eval(10.0), 2.0);
        assert!((c.integral(0.0, 3.0) - 5.0).abs() < 1e-15);
        assert!((c.integral(0.5, 1.5) - (0.75 + 1.0)).abs() < 1e-15);
        assert_eq!(c.range(), (0.0, 2.0));
    }
}
