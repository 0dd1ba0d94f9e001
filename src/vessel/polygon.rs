//! Triangulating surface polygons for drawing: a convex polygon, or one with any number of
//! convex (possibly overlapping) holes cut out, by a constrained Delaunay triangulation.

use std::panic::{AssertUnwindSafe, catch_unwind};

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Triangles of a convex polygon of `n` vertices (a fan from vertex 0).
pub fn fan(n: usize) -> Vec<[u32; 3]> {
    (1..n.saturating_sub(1)).map(|k| [0, k as u32, k as u32 + 1]).collect()
}

/// Clip convex polygon `subject` to convex polygon `clip` (same plane, both counter-clockwise
/// around `up`): Sutherland–Hodgman.
pub fn clip_convex(subject: &[DVec3], clip: &[DVec3], up: DVec3) -> Vec<DVec3> {
    let mut out = subject.to_vec();
    for k in 0..clip.len() {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[k], clip[(k + 1) % clip.len()]);
        let inside = |p: DVec3| (b - a).cross(p - a).dot(up) >= 0.0;
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (p, q) = (input[i], input[(i + 1) % input.len()]);
            let (ip, iq) = (inside(p), inside(q));
            if ip {
                out.push(p);
            }
            if ip != iq {
                let (dp, dq) = ((b - a).cross(p - a).dot(up), (b - a).cross(q - a).dot(up));
                out.push(p + (q - p) * (dp / (dp - dq)));
            }
        }
    }
    out
}

/// Points closer than this fraction of the outer polygon's size are taken as one point.
const SNAP: f64 = 1e-9;

