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
/// counter-clockwise around `up`). Returns the vertices and triangles.
///
/// Rays from the inner centroid c through each inner vertex cut the band into pieces; the piece
/// between the rays through nⱼ and nⱼ₊₁ is wedge ∩ outer ∩ (outside the edge nⱼnⱼ₊₁), an
/// intersection of convex sets, so each is fanned from nⱼ.
pub fn annulus(outer: &[DVec3], inner: &[DVec3], up: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let (no, ni) = (outer.len(), inner.len());
    let mut positions: Vec<DVec3> = outer.to_vec();
    positions.extend_from_slice(inner);
    if ni < 3 || no < 3 {
        return (outer.to_vec(), fan(no));
    }
    let c = inner.iter().copied().sum::<DVec3>() / ni as f64;
    let u = up.any_orthonormal_vector();
    let w = up.cross(u);
    let flat = |p: DVec3| ((p - c).dot(u), (p - c).dot(w));
    // Where the ray from c through inner vertex j leaves the outer polygon: (edge index, point).
    let hit: Vec<(usize, DVec3)> = inner
        .iter()
        .map(|&n| {
            let (dx, dy) = flat(n);
            let mut best = (0, outer[0], f64::INFINITY);
            for k in 0..no {
                let (a, b) = (outer[k], outer[(k + 1) % no]);
                let ((ax, ay), (bx, by)) = (flat(a), flat(b));
                let (ex, ey) = (bx - ax, by - ay);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-300 {
                    continue;
                }
                let t = (ax * ey - ay * ex) / den; // along the ray
                let s = (ax * dy - ay * dx) / den; // along the edge
                if t > 0.0 && (-1e-12..=1.0 + 1e-12).contains(&s) && t < best.2 {
                    best = (k, a + (b - a) * s.clamp(0.0, 1.0), t);
                }
            }
            (best.0, best.1)
        })
        .collect();
    let q0 = positions.len();
    positions.extend(hit.iter().map(|h| h.1));
    let mut tris = Vec::new();
    for j in 0..ni {
        let j1 = (j + 1) % ni;
        // The piece, counter-clockwise: nⱼ, qⱼ, outer vertices between, qⱼ₊₁, nⱼ₊₁.
        let mut piece: Vec<u32> = vec![(no + j) as u32, (q0 + j) as u32];
        let (mut k, end) = (hit[j].0, hit[j1].0);
        while k != end {
            k = (k + 1) % no;
            piece.push(k as u32);
        }
        piece.push((q0 + j1) as u32);
        piece.push((no + j1) as u32);
        for m in 1..piece.len() - 1 {
            tris.push([piece[0], piece[m], piece[m + 1]]);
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
            assert!((b - a).cross(c - a).dot(up) >= -1e-12, "a flipped triangle {t:?}: {a} {b} {c}");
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
