//! Natural cubic splines through keyframe centres (`"interpolation": "cubic"`): C² through the
//! keys, so the acceleration a vessel feels is finite everywhere (linear keys have a kink at each
//! key, where the acceleration is a spike). Natural ends: zero second derivative at the first and
//! last key; before and after them the centre is held.

use glam::DVec3;

/// A natural cubic spline through (tᵢ, pᵢ): the second derivatives mᵢ at the knots.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    times: Vec<f64>,
    points: Vec<DVec3>,
    second: Vec<DVec3>,
}

impl Spline {
    /// Through `points` at strictly increasing `times` (at least one).
    pub fn new(times: &[f64], points: &[DVec3]) -> Spline {
        let n = times.len();
        let mut second = vec![DVec3::ZERO; n];
        if n >= 3 {
            // Tridiagonal system for the interior second derivatives (Thomas algorithm).
            let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
            let (mut c, mut d) = (vec![0.0; n], vec![DVec3::ZERO; n]);
            for i in 1..n - 1 {
                let rhs = 6.0 * ((points[i + 1] - points[i]) / h[i] - (points[i] - points[i - 1]) / h[i - 1]);
                let b = 2.0 * (h[i - 1] + h[i]) - h[i - 1] * c[i - 1];
                c[i] = h[i] / b;
                d[i] = (rhs - h[i - 1] * d[i - 1]) / b;
            }
            for i in (1..n - 1).rev() {
                second[i] = d[i] - c[i] * second[i + 1];
            }
        }
        Spline { times: times.to_vec(), points: points.to_vec(), second }
    }

    /// (position, velocity, acceleration) at `t`; held (zero velocity and acceleration) outside.
    pub fn at(&self, t: f64) -> (DVec3, DVec3, DVec3) {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return (self.points[0], DVec3::ZERO, DVec3::ZERO);
        }
        if t >= self.times[n - 1] {
            return (self.points[n - 1], DVec3::ZERO, DVec3::ZERO);
        }
        let k = self.times.partition_point(|&s| s <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let h = t1 - t0;
        let (a, b) = ((t1 - t) / h, (t - t0) / h);
        let (m0, m1, p0, p1) = (self.second[k], self.second[k + 1], self.points[k], self.points[k + 1]);
        let p = a * p0 + b * p1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
        let v = (p1 - p0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * (h / 6.0);
        let acc = a * m0 + b * m1;
        (p, v, acc)
    }
}