/// Triangulate convex polygon `outer` (counter-clockwise around `up`, a plane with normal `up`)
/// with the union of `holes` cut out.
///
/// Each hole is convex and counter-clockwise around `up` (a clockwise one is reversed); holes may
/// overlap one another and may stick out of `outer` (what lies outside `outer` is ignored).
/// Returns vertex positions (3-D, on the plane) and triangles (indices into them), every triangle
/// counter-clockwise around `up`. Input vertices are returned bit for bit; vertices made where
/// hole edges cross are lifted onto the plane through `outer`. If the holes cover `outer`, both
/// lists are empty.
///
/// Without holes the result is exactly `(outer.to_vec(), fan(outer.len()))`, and so it is for
/// input that cannot be triangulated (fewer than 3 outer vertices, zero area, non-finite
/// coordinates, a zero `up`). Holes with fewer than 3 distinct vertices or no area are dropped;
/// vertices closer than a billionth of the outer polygon's size are merged. The result depends
/// only on the input.
pub fn triangulate(outer: &[DVec3], holes: &[Vec<DVec3>], up: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let fallback = || (outer.to_vec(), fan(outer.len()));
    if holes.is_empty() || outer.len() < 3 {
        return fallback();
    }
    let n = up.normalize_or_zero();
    if n == DVec3::ZERO || !outer.iter().all(|p| p.is_finite()) {
        return fallback();
    }
    // (u, w, n) is right-handed, so counter-clockwise around `n` is counter-clockwise in (u, w).
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let origin = outer.iter().sum::<DVec3>() / outer.len() as f64;
    let to_2d = |p: DVec3| {
        let d = p - origin;
        let q = spade::mitigate_underflow(Point2::new(d.dot(u), d.dot(w)));
        DVec2::new(q.x, q.y)
    };
    let scale = outer.iter().fold(0.0_f64, |m, &p| m.max(to_2d(p).abs().max_element()));
    if !(scale > 0.0 && scale.is_finite()) {
        return fallback();
    }
    let tol = scale * SNAP;

    // Distinct points (2-D, the input point if any); rings are lists of indices into them.
    let mut points: Vec<(DVec2, Option<DVec3>)> = Vec::new();
    let mut ring_of = |poly: &[DVec3]| -> Vec<usize> {
        let mut ring: Vec<usize> = Vec::with_capacity(poly.len());
        for &p in poly {
            let id = snap(&mut points, to_2d(p), Some(p), tol);
            if ring.last() != Some(&id) {
                ring.push(id);
            }
        }
        while ring.len() > 1 && ring.first() == ring.last() {
            ring.pop();
        }
        ring
    };
    let outer_ring = ring_of(outer);
    let mut hole_rings: Vec<Vec<usize>> =
        holes.iter().filter(|h| h.len() >= 3 && h.iter().all(|p| p.is_finite())).map(|h| ring_of(h)).collect();
    let ring_area = |ring: &[usize]| -> f64 {
        let k = ring.len();
        (0..k).map(|i| points[ring[i]].0.perp_dot(points[ring[(i + 1) % k]].0)).sum::<f64>() / 2.0
    };
    if outer_ring.len() < 3 || ring_area(&outer_ring) <= tol * scale {
        return fallback();
    }
    hole_rings.retain_mut(|ring| {
        let a = ring_area(ring);
        if a < 0.0 {
            ring.reverse();
        }
        ring.len() >= 3 && a.abs() > tol * scale
    });
    if hole_rings.is_empty() {
        return fallback();
    }

    let polygon = |ring: &[usize]| ring.iter().map(|&i| points[i].0).collect::<Vec<_>>();
    let outer_2d = polygon(&outer_ring);
    let holes_2d: Vec<(Vec<DVec2>, DVec2, DVec2)> = hole_rings
        .iter()
        .map(|r| {
            let poly = polygon(r);
            let lo = poly.iter().fold(DVec2::INFINITY, |m, &p| m.min(p));
            let hi = poly.iter().fold(DVec2::NEG_INFINITY, |m, &p| m.max(p));
            (poly, lo, hi)
        })
        .collect();
    hole_rings.push(outer_ring);
    let segments = arrange(&mut points, &hole_rings, tol);
    let lift = |p: Point2<f64>| origin + u * p.x + w * p.y;

    // Spade reports bad coordinates as errors but may panic on pathological constraint
    // configurations; either way, draw the plain polygon.
    let built = catch_unwind(AssertUnwindSafe(|| {
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        let mut handles = Vec::with_capacity(points.len());
        for &(q, _) in &points {
            handles.push(cdt.insert(Point2::new(q.x, q.y)).ok()?);
        }
        for &[a, b] in &segments {
            let (a, b) = (handles[a], handles[b]);
            if cdt.try_add_constraint(a, b).is_empty() {
                // A crossing `arrange` left (rounding): spade splits both edges there.
                cdt.add_constraint_and_split(a, b, |p| p);
            }
        }
        let mut position: Vec<Option<DVec3>> = vec![None; cdt.num_vertices()];
        for (h, &(_, p)) in handles.iter().zip(&points) {
            position[h.index()] = p;
        }
        let mut index = vec![u32::MAX; cdt.num_vertices()];
        let mut kept = Vec::new();
        for face in cdt.inner_faces() {
            let [a, b, c] = face.positions();
            let centroid = DVec2::new(a.x + b.x + c.x, a.y + b.y + c.y) / 3.0;
            if inside_convex(&outer_2d, centroid, false)
                && !holes_2d.iter().any(|(h, lo, hi)| {
                    centroid.cmpgt(*lo).all() && centroid.cmplt(*hi).all() && inside_convex(h, centroid, true)
                })
            {
                let tri = face.vertices().map(|v| v.fix().index());
                tri.iter().for_each(|&i| index[i] = 0);
                kept.push(tri);
            }
        }
        let mut vertices = Vec::new();
        for (i, v) in cdt.vertices().enumerate() {
            if index[i] == 0 {
                index[i] = vertices.len() as u32;
                vertices.push(position[i].unwrap_or_else(|| lift(v.position())));
            }
        }
        let triangles = kept.into_iter().map(|t| t.map(|i| index[i])).collect::<Vec<_>>();
        Some((vertices, triangles))
    }));
    built.ok().flatten().unwrap_or_else(fallback)
}

/// Index of the point within `tol` of `q` in `points`, which gets `(q, p)` if there is none.
fn snap(points: &mut Vec<(DVec2, Option<DVec3>)>, q: DVec2, p: Option<DVec3>, tol: f64) -> usize {
    match points.iter().position(|&(r, _)| r.distance_squared(q) <= tol * tol) {
        Some(id) => id,
        None => {
            points.push((q, p));
            points.len() - 1
        }
    }
}

