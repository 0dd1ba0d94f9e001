//! A concave mesh cut into exact convex slabs along its mouth's axis (issue 13): between two
//! consecutive vertex heights every face of a triangle mesh is a planar strip, so the slab there
//! is bounded by the two cross-sections; where every section is convex (bottles, flasks, vases,
//! glasses: any lathe-like mesh) the slab is the convex hull of its two sections, and the parts
//! add up to the mesh's own closed volume exactly. Where they do not (a section that is not
//! convex, a twisted slab), the cut is refused, with the two volumes, and the mesh's hull is used.

use glam::DVec3;

/// The slabs of a mesh (`points`, polygon `faces` as indices, the open boundary `mouth`): each
/// part's points (file coordinates) from the bottom up, and the mouth as indices into the last
/// part's points. The parts must hold the mesh's volume to 1e-9 of it plus `slack` cc (how much
/// the mesh's own volume depends on cutting its non-planar polygons into triangles). `Err` says
/// why it cannot be cut exactly.
pub fn slabs(
    points: &[DVec3],
    faces: &[Vec<usize>],
    mouth: &[usize],
    mesh_volume: f64,
    slack: f64,
) -> Result<(Vec<Vec<DVec3>>, Vec<usize>), String> {
    let m: Vec<DVec3> = mouth.iter().map(|&i| points[i]).collect();
    let centre = m.iter().copied().sum::<DVec3>() / m.len() as f64;
    // The mouth's normal (Newell's method), pointing away from the mesh.
    let mut n = DVec3::ZERO;
    for k in 0..m.len() {
        let (a, b) = (m[k] - centre, m[(k + 1) % m.len()] - centre);
        n += a.cross(b);
    }
    if n.length() == 0.0 {
        return Err("the mouth has no area".into());
    }
    let mut n = n.normalize();
    let body = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    if n.dot(body - centre) > 0.0 {
        n = -n;
    }
    let extent = points.iter().map(|p| (*p - body).length()).fold(0.0, f64::max);
    let tol = 1e-9 * extent.max(f64::MIN_POSITIVE);
    let h = |p: DVec3| n.dot(p);
    let top = h(centre);
    if m.iter().any(|p| (h(*p) - top).abs() > tol) {
        return Err("the mouth is not planar".into());
    }
    if points.iter().any(|p| h(*p) > top + tol) {
        return Err("the mesh rises above its mouth's plane".into());
    }
    // The distinct heights of the vertices, bottom up (merged within the tolerance).
    let mut heights: Vec<f64> = points.iter().map(|p| h(*p)).collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup_by(|a, b| (*a - *b).abs() <= tol);
    *heights.last_mut().expect("the mesh has points") = top;
    // The section just above (`above`) or just below a height: the points at that height of the
    // edges that reach above (below) it. At a height with level faces (a shoulder, a step) the
    // two differ, and each slab takes the one on its own side.
    let section = |t: f64, above: bool| -> Vec<DVec3> {
        let mut out: Vec<DVec3> = Vec::new();
        let mut push = |p: DVec3| {
            if !out.iter().any(|q| (*q - p).length() <= tol) {
                out.push(p);
            }
        };
        for f in faces {
            for k in 0..f.len() {
                let (a, b) = (points[f[k]], points[f[(k + 1) % f.len()]]);
                let (da, db) = (h(a) - t, h(b) - t);
                let (lo, hi) = (da.min(db), da.max(db));
                let reaches = if above { hi > tol && lo <= tol } else { lo < -tol && hi >= -tol };
                if !reaches {
                    continue;
                }
                if da.abs() <= tol {
                    push(a);
                } else if db.abs() <= tol {
                    push(b);
                } else {
                    push(a + (b - a) * (da / (da - db)));
                }
            }
        }
        out
    };
    let last = heights.len() - 1;
    let mut parts = Vec::with_capacity(last);
    for k in 0..last {
        let mut p = section(heights[k], true);
        if k + 1 == last {
            p.extend(m.iter().copied()); // the top is the mouth itself
        } else {
            p.extend(section(heights[k + 1], false));
        }
        parts.push(p);
    }
    if parts.is_empty() {
        return Err("the mesh is flat".into());
    }
    let volume: f64 = parts.iter().map(|p| super::hull::convex_hull(p).map(|(h, _)| h.volume).unwrap_or(0.0)).sum();
    if (volume - mesh_volume).abs() > 1e-9 * mesh_volume.max(f64::MIN_POSITIVE) + slack {
        return Err(format!(
            "its sections along the mouth's axis are not all convex: slabs would hold {volume:.6} cc, the mesh {mesh_volume:.6} cc"
        ));
    }
    let first = parts[last - 1].len() - m.len();
    Ok((parts, (first..first + m.len()).collect()))
}
