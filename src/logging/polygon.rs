//! Triangulating surface polygons for drawing: a convex polygon, or one with a convex hole cut out.

use glam::DVec3;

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

/// Triangulate the band between convex `outer` and convex `inner` (inner inside outer, both
/// counter-clockwise around `up`). Returns the vertices (outer then inner) and triangles.
///
/// Both are star-shaped from the inner centroid, so walking them by angle around it and always
/// advancing the one whose next vertex comes first gives a valid triangulation.
pub fn annulus(outer: &[DVec3], inner: &[DVec3], up: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let (no, ni) = (outer.len(), inner.len());
    let mut positions: Vec<DVec3> = outer.to_vec();
    positions.extend_from_slice(inner);
    if ni < 3 {
        return (positions, fan(no));
    }
    let c = inner.iter().copied().sum::<DVec3>() / ni as f64;
    let u = up.any_orthonormal_vector();
    let w = up.cross(u);
    let angle = |p: DVec3| {
        let a = (p - c).dot(w).atan2((p - c).dot(u));
        if a < 0.0 { a + std::f64::consts::TAU } else { a }
    };
    let start = |poly: &[DVec3]| (0..poly.len()).min_by(|&i, &j| angle(poly[i]).total_cmp(&angle(poly[j]))).unwrap();
    let (so, si) = (start(outer), start(inner));
    // Unwrapped angles along each polygon from its first vertex (monotone increasing).
    let unwrap = |poly: &[DVec3], s: usize| {
        let mut out = Vec::with_capacity(poly.len() + 1);
        for k in 0..=poly.len() {
            let mut a = angle(poly[(s + k) % poly.len()]);
            if k == poly.len() {
                a += std::f64::consts::TAU;
            } else if let Some(&last) = out.last() {
                while a < last {
                    a += std::f64::consts::TAU;
                }
            }
            out.push(a);
        }
        out
    };
    let (ao, ai) = (unwrap(outer, so), unwrap(inner, si));
    let (mut i, mut j) = (0, 0);
    let mut tris = Vec::with_capacity(no + ni);
    let o = |k: usize| ((so + k) % no) as u32;
    let n = |k: usize| (no + (si + k) % ni) as u32;
    while i < no || j < ni {
        let advance_outer = j >= ni || (i < no && ao[i + 1] <= ai[j + 1]);
        if advance_outer {
            tris.push([o(i), o(i + 1), n(j)]);
            i += 1;
        } else {
            tris.push([n(j), o(i), n(j + 1)]);
            j += 1;
        }
    }
    (positions, tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(half: f64, shift: DVec3) -> Vec<DVec3> {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(x, z)| DVec3::new(x * half, 0.0, -z * half) + shift)
            .collect()
    }

    fn area(pos: &[DVec3], tris: &[[u32; 3]], up: DVec3) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                0.5 * (b - a).cross(c - a).dot(up)
            })
            .sum()
    }

    #[test]
    fn annulus_area_is_outer_minus_inner_and_every_triangle_faces_up() {
        let up = DVec3::Y;
        let outer = square(15.0, DVec3::ZERO);
        let inner: Vec<DVec3> = (0..64)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 64.0;
                DVec3::new(3.0 + 5.0 * a.cos(), 0.0, -1.0 - 5.0 * a.sin())
            })
            .collect();
        let (pos, tris) = annulus(&outer, &inner, up);
        let ring: f64 = 64.0 * 25.0 * (std::f64::consts::TAU / 64.0).sin() / 2.0;
        assert!((area(&pos, &tris, up) - (900.0 - ring)).abs() < 1e-9);
        for t in &tris {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            assert!((b - a).cross(c - a).dot(up) >= -1e-12, "a flipped triangle");
        }
    }

    #[test]
    fn clipping_a_square_to_a_square() {
        let up = DVec3::Y;
        let clipped = clip_convex(&square(1.0, DVec3::new(1.0, 0.0, 0.0)), &square(1.0, DVec3::ZERO), up);
        let tris = fan(clipped.len());
        assert!((area(&clipped, &tris, up) - 2.0).abs() < 1e-12);
    }
}