/// Edges of `rings` (lists of indices into `points`) cut into segments that cross or touch one
/// another only at their ends: where two edges cross, a point is added (or an existing one
/// within `tol` is taken), and an edge is split at every point within `2 tol` of it (vertices
/// of other rings on it, as a clipped hole has on the outer ring, and crossings).
///
/// Spade could split crossing constraints itself, but its split points are rounded off the
/// edges, and edges that nearly touch or overlap, or another edge through such a split point,
/// can make it panic; here every such case resolves into shared vertices first.
fn arrange(points: &mut Vec<(DVec2, Option<DVec3>)>, rings: &[Vec<usize>], tol: f64) -> Vec<[usize; 2]> {
    let key = |a: usize, b: usize| if a < b { [a, b] } else { [b, a] };
    let mut segments: Vec<[usize; 2]> = rings
        .iter()
        .flat_map(|r| (0..r.len()).map(move |k| key(r[k], r[(k + 1) % r.len()])))
        .filter(|[a, b]| a != b)
        .collect();
    segments.sort_unstable();
    segments.dedup();
    let near = 2.0 * tol;
    for round in 0.. {
        // Split every segment at the points on it (a sweep over the points sorted by x).
        let mut by_x: Vec<usize> = (0..points.len()).collect();
        by_x.sort_by(|&i, &j| points[i].0.x.total_cmp(&points[j].0.x));
        let xs: Vec<f64> = by_x.iter().map(|&i| points[i].0.x).collect();
        let mut split = Vec::with_capacity(segments.len());
        for &[a, b] in &segments {
            let (pa, pb) = (points[a].0, points[b].0);
            let (lo, hi) = (pa.min(pb) - near, pa.max(pb) + near);
            let d = pb - pa;
            let mut on: Vec<(f64, usize)> = by_x[xs.partition_point(|&x| x < lo.x)..]
                .iter()
                .take_while(|&&i| points[i].0.x <= hi.x)
                .filter(|&&i| i != a && i != b && (lo.y..=hi.y).contains(&points[i].0.y))
                .filter_map(|&i| {
                    let q = points[i].0;
                    let t = (q - pa).dot(d) / d.length_squared();
                    (t > 0.0 && t < 1.0 && q.distance_squared(pa + d * t) <= near * near).then_some((t, i))
                })
                .collect();
            on.sort_by(|x, y| x.0.total_cmp(&y.0));
            let chain: Vec<usize> = std::iter::once(a).chain(on.into_iter().map(|(_, i)| i)).chain([b]).collect();
            split.extend(chain.windows(2).map(|w| key(w[0], w[1])));
        }
        split.sort_unstable();
        split.dedup();
        segments = split;
        if round == 8 {
            break;
        }

        // Add the points where segments cross (a sweep over the segments sorted by their left end).
        let boxes: Vec<(DVec2, DVec2)> =
            segments.iter().map(|&[a, b]| (points[a].0.min(points[b].0), points[a].0.max(points[b].0))).collect();
        let mut order: Vec<usize> = (0..segments.len()).collect();
        order.sort_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x));
        let opposite = |x: f64, y: f64| (x < 0.0 && y > 0.0) || (x > 0.0 && y < 0.0);
        let mut crossed = false;
        for (k, &i) in order.iter().enumerate() {
            for &j in order[k + 1..].iter().take_while(|&&j| boxes[j].0.x <= boxes[i].1.x) {
                let ([a, b], [c, d]) = (segments[i], segments[j]);
                if a == c || a == d || b == c || b == d || boxes[j].0.y > boxes[i].1.y || boxes[i].0.y > boxes[j].1.y {
                    continue;
                }
                let (pa, pb, pc, pd) = (points[a].0, points[b].0, points[c].0, points[d].0);
                let (d1, d2) = ((pb - pa).perp_dot(pc - pa), (pb - pa).perp_dot(pd - pa));
                let (d3, d4) = ((pd - pc).perp_dot(pa - pc), (pd - pc).perp_dot(pb - pc));
                if opposite(d1, d2) && opposite(d3, d4) {
                    snap(points, pc + (pd - pc) * (d1 / (d1 - d2)), None, tol);
                    crossed = true;
                }
            }
        }
        if !crossed {
            break;
        }
    }
    segments
}

