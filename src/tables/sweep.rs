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
//! the plane sweeps; crossings that err one way and the other are counted apart and the larger
//! part kept (the private `sweep` says how the sign is found). No smoothness of v̂ is assumed
//! (level faces, vertices crossing: all covered), and a hull turning about an axis it is round
//! about (a ball about C) has M = 0, as its v̂ has no error to bound.

use glam::DVec3;

use crate::vessel::hull::Hull;

/// Corners of a clipped triangle, on the stack (a triangle cut by six planes has at most 9).
#[derive(Clone, Copy)]
struct Polygon {
    pts: [DVec3; 12],
    len: usize,
}

impl Polygon {
    fn of(pts: &[DVec3]) -> Polygon {
        let mut p = Polygon { pts: [DVec3::ZERO; 12], len: 0 };
        for &x in pts {
            p.push(x);
        }
        p
    }

    fn push(&mut self, x: DVec3) {
        self.pts[self.len] = x;
        self.len += 1;
    }
}

impl std::ops::Deref for Polygon {
    type Target = [DVec3];
    fn deref(&self) -> &[DVec3] {
        &self.pts[..self.len]
    }
}

/// `poly` cut to `n·x ≤ c` (Sutherland–Hodgman).
fn clip(poly: &[DVec3], n: DVec3, c: f64) -> Polygon {
    let mut out = Polygon { pts: [DVec3::ZERO; 12], len: 0 };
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

/// ∫ (g·x)⁺ dA and ∫ (g·x)⁻ dA over a planar convex polygon (split where g·x changes sign; g·x
/// is linear, so each side's integral is its area times |g·x| at its centroid).
fn split_linear(poly: &[DVec3], g: DVec3) -> (f64, f64) {
    if poly.len() < 3 {
        return (0.0, 0.0);
    }
    let side = |side: f64| {
        let (area, centroid) = area_centroid(&clip(poly, -side * g, 0.0));
        area * g.dot(centroid).abs()
    };
    (side(1.0), side(-1.0))
}

/// M of the turn of the plane n·(x − `center`) = `level` about the axis `axis` through `center`,
/// from the normal `n0` by the angle `delta` (radians, right-handed about `axis`, 0 < δ < π): the
/// blend of v̂ between the turn's ends errs at the fraction s of the turn by at most
/// s(1 − s)·δ·M (cc), so by δ·M/4 anywhere on it ([`turn_error_bound`]). M counts the swept
/// surface's two signs apart and keeps the larger.
///
/// W, the region the plane sweeps, is covered by the double wedge between the two end planes
/// (where n·x moves monotonically over the turn) and, where it does not (the circle's nearest or
/// farthest point to the plane turns past it), by the sector of directions the normal sweeps cut
/// to the slab |n_mid·x − level| ≤ r δ²/2, r the hull's radius about `center` (there
/// n_mid·x − level lies in [−ρ(1 − cos δ/2), ρ(1 − cos δ)]).
pub fn turn_sweep(hull: &Hull, center: DVec3, n0: DVec3, axis: DVec3, delta: f64, level: f64) -> f64 {
    let radius = radius_about(hull, center);
    sweep(hull, center, Turn { n0, axis, delta, level, radius, slack: 0.0, lift: 0.0 }, None)
}

/// The hull's radius about `center`, cm (what bounds ρ in the sliver's slab, and the `r` of
/// [`cell_bound_among`] and [`cell_reach`]).
pub fn radius_about(hull: &Hull, center: DVec3) -> f64 {
    hull.vertices.iter().map(|v| (*v - center).length()).fold(0.0, f64::max)
}

/// A turn of the plane and how far its cover is widened: every plane moved by up to `slack` cm
/// either way, and |ν·(w × x)| raised by `lift` cm (a cover of the turns of nearby axes, normals
/// and levels: [`cell_bound`]).
#[derive(Clone, Copy, Debug)]
struct Turn {
    n0: DVec3,
    axis: DVec3,
    delta: f64,
    level: f64,
    /// The hull's radius about the centre ([`radius_about`], found once for a cell's turns).
    radius: f64,
    slack: f64,
    lift: f64,
}

/// M of `turn` over its cover W ([`turn_sweep`]), with the signs kept: the larger of P and N,
/// the parts of Σ_f ∫_{f ∩ W} ν_f·(w × x) dA that err one way and the other, each with `lift`
/// times the area added (widened, the sliver's sector is dropped and its slab kept, which holds
/// the sliver of every turn within the slack).
///
/// The sign of a crossing's error is the sign of ν·(w × x) (which way the circle crosses the
/// surface), times which end of the arc sweeps it: the plane moves down through x in the wedge
/// n0·x ≥ H ≥ n1·x (the arc's end there) and up in the other (its start), and the two ends' errors
/// enter with opposite signs. So the blend's error at s is P(s) − N(s), P(s) ≤ s(1 − s)δ·P and
/// N(s) ≤ s(1 − s)δ·N, both ≥ 0, and |error| ≤ s(1 − s)δ·max(P, N). The sliver, where n·x does
/// not move monotonically, goes to both. A lift bounds how far ν·(w × x) moves for the turns
/// the cover holds, so it moves the positive and the negative part each by at most lift × area.
/// Only the triangles `among` lists are visited when given (the others known to lie outside W).
fn sweep(hull: &Hull, center: DVec3, turn: Turn, among: Option<&[usize]>) -> f64 {
    let Turn { n0, axis, delta, level, radius: r, slack, lift } = turn;
    let w = axis.normalize();
    let rotate = |a: f64| glam::DQuat::from_axis_angle(w, a) * n0;
    let (n1, mid) = (rotate(delta), rotate(delta / 2.0));
    let p0 = n0 - n0.dot(w) * w;
    if p0.length() <= 1e-12 && slack == 0.0 {
        return 0.0; // turning about its own normal: the plane does not move
    }
    let p1 = n1 - n1.dot(w) * w;
    let (s0, s1) = (w.cross(p0), p1.cross(w));
    let slab = r * delta * delta / 2.0 + slack;
    let widened = slack > 0.0 || lift > 0.0;
    let area = |poly: &[DVec3]| area_centroid(poly).0;
    let (mut pos, mut neg, mut both) = (0.0, 0.0, 0.0);
    let all = 0..hull.triangles.len();
    let visit: &mut dyn Iterator<Item = usize> = match among {
        Some(list) => &mut list.iter().copied(),
        None => &mut all.into_iter(),
    };
    for k in visit {
        let (t, a) = (&hull.triangles[k], &hull.areas[k]);
        let nu = a.normalize_or_zero();
        let g = nu.cross(w);
        let f = Polygon::of(&t.map(|i| hull.vertices[i as usize] - center));
        // The heights of its corners along the end planes' and the middle normal: a region the
        // corners all lie outside of is empty (as clipping to it would find), and skipped.
        let lo_hi = |n: DVec3| {
            let h = [n.dot(f[0]), n.dot(f[1]), n.dot(f[2])];
            (h[0].min(h[1]).min(h[2]), h[0].max(h[1]).max(h[2]))
        };
        let ((lo0, hi0), (lo1, hi1), (lom, him)) = (lo_hi(n0), lo_hi(n1), lo_hi(mid));
        // The double wedge: n0·x ≥ H ≥ n1·x (the arc's end), and n0·x ≤ H ≤ n1·x (its start),
        // each plane moved by the slack.
        if hi0 >= level - slack && lo1 <= level + slack {
            let down = clip(&clip(&f, -n0, -(level - slack)), n1, level + slack);
            let (dp, dn) = split_linear(&down, g);
            pos += dp;
            neg += dn;
            both += lift * area(&down);
        }
        if lo0 <= level + slack && hi1 >= level - slack {
            let up = clip(&clip(&f, n0, level + slack), -n1, -(level - slack));
            let (up_p, up_n) = split_linear(&up, g);
            pos += up_n;
            neg += up_p;
            both += lift * area(&up);
        }
        if lom > level + slab || him < level - slab {
            continue;
        }
        // The sliver: in the slab, and (for one turn) in the sector on either side of the axis.
        let slabbed = |q: &[DVec3]| clip(&clip(q, mid, level + slab), -mid, -(level - slab));
        let mut sliver = |q: &[DVec3]| {
            let (p, n) = split_linear(q, g);
            both += p + n + lift * area(q);
        };
        if widened {
            sliver(&slabbed(&f));
        } else {
            for side in [1.0, -1.0] {
                let q = clip(&clip(&f, -side * s0, 0.0), -side * s1, 0.0);
                if q.len() >= 3 {
                    sliver(&slabbed(&q));
                }
            }
        }
    }
    pos.max(neg) + both
}

/// The table's normal at (θ, φ), radians ([`crate::tilt::Tilt::up_in_vessel`]).
fn normal(theta: f64, phi: f64) -> DVec3 {
    crate::tilt::Tilt { theta, phi }.up_in_vessel()
}

/// A bound on the bilinear blend of v̂ over the tilt cell θ ∈ `theta`, φ ∈ `phi` (radians) at
/// every level in `level` (cm about `center`), against v̂ itself (the blend of the exact corner
/// values: each column's own error along H is bounded apart, "Along H"), cc.
///
/// The blend is I_θ I_φ, and v̂ − I_θ I_φ v̂ = (v̂ − I_θ v̂) + I_θ(v̂ − I_φ v̂): a θ turn at the
/// query's φ, plus a blend of the φ turns along the cell's two θ edges. A φ turn is one about
/// −x̂ and is bounded as it is, at each edge. A θ turn at φ is about w(φ) = (0, −sin φ, −cos φ),
/// so the cell's φ range is cut in `pieces`, and each piece's turns are covered by the turn at
/// its middle with every plane moved by r·cos θ·δφ/2 (how far n·x moves over the piece) and
/// |ν·(w × x)| raised by r·δφ/2 (how far w turns); the level interval moves every plane by
/// half its width more.
pub fn cell_bound(hull: &Hull, center: DVec3, theta: [f64; 2], phi: [f64; 2], level: [f64; 2], pieces: usize) -> f64 {
    cell_bound_among(hull, center, theta, phi, level, pieces, radius_about(hull, center), None)
}

/// [`cell_bound`] with the hull's radius about `center` given, visiting only the triangles
/// `among` lists when given: the caller vouches that no other reaches within the cover's reach
/// of a plane of the cell's turns (see [`cell_reach`]).
#[allow(clippy::too_many_arguments)]
pub fn cell_bound_among(
    hull: &Hull,
    center: DVec3,
    theta: [f64; 2],
    phi: [f64; 2],
    level: [f64; 2],
    pieces: usize,
    r: f64,
    among: Option<&[usize]>,
) -> f64 {
    let (dtheta, dphi) = (theta[1] - theta[0], phi[1] - phi[0]);
    let (h, dh) = ((level[0] + level[1]) / 2.0, (level[1] - level[0]).abs() / 2.0);
    // The largest cos θ over the cell (θ ∈ [−90°, 90°]).
    let cos_max = if theta[0] <= 0.0 && theta[1] >= 0.0 { 1.0 } else { theta[0].cos().max(theta[1].cos()) };
    let pieces = pieces.max(1);
    let piece = dphi / pieces as f64;
    let along_theta = (0..pieces)
        .map(|k| {
            let phi_k = phi[0] + (k as f64 + 0.5) * piece;
            let axis = DVec3::new(0.0, -phi_k.sin(), -phi_k.cos());
            let turn = Turn {
                n0: normal(theta[0], phi_k),
                axis,
                delta: dtheta,
                level: h,
                radius: r,
                slack: dh + r * cos_max * piece / 2.0,
                lift: r * piece / 2.0,
            };
            dtheta * sweep(hull, center, turn, among) / 4.0
        })
        .fold(0.0, f64::max);
    let along_phi = theta
        .iter()
        .map(|&t| {
            let turn =
                Turn { n0: normal(t, phi[0]), axis: -DVec3::X, delta: dphi, level: h, radius: r, slack: dh, lift: 0.0 };
            dphi * sweep(hull, center, turn, among) / 4.0
        })
        .fold(0.0, f64::max);
    along_theta + along_phi
}

/// How far from the level, along the normal n_c at the middle of the tilt cell θ × φ (radians),
/// a point of the hull (within `r` of the centre) can be and still lie in the cover of one of
/// [`cell_bound_among`]'s turns at a level in `level` (cm), its φ range cut in `pieces`: any
/// normal of the cell is within (Δθ + Δφ)/2 of n_c (|∂n/∂θ|, |∂n/∂φ| ≤ 1), so
/// |n·x − n_c·x| ≤ r(Δθ + Δφ)/2, and the cover reaches past a turn's planes by its slack (the level
/// interval's half width, and r·Δφ/2 a piece) and its sliver's slab (r δ²/2). A triangle whose
/// heights along n_c all lie farther than this from the level interval adds nothing to the
/// bound. A hundredth more, and 10⁻⁹ r, for rounding's sake.
pub fn cell_reach(theta: [f64; 2], phi: [f64; 2], level: [f64; 2], pieces: usize, r: f64) -> f64 {
    let (dt, dp) = ((theta[1] - theta[0]).abs(), (phi[1] - phi[0]).abs());
    let slack = (level[1] - level[0]).abs() / 2.0 + r * dp / pieces.max(1) as f64 / 2.0;
    1.01 * (r * (dt + dp) / 2.0 + slack + r * dt.max(dp).powi(2) / 2.0) + 1e-9 * r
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
    fn the_two_parts_of_a_linear_function_over_a_square_are_their_closed_forms() {
        // x over [−1, 2] × [0, 1] in the plane z = 0: x⁺ integrates to 4/2, x⁻ to 1/2.
        let square = [
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ];
        let (pos, neg) = split_linear(&square, DVec3::X);
        assert!((pos - 2.0).abs() < 1e-12 && (neg - 0.5).abs() < 1e-12, "{pos} {neg}");
    }
}
