//! A derived bound on a linear blend across tilt: the volume of a closed convex hull below a plane
//! that turns about a fixed axis, against the straight line between its two ends. See
//! `src/tables/README.md` ("Across tilt: the swept-strip bound").
//!
//! With the axis w through C, every point x of the hull moves on a circle about w, and the plane
//! n(α)·x = H cuts each circle in an arc of fixed length whose ends turn with α. So v̂(α) is, circle
//! by circle, a difference of two values of the circle's cumulative length inside the hull, taken
//! at the arc's ends, and the blend's error on a circle is the linear-interpolation error of that
//! cumulative length: s(1 − s)Δ times a difference of two means of the hull's indicator, so at
//! most s(1 − s)Δ, and 0 unless the circle crosses the hull's surface where the arc's end sweeps.
//! Summed over circles (each weighted by its ρ dρ dz) that is s(1 − s)Δ·M, and M is at most the
//! surface swept, projected along the circles: Σ_f ∫_{f ∩ W} |ν_f·(w × x)| dA over the region W
//! the plane sweeps. No smoothness of v̂ is assumed (level faces, vertices crossing: all covered),
//! and a hull turning about an axis it is round about (a ball about C) has M = 0, as its v̂ has no
//! error to bound.

use glam::DVec3;

use crate::vessel::hull::Hull;

/// Corners of a clipped triangle (a triangle cut by at most four planes has at most 7).
type Polygon = Vec<DVec3>;

/// `poly` cut to `n·x ≤ c` (Sutherland–Hodgman).
fn clip(poly: &[DVec3], n: DVec3, c: f64) -> Polygon {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (i, &p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let (dp, dq) = (n.dot(p) - c, n.dot(q) - c);
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0) != (dq < 0.0) && dp != dq {
            out.push(p + (q - p) * (dp / (dp - dq)));
        }
    }
    out
}

/// Area and centroid of a planar convex polygon.
fn area_centroid(poly: &[DVec3]) -> (f64, DVec3) {
    let (mut area, mut sum) = (0.0, DVec3::ZERO);
    for k in 1..poly.len().saturating_sub(1) {
        let a = 0.5 * (poly[k] - poly[0]).cross(poly[k + 1] - poly[0]).length();
        area += a;
        sum += a * (poly[0] + poly[k] + poly[k + 1]) / 3.0;
    }
    (area, if area > 0.0 { sum / area } else { DVec3::ZERO })
}

/// ∫ |g·x| dA over a planar convex polygon (split where g·x changes sign; g·x is linear, so each
/// side's integral is its area times g·x at its centroid).
fn abs_linear(poly: &[DVec3], g: DVec3) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    [1.0, -1.0]
        .into_iter()
        .map(|side: f64| {
            let (area, centroid) = area_centroid(&clip(poly, -side * g, 0.0));
            area * g.dot(centroid).abs()
        })
        .sum()
}

/// M of the turn of the plane n·(x − `center`) = `level` about the axis `axis` through `center`,
/// from the normal `n0` by the angle `delta` (radians, right-handed about `axis`, 0 < δ < π): the
/// blend of v̂ between the turn's ends errs at the fraction s of the turn by at most
/// s(1 − s)·δ·M (cc), so by δ·M/4 anywhere on it ([`turn_error_bound`]).
///
/// W, the region the plane sweeps, is covered by the double wedge between the two end planes
/// (where n·x moves monotonically over the turn) and, where it does not (the circle's nearest or
/// farthest point to the plane turns past it), by the sector of directions the normal sweeps cut
/// to the slab |n_mid·x − level| ≤ r δ²/2, r the hull's radius about `center` (there
/// n_mid·x − level lies in [−ρ(1 − cos δ/2), ρ(1 − cos δ)]).
pub fn turn_sweep(hull: &Hull, center: DVec3, n0: DVec3, axis: DVec3, delta: f64, level: f64) -> f64 {
    let w = axis.normalize();
    let turn = |a: f64| glam::DQuat::from_axis_angle(w, a) * n0;
    let (n1, mid) = (turn(delta), turn(delta / 2.0));
    let p0 = n0 - n0.dot(w) * w;
    if p0.length() <= 1e-12 {
        return 0.0; // turning about its own normal: the plane does not move
    }
    let p1 = n1 - n1.dot(w) * w;
    let (s0, s1) = (w.cross(p0), p1.cross(w));
    let r = hull.vertices.iter().map(|v| (*v - center).length()).fold(0.0, f64::max);
    let slab = r * delta * delta / 2.0;
    let mut m = 0.0;
    for (t, area) in hull.triangles.iter().zip(&hull.areas) {
        let nu = area.normalize_or_zero();
        let g = nu.cross(w);
        let f: Polygon = t.iter().map(|&i| hull.vertices[i as usize] - center).collect();
        // The double wedge: n0·x ≥ H ≥ n1·x, and n0·x ≤ H ≤ n1·x.
        m += abs_linear(&clip(&clip(&f, -n0, -level), n1, level), g);
        m += abs_linear(&clip(&clip(&f, n0, level), -n1, -level), g);
        // The sliver, on both sides of the axis.
        for side in [1.0, -1.0] {
            let q = clip(&clip(&f, -side * s0, 0.0), -side * s1, 0.0);
            if q.len() >= 3 {
                m += abs_linear(&clip(&clip(&q, mid, level + slab), -mid, -(level - slab)), g);
            }
        }
    }
    m
}

/// The largest error of the linear blend of v̂ between the ends of the turn [`turn_sweep`]
/// describes, anywhere on it: δ·M/4 (cc).
pub fn turn_error_bound(hull: &Hull, center: DVec3, n0: DVec3, axis: DVec3, delta: f64, level: f64) -> f64 {
    delta * turn_sweep(hull, center, n0, axis, delta, level) / 4.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_absolute_integral_of_a_linear_function_over_a_square_is_its_closed_form() {
        // |x| over [−1, 2] × [0, 1] in the plane z = 0: (1 + 4)/2.
        let square = [
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ];
        let got = abs_linear(&square, DVec3::X);
        assert!((got - 2.5).abs() < 1e-12, "{got}");
    }
}