/// Whether `p` lies inside the counter-clockwise convex polygon `poly` (`strict`: not on its
/// boundary).
fn inside_convex(poly: &[DVec2], p: DVec2, strict: bool) -> bool {
    (0..poly.len()).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let s = (b - a).perp_dot(p - a);
        if strict { s > 0.0 } else { s >= 0.0 }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: DVec3 = DVec3::Y;

    /// Signed area of a polygon around `up` (shoelace in 3-D).
    fn poly_area(poly: &[DVec3], up: DVec3) -> f64 {
        let up = up.normalize();
        let k = poly.len();
        (0..k).map(|i| poly[i].cross(poly[(i + 1) % k]).dot(up)).sum::<f64>() / 2.0
    }

    /// Signed areas of the triangles around `up`.
    fn tri_areas(v: &[DVec3], t: &[[u32; 3]], up: DVec3) -> Vec<f64> {
        let up = up.normalize();
        t.iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (v[a as usize], v[b as usize], v[c as usize]);
                (b - a).cross(c - a).dot(up) / 2.0
            })
            .collect()
    }

    /// Checks indices and orientation, returns the total area.
    fn check(v: &[DVec3], t: &[[u32; 3]], up: DVec3) -> f64 {
        assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
        let areas = tri_areas(v, t, up);
        for a in &areas {
            assert!(*a >= -1e-12, "triangle facing down: {a}");
        }
        areas.iter().sum()
    }

    /// A point of the x–z plane (up = +y).
    fn xz(x: f64, z: f64) -> DVec3 {
        DVec3::new(x, 0.0, z)
    }

    /// Axis-aligned rectangle in the x–z plane, counter-clockwise around +y.
    fn rect(x0: f64, z0: f64, x1: f64, z1: f64) -> Vec<DVec3> {
        vec![xz(x0, z0), xz(x0, z1), xz(x1, z1), xz(x1, z0)]
    }

    /// Regular `n`-gon in the x–z plane, counter-clockwise around +y.
    fn ngon(cx: f64, cz: f64, r: f64, n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                xz(cx + r * t.cos(), cz - r * t.sin())
            })
            .collect()
    }

    fn square() -> Vec<DVec3> {
        rect(-15.0, -15.0, 15.0, 15.0)
    }

    /// Area of `outer` ∩ (union of `holes`) by inclusion–exclusion over convex intersections.
    fn covered_area(outer: &[DVec3], holes: &[Vec<DVec3>], up: DVec3) -> f64 {
        let mut total = 0.0;
        for mask in 1u32..(1 << holes.len()) {
            let mut p = outer.to_vec();
            for (i, h) in holes.iter().enumerate() {
                if mask & (1 << i) != 0 {
                    // (`clip_convex` leaves `p` as it is for an empty clip polygon.)
                    p = if h.len() < 3 { vec![] } else { clip_convex(&p, h, up) };
                }
            }
            let sign = if mask.count_ones() % 2 == 1 { 1.0 } else { -1.0 };
            total += sign * poly_area(&p, up);
        }
        total
    }

    #[test]
    fn setup_is_counter_clockwise() {
        assert_eq!(poly_area(&square(), UP), 900.0);
        assert!(poly_area(&ngon(0.0, 0.0, 5.0, 64), UP) > 0.0);
        let [a, b, c, _] = square()[..] else { unreachable!() };
        assert!((b - a).cross(c - b).dot(UP) > 0.0);
    }

    #[test]
    fn one_round_hole() {
        let outer = square();
        let hole = ngon(1.0, -2.0, 6.0, 64);
        let (v, t) = triangulate(&outer, std::slice::from_ref(&hole), UP);
        let area = check(&v, &t, UP);
        assert!((area - (900.0 - poly_area(&hole, UP))).abs() < 1e-9, "{area}");
        // Every input vertex is returned unchanged.
        for p in outer.iter().chain(&hole) {
            assert!(v.contains(p));
        }
        // No triangle inside the hole.
        for &[a, b, c] in &t {
            let g = (v[a as usize] + v[b as usize] + v[c as usize]) / 3.0;
            assert!(g.distance(xz(1.0, -2.0)) > 5.9);
        }
    }

    #[test]
    fn two_disjoint_holes() {
        let outer = square();
        let holes = vec![ngon(-7.0, -7.0, 5.0, 64), rect(2.0, 3.0, 12.0, 9.0)];
        let (v, t) = triangulate(&outer, &holes, UP);
        let area = check(&v, &t, UP);
        let want = 900.0 - poly_area(&holes[0], UP) - poly_area(&holes[1], UP);
        assert!((area - want).abs() < 1e-9, "{area} vs {want}");
    }

    #[test]
    fn two_overlapping_squares() {
        let outer = square();
        let a = rect(-10.0, -10.0, 4.0, 4.0);
        let b = rect(-2.0, -5.0, 9.0, 11.0);
        let inter = poly_area(&clip_convex(&a, &b, UP), UP);
        assert_eq!(inter, 6.0 * 9.0);
        let union = poly_area(&a, UP) + poly_area(&b, UP) - inter;
        let (v, t) = triangulate(&outer, &[a, b], UP);
        let area = check(&v, &t, UP);
        assert!((area - (900.0 - union)).abs() < 1e-9, "{area}");
        // Crossing edges made new vertices, at (-2, 4) and (4, -5).
        assert!(v.iter().any(|p| p.distance(xz(-2.0, 4.0)) < 1e-12));
        assert!(v.iter().any(|p| p.distance(xz(4.0, -5.0)) < 1e-12));
    }

    #[test]
    fn overlapping_round_holes() {
        let outer = square();
        let a = ngon(-3.0, 0.0, 6.0, 64);
        let b = ngon(3.0, 1.0, 5.0, 48);
        let union = poly_area(&a, UP) + poly_area(&b, UP) - poly_area(&clip_convex(&a, &b, UP), UP);
        let (v, t) = triangulate(&outer, &[a, b], UP);
        let area = check(&v, &t, UP);
        assert!((area - (900.0 - union)).abs() < 1e-9, "{area}");
    }

    #[test]
    fn three_holes_one_clipped() {
        let outer = square();
        let sticking_out = ngon(12.0, 12.0, 6.0, 64);
        let clipped = clip_convex(&sticking_out, &outer, UP);
        let holes = vec![ngon(-8.0, -8.0, 4.0, 64), rect(-5.0, 4.0, 3.0, 10.0), clipped];
        let want = 900.0 - holes.iter().map(|h| poly_area(h, UP)).sum::<f64>();
        let (v, t) = triangulate(&outer, &holes, UP);
        let area = check(&v, &t, UP);
        assert!((area - want).abs() < 1e-9, "{area} vs {want}");
        // Unclipped, the part outside `outer` is ignored: the same area.
        let holes = vec![holes[0].clone(), holes[1].clone(), sticking_out];
        let (v, t) = triangulate(&outer, &holes, UP);
        let area = check(&v, &t, UP);
        assert!((area - want).abs() < 1e-9, "{area} vs {want}");
    }

    #[test]
    fn hole_over_a_corner_shares_outer_points() {
        // The clipped hole's corner coincides (up to rounding) with the outer corner (15, 15),
        // and two of its vertices lie on outer edges.
        let outer = square();
        let hole = clip_convex(&rect(10.0, 10.0, 20.0, 20.0), &outer, UP);
        let (v, t) = triangulate(&outer, std::slice::from_ref(&hole), UP);
        let area = check(&v, &t, UP);
        assert!((area - (900.0 - 25.0)).abs() < 1e-9, "{area}");
        // A hole sharing a whole edge with the outer polygon.
        let hole = rect(-15.0, -15.0, 0.0, 15.0);
        let (v, t) = triangulate(&outer, &[hole], UP);
        assert!((check(&v, &t, UP) - 450.0).abs() < 1e-9);
    }

    /// Random clipped polygons share points with the outer ring and cross one another near
    /// those points; left to spade's own splitting, some of these panic inside spade.
    #[test]
    fn many_overlapping_holes_match_inclusion_exclusion() {
        let outer = ngon(0.5, -0.25, 15.0, 40);
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20 {
            let holes: Vec<Vec<DVec3>> = (0..6)
                .map(|_| {
                    let (cx, cz, r) = (rnd() * 30.0 - 15.0, rnd() * 30.0 - 15.0, 2.0 + rnd() * 8.0);
                    let n = 3 + (rnd() * 40.0) as usize;
                    clip_convex(&ngon(cx, cz, r, n), &outer, UP)
                })
                .collect();
            let want = poly_area(&outer, UP) - covered_area(&outer, &holes, UP);
            let (v, t) = triangulate(&outer, &holes, UP);
            let area = check(&v, &t, UP);
            assert!((area - want).abs() < 1e-8, "{area} vs {want}");
            assert_eq!(triangulate(&outer, &holes, UP), (v, t), "not deterministic");
        }
    }

    #[test]
    fn repeated_and_near_repeated_edges() {
        // A hole crossing the outer boundary (not clipped), the same hole again, and a copy of
        // the outer polygon off by rounding: edges meet again where they were split before.
        let outer = ngon(2.4, 2.6, 18.0, 28);
        let hole = ngon(-7.0, -12.3, 1.7, 30);
        let near: Vec<DVec3> = outer.iter().map(|p| *p * (1.0 + 4e-16)).collect();
        let (v, t) = triangulate(&outer, &[hole.clone(), hole.clone(), near.clone()], UP);
        assert!(v.is_empty() && t.is_empty());
        let want = poly_area(&outer, UP) - covered_area(&outer, std::slice::from_ref(&hole), UP);
        let (v, t) = triangulate(&outer, &[hole.clone(), hole.clone()], UP);
        assert!((check(&v, &t, UP) - want).abs() < 1e-9);
        // A copy turned by a hair about one of its vertices: edges cross at tiny angles.
        let c = hole[3];
        let turned: Vec<DVec3> = hole
            .iter()
            .map(|p| {
                let d = *p - c;
                let (s, k) = 1e-7_f64.sin_cos();
                c + DVec3::new(d.x * k - d.z * s, 0.0, d.x * s + d.z * k)
            })
            .collect();
        let holes = [hole, turned];
        let want = poly_area(&outer, UP) - covered_area(&outer, &holes, UP);
        let (v, t) = triangulate(&outer, &holes, UP);
        assert!((check(&v, &t, UP) - want).abs() < 1e-7);
    }

    #[test]
    fn tilted_plane() {
        let up = DVec3::new(0.3, 1.0, -0.2).normalize();
        // A basis of the plane independent of the one `triangulate` picks.
        let e1 = (DVec3::X - up * up.x).normalize();
        let e2 = up.cross(e1);
        let p0 = DVec3::new(2.0, 5.0, -3.0);
        let on = |x: f64, y: f64| p0 + e1 * x + e2 * y;
        let outer: Vec<DVec3> =
            [(-15.0, -15.0), (15.0, -15.0), (15.0, 15.0), (-15.0, 15.0)].map(|(x, y)| on(x, y)).to_vec();
        let circle = |cx: f64, cy: f64, r: f64, n: usize| -> Vec<DVec3> {
            (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    on(cx + r * t.cos(), cy + r * t.sin())
                })
                .collect()
        };
        assert!((poly_area(&outer, up) - 900.0).abs() < 1e-9);
        let holes = vec![circle(-2.0, 0.0, 6.0, 64), circle(3.0, 2.0, 5.0, 32), circle(-9.0, 9.0, 3.0, 16)];
        let want = poly_area(&outer, up) - covered_area(&outer, &holes, up);
        let (v, t) = triangulate(&outer, &holes, up);
        let input: Vec<DVec3> = outer.iter().chain(holes.iter().flatten()).copied().collect();
        assert!(v.iter().any(|p| !input.contains(p)), "crossing edges should add vertices");
        for p in &v {
            assert!((*p - p0).dot(up).abs() < 1e-9, "off the plane: {p}");
        }
        let area = check(&v, &t, up);
        assert!((area - want).abs() < 1e-9, "{area} vs {want}");
        // `up` need not be unit length.
        let (v2, t2) = triangulate(&outer, &holes, up * 3.0);
        assert!((check(&v2, &t2, up) - want).abs() < 1e-9);
    }

    #[test]
    fn degenerate_input_does_not_panic() {
        let outer = square();
        let fan_of = |o: &[DVec3]| (o.to_vec(), fan(o.len()));
        // A hole of 2 points, or of 3 points of which 2 coincide: dropped.
        let two = vec![xz(0.0, 0.0), xz(1.0, 1.0)];
        assert_eq!(triangulate(&outer, std::slice::from_ref(&two), UP), fan_of(&outer));
        let dup = vec![xz(0.0, 0.0), xz(1.0, 1.0), xz(1.0, 1.0 + 1e-13)];
        assert_eq!(triangulate(&outer, &[dup], UP), fan_of(&outer));
        // A hole with no area, or with NaN: dropped.
        let flat = vec![xz(0.0, 0.0), xz(1.0, 1.0), xz(2.0, 2.0)];
        assert_eq!(triangulate(&outer, &[flat], UP), fan_of(&outer));
        let nan = vec![xz(0.0, 0.0), xz(1.0, f64::NAN), xz(2.0, 0.0)];
        assert_eq!(triangulate(&outer, &[nan], UP), fan_of(&outer));
        // A hole equal to the outer polygon: nothing is left.
        let (v, t) = triangulate(&outer, std::slice::from_ref(&outer), UP);
        assert!(t.is_empty() && v.is_empty());
        // A hole equal to the outer polygon but for rounding, plus a usable hole.
        let near: Vec<DVec3> = outer.iter().map(|p| *p * (1.0 + 1e-15)).collect();
        let (v, t) = triangulate(&outer, &[near, two.clone()], UP);
        assert!(check(&v, &t, UP).abs() < 1e-9);
        // A hole with repeated vertices is still used.
        let mut rep = rect(-1.0, -1.0, 1.0, 1.0);
        rep.insert(1, rep[1]);
        rep.push(rep[0]);
        let (v, t) = triangulate(&outer, &[rep], UP);
        assert!((check(&v, &t, UP) - 896.0).abs() < 1e-9);
        // Unusable outer polygons.
        assert_eq!(triangulate(&[], std::slice::from_ref(&two), UP), (vec![], vec![]));
        assert_eq!(triangulate(&two, std::slice::from_ref(&two), UP), fan_of(&two));
        let line = vec![xz(0.0, 0.0), xz(1.0, 0.0), xz(2.0, 0.0)];
        let hole = vec![xz(0.5, 0.0), xz(1.0, 0.0), xz(1.5, 0.0)];
        assert_eq!(triangulate(&line, &[hole], UP), fan_of(&line));
        let same = vec![xz(1.0, 1.0); 4];
        assert_eq!(triangulate(&same, std::slice::from_ref(&same), UP), fan_of(&same));
        let hole = rect(-1.0, -1.0, 1.0, 1.0);
        assert_eq!(triangulate(&outer, std::slice::from_ref(&hole), DVec3::ZERO), fan_of(&outer));
        let mut bad = outer.clone();
        bad[2].x = f64::INFINITY;
        assert_eq!(triangulate(&bad, std::slice::from_ref(&hole), UP), fan_of(&bad));
        // A hole entirely outside the outer polygon removes nothing.
        let (v, t) = triangulate(&outer, &[rect(20.0, 20.0, 25.0, 25.0)], UP);
        assert!((check(&v, &t, UP) - 900.0).abs() < 1e-9);
        // A clockwise hole is taken as its reverse.
        let mut cw = rect(-1.0, -1.0, 1.0, 1.0);
        cw.reverse();
        let (v, t) = triangulate(&outer, &[cw], UP);
        assert!((check(&v, &t, UP) - 896.0).abs() < 1e-9);
        // Tiny and huge polygons.
        let tiny: Vec<DVec3> = outer.iter().map(|p| *p * 1e-40).collect();
        let tiny_hole: Vec<DVec3> = hole.iter().map(|p| *p * 1e-40).collect();
        let (v, t) = triangulate(&tiny, &[tiny_hole], UP);
        let _ = check(&v, &t, UP);
        let huge: Vec<DVec3> = outer.iter().map(|p| *p * 1e70).collect();
        let huge_hole: Vec<DVec3> = hole.iter().map(|p| *p * 1e70).collect();
        let (v, t) = triangulate(&huge, &[huge_hole], UP);
        let _ = check(&v, &t, UP);
    }

    #[test]
    fn no_hole_is_exactly_the_fan() {
        for outer in [square(), ngon(0.3, 0.7, 9.0, 17), vec![], vec![xz(1.0, 2.0)]] {
            assert_eq!(triangulate(&outer, &[], UP), (outer.clone(), fan(outer.len())));
        }
    }
}
