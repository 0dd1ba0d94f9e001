//! Minimal enclosing sphere (Welzl's algorithm, iterative, f64, deterministic order).

use glam::DVec3;

/// A sphere: centre and radius (cm), in the frame of the points it was built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre, cm.
    pub center: DVec3,
    /// Radius, cm.
    pub radius: f64,
}

impl Sphere {
    fn contains(&self, p: DVec3, slack: f64) -> bool {
        (p - self.center).length() <= self.radius + slack
    }

    fn through2(a: DVec3, b: DVec3) -> Self {
        let center = (a + b) / 2.0;
        Sphere { center, radius: (a - center).length().max((b - center).length()) }
    }

    fn through3(a: DVec3, b: DVec3, c: DVec3) -> Self {
        let (ab, ac) = (b - a, c - a);
        let n = ab.cross(ac);
        let nn = n.length_squared();
        if nn <= 1e-24 * ab.length_squared() * ac.length_squared() {
            return widest(&[a, b, c]);
        }
        let center = a + (ac.length_squared() * n.cross(ab) + ab.length_squared() * ac.cross(n)) / (2.0 * nn);
        let radius = [a, b, c].iter().map(|p| (*p - center).length()).fold(0.0, f64::max);
        Sphere { center, radius }
    }

    fn through4(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Self {
        let (u, v, w) = (b - a, c - a, d - a);
        let det = u.dot(v.cross(w));
        let scale = u.length() * v.length() * w.length();
        if det.abs() <= 1e-12 * scale {
            // Coplanar: the smallest of the circles through three of them that holds the fourth.
            let options = [(a, b, c, d), (a, b, d, c), (a, c, d, b), (b, c, d, a)];
            return options
                .iter()
                .map(|&(p, q, r, s)| (Sphere::through3(p, q, r), s))
                .filter(|(sph, s)| sph.contains(*s, 1e-9 * sph.radius))
                .map(|(sph, _)| sph)
                .min_by(|x, y| x.radius.total_cmp(&y.radius))
                .unwrap_or_else(|| widest(&[a, b, c, d]));
        }
        let rhs = |p: DVec3| p.length_squared() / 2.0;
        let (ru, rv, rw) = (rhs(u), rhs(v), rhs(w));
        let rel = (ru * v.cross(w) + rv * w.cross(u) + rw * u.cross(v)) / det;
        let center = a + rel;
        let radius = [a, b, c, d].iter().map(|p| (*p - center).length()).fold(0.0, f64::max);
        Sphere { center, radius }
    }
}

fn widest(points: &[DVec3]) -> Sphere {
    let mut best = Sphere { center: points[0], radius: 0.0 };
    for (i, p) in points.iter().enumerate() {
        for q in &points[i + 1..] {
            let s = Sphere::through2(*p, *q);
            if s.radius > best.radius {
                best = s;
            }
        }
    }
    best
}

/// Smallest sphere containing all `points` (non-empty). Deterministic: the shuffle uses a fixed seed.
pub fn minimal_enclosing_sphere(points: &[DVec3]) -> Sphere {
    assert!(!points.is_empty(), "minimal_enclosing_sphere needs at least one point");
    let mut pts = points.to_vec();
    let mut rng = crate::rng::SplitMix64::new(0x5eed_5eed);
    for i in (1..pts.len()).rev() {
        pts.swap(i, rng.below(i as u64 + 1) as usize);
    }
    let extent = pts.iter().map(|p| (*p - pts[0]).length()).fold(0.0, f64::max);
    let slack = 1e-12 * extent;
    let mut s = Sphere { center: pts[0], radius: 0.0 };
    for i in 1..pts.len() {
        if s.contains(pts[i], slack) {
            continue;
        }
        s = Sphere { center: pts[i], radius: 0.0 };
        for j in 0..i {
            if s.contains(pts[j], slack) {
                continue;
            }
            s = Sphere::through2(pts[i], pts[j]);
            for k in 0..j {
                if s.contains(pts[k], slack) {
                    continue;
                }
                s = Sphere::through3(pts[i], pts[j], pts[k]);
                for l in 0..k {
                    if !s.contains(pts[l], slack) {
                        s = Sphere::through4(pts[i], pts[j], pts[k], pts[l]);
                    }
                }
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_sphere_is_its_circumsphere() {
        let pts: Vec<DVec3> =
            (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * 30.0).collect();
        let s = minimal_enclosing_sphere(&pts);
        assert!((s.center - DVec3::splat(15.0)).length() < 1e-9);
        assert!((s.radius - 15.0 * 3f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn hemisphere_sphere_is_the_rim_circle() {
        // A rim circle of radius 5 at y = 0 and a pole at y = -5: the smallest sphere is centred on the rim.
        let mut pts: Vec<DVec3> = (0..32)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 32.0;
                DVec3::new(5.0 * a.cos(), 0.0, 5.0 * a.sin())
            })
            .collect();
        pts.push(DVec3::new(0.0, -5.0, 0.0));
        let s = minimal_enclosing_sphere(&pts);
        assert!(s.center.length() < 1e-9, "{:?}", s.center);
        assert!((s.radius - 5.0).abs() < 1e-9);
    }

    #[test]
    fn contains_every_point_of_a_random_cloud() {
        let mut rng = crate::rng::SplitMix64::new(7);
        let pts: Vec<DVec3> = (0..500).map(|_| DVec3::new(rng.unit(), rng.unit() * 3.0, rng.unit() * 0.5)).collect();
        let s = minimal_enclosing_sphere(&pts);
        assert!(pts.iter().all(|p| (*p - s.center).length() <= s.radius * (1.0 + 1e-9)));
        // At least two points sit on the boundary of a minimal sphere.
        let on = pts.iter().filter(|p| ((**p - s.center).length() - s.radius).abs() < 1e-9 * s.radius).count();
        assert!(on >= 2);
    }
}
