//! The cavity several solids enclose below a cut (a tray of five boxes): the space below the cut
//! is split by the planes of the solids' triangles (a BSP: a cell is split only by a triangle
//! that crosses its inside) until no triangle crosses any cell, so every cell lies inside a
//! solid or outside all (parry3d-f64's point containment at its centre says which); the empty
//! cells not joined to the outside through faces they share are the cavity, merged into convex
//! parts where their hull holds exactly their volume. Exact up to the f64 arithmetic of the
//! cuts; see `README.md` here.

use glam::DVec3;

use super::Mesh;
use super::cavity::Shape;
use crate::vessel::hull::{Hull, Plane, convex_hull};

/// A cell and whether it lies inside a solid.
struct Leaf {
    hull: Hull,
    planes: Vec<Plane>,
    solid: bool,
    /// Each face plane with the cell's corners on it (filled in once the cells are made).
    faces: Vec<(Plane, Vec<DVec3>)>,
}

/// A solid's triangle with its plane and bounds.
struct Tri {
    corners: [DVec3; 3],
    plane: Plane,
    lo: DVec3,
    hi: DVec3,
}

/// The cavity the solids enclose.
pub struct Enclosed {
    /// Its shape.
    pub shape: Shape,
    /// The volume the solids enclose (the cells' sum), cc.
    pub volume: f64,
    /// Its mouth, the cavity's face on the cut.
    pub mouth: Vec<DVec3>,
    /// When the enclosed space is not convex and its convex parts do not share one mouth, the
    /// cavity is its hull and this is how much more the hull holds, cc (0 otherwise).
    pub hull_error: f64,
}

/// The most triangles the several-solids cut takes.
pub const MAX_TRIANGLES: usize = 20_000;

/// The cells, which of them share a face (per cell, the others), and the box they fill.
type Cells = (Vec<Leaf>, Vec<Vec<usize>>, [DVec3; 2]);

/// The cells of the space around the closed, outward `solids` (a box around them grown by 5% of
/// their size, its top at `top` when given), each inside a solid or outside all, with which
/// cells share a face.
fn bsp(solids: &[Mesh], top: Option<f64>, tol: f64) -> Result<Cells, String> {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for v in solids.iter().flat_map(|m| &m.positions) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let count: usize = solids.iter().map(|m| m.triangles.len()).sum();
    if count > MAX_TRIANGLES {
        return Err(format!(
            "the mesh has {count} triangles here, more than the {MAX_TRIANGLES} the cut into convex cells takes"
        ));
    }
    let mut tris = Vec::with_capacity(count);
    for m in solids {
        for t in 0..m.triangles.len() {
            let c = m.corners(t);
            let n = (c[1] - c[0]).cross(c[2] - c[0]);
            if n.length() <= tol * tol {
                continue;
            }
            let normal = n.normalize();
            tris.push(Tri {
                corners: c,
                plane: Plane { normal, offset: normal.dot(c[0]) },
                lo: c[0].min(c[1]).min(c[2]),
                hi: c[0].max(c[1]).max(c[2]),
            });
        }
    }
    let parry: Vec<parry3d_f64::shape::TriMesh> = solids.iter().filter_map(super::repair::to_parry).collect();
    if parry.len() != solids.len() {
        return Err("a solid's triangles do not make a closed mesh parry3d can query".into());
    }
    let margin = 0.05 * (hi - lo).length();
    let (lo, hi) = (lo - DVec3::splat(margin), hi + DVec3::splat(margin));
    let hi = DVec3::new(hi.x, top.unwrap_or(hi.y), hi.z);
    let corners: Vec<DVec3> = (0..8)
        .map(|k| {
            DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let (root, _) = convex_hull(&corners).map_err(|e| e.to_string())?;
    let mut leaves = Vec::new();
    let active: Vec<usize> = (0..tris.len()).collect();
    split_cell(root, &tris, active, &parry, tol, &mut leaves, 0)?;
    // Adjacency between cells of one kind: a face of each on one plane, facing each other,
    // overlapping.
    let faces: Vec<Vec<(Plane, Vec<DVec3>)>> =
        leaves.iter().map(|l| l.planes.iter().map(|p| (*p, on_plane(&l.hull, p, tol))).collect()).collect();
    let mut adjacent: Vec<Vec<usize>> = vec![Vec::new(); leaves.len()];
    for a in 0..leaves.len() {
        for b in a + 1..leaves.len() {
            if leaves[a].solid == leaves[b].solid && touches(&faces[a], &faces[b], tol) {
                adjacent[a].push(b);
                adjacent[b].push(a);
            }
        }
    }
    for (l, f) in leaves.iter_mut().zip(faces) {
        l.faces = f;
    }
    Ok((leaves, adjacent, [lo, hi]))
}

/// The cavity the closed, outward `solids` enclose below `y = level`; `Err` says why there is none.
pub fn enclosed(solids: &[Mesh], level: f64, tol: f64) -> Result<Enclosed, String> {
    let (leaves, adjacent, [lo, hi]) = bsp(solids, Some(level), tol)?;
    let air: Vec<usize> = (0..leaves.len()).filter(|&k| !leaves[k].solid).collect();
    let on_root = |k: usize, top: bool| {
        leaves[k].faces.iter().any(|(p, poly)| {
            poly.len() >= 3
                && if top {
                    p.normal.y > 1.0 - 1e-9 && (p.offset - level).abs() <= tol
                } else {
                    root_side(p, lo, hi, tol)
                }
        })
    };
    let mut outside = vec![false; leaves.len()];
    let mut stack: Vec<usize> = air.iter().copied().filter(|&k| on_root(k, false)).collect();
    for &k in &stack {
        outside[k] = true;
    }
    while let Some(k) = stack.pop() {
        for &j in &adjacent[k] {
            if !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        }
    }
    let cavity: Vec<usize> = air.iter().copied().filter(|&k| !outside[k]).collect();
    if cavity.is_empty() {
        return Err(format!(
            "the {} solids enclose no cavity below the cut: the space between them is open to the side or below",
            solids.len()
        ));
    }
    // One connected cavity, open at the cut.
    let mut seen = vec![false; leaves.len()];
    let mut comp = vec![cavity[0]];
    seen[cavity[0]] = true;
    let mut k = 0;
    while k < comp.len() {
        for &j in &adjacent[comp[k]] {
            if !seen[j] && !outside[j] {
                seen[j] = true;
                comp.push(j);
            }
        }
        k += 1;
    }
    if comp.len() != cavity.len() {
        return Err("the solids enclose more than one cavity below the cut (decant takes one per vessel)".into());
    }
    if !cavity.iter().any(|&k| on_root(k, true)) {
        return Err("the cavity the solids enclose is closed above: the cut does not open it".into());
    }
    finish(&leaves, &adjacent, &cavity, DVec3::Y, level, tol)
}

/// A concave cavity (its surface closed by the mouth, outward) cut exactly into convex parts:
/// the cells inside it, merged where their hull holds exactly their volume; the mouth is on the
/// plane `normal·x = offset`.
pub fn decompose(cavity: &Mesh, normal: DVec3, offset: f64, tol: f64) -> Result<Enclosed, String> {
    let (leaves, adjacent, _) = bsp(std::slice::from_ref(cavity), None, tol)?;
    let inside: Vec<usize> = (0..leaves.len()).filter(|&k| leaves[k].solid).collect();
    if inside.is_empty() {
        return Err("no cell lies inside the cavity".into());
    }
    finish(&leaves, &adjacent, &inside, normal, offset, tol)
}

/// The cavity of `cells`: merged into convex parts where their hull holds exactly their volume,
/// the mouth on the plane `n·x = d` (on one part, or the hull with its error stated).
fn finish(
    leaves: &[Leaf],
    adjacent: &[Vec<usize>],
    cells: &[usize],
    n: DVec3,
    d: f64,
    tol: f64,
) -> Result<Enclosed, String> {
    let volume: f64 = cells.iter().map(|&k| leaves[k].hull.volume).sum();
    // Merge adjacent cells whose union is convex (its hull holds exactly their volumes).
    let mut groups: Vec<(Vec<DVec3>, f64, Vec<usize>)> =
        cells.iter().map(|&k| (leaves[k].hull.vertices.clone(), leaves[k].hull.volume, vec![k])).collect();
    loop {
        let mut merged = false;
        'pairs: for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let joined = groups[a].2.iter().any(|&i| groups[b].2.iter().any(|j| adjacent[i].contains(j)));
                if !joined {
                    continue;
                }
                let pts: Vec<DVec3> = groups[a].0.iter().chain(&groups[b].0).copied().collect();
                let v = groups[a].1 + groups[b].1;
                if let Ok((h, _)) = convex_hull(&pts)
                    && (h.volume - v).abs() <= 1e-9 * v
                {
                    let cells: Vec<usize> = groups[a].2.iter().chain(&groups[b].2).copied().collect();
                    groups[a] = (h.vertices, v, cells);
                    groups.remove(b);
                    merged = true;
                    break 'pairs;
                }
            }
        }
        if !merged {
            break;
        }
    }
    let top = |pts: &[DVec3]| -> Vec<usize> { (0..pts.len()).filter(|&i| (n.dot(pts[i]) - d).abs() <= tol).collect() };
    let open: Vec<usize> = (0..groups.len()).filter(|&g| top(&groups[g].0).len() >= 3).collect();
    let mut hull_error = 0.0;
    if open.len() != 1 {
        // Not convex, and its convex parts share the mouth: the hull, with its error stated.
        let pts: Vec<DVec3> = groups.iter().flat_map(|g| g.0.iter().copied()).collect();
        let (h, _) = convex_hull(&pts).map_err(|e| e.to_string())?;
        hull_error = h.volume - volume;
        groups = vec![(h.vertices, h.volume, Vec::new())];
    }
    let g = if open.len() == 1 { open[0] } else { 0 };
    let mut parts: Vec<Vec<DVec3>> = Vec::with_capacity(groups.len());
    for (pts, _, _) in &groups {
        let (h, _) = convex_hull(pts).map_err(|e| e.to_string())?;
        let mut v = h.vertices;
        // Corners on the mouth's plane put on it exactly.
        for p in &mut v {
            let off = n.dot(*p) - d;
            if off.abs() <= tol {
                *p -= n * off;
            }
        }
        parts.push(v);
    }
    let mouth = top(&parts[g]);
    let mouth_pts: Vec<DVec3> = mouth.iter().map(|&i| parts[g][i]).collect();
    let shape = if parts.len() == 1 {
        Shape::Convex { points: parts.pop().expect("one part"), mouth, hull: None }
    } else {
        Shape::Compound { parts, mouth_part: g, mouth, how: "cells".into() }
    };
    Ok(Enclosed { shape, volume, mouth: order_ccw(mouth_pts, n), hull_error })
}

/// Split `cell` by the plane of the first triangle in `active` that crosses its inside, down to
/// cells no triangle crosses; each is inside a solid or outside all (its centre's containment).
fn split_cell(
    cell: Hull,
    tris: &[Tri],
    mut active: Vec<usize>,
    solids: &[parry3d_f64::shape::TriMesh],
    tol: f64,
    leaves: &mut Vec<Leaf>,
    depth: usize,
) -> Result<(), String> {
    if depth > 400 || leaves.len() > 200_000 {
        return Err("the solids cut the space below the cut into too many cells".into());
    }
    let [clo, chi] = cell.bounds();
    let planes = cell.planes();
    active.retain(|&t| {
        let tr = &tris[t];
        !((clo - DVec3::splat(tol)).cmpgt(tr.hi).any() || (tr.lo - DVec3::splat(tol)).cmpgt(chi).any())
    });
    for k in 0..active.len() {
        let tr = &tris[active[k]];
        let d: Vec<f64> = cell.vertices.iter().map(|v| tr.plane.normal.dot(*v) - tr.plane.offset).collect();
        let (dlo, dhi) =
            (d.iter().copied().fold(f64::INFINITY, f64::min), d.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        if !(dlo < -tol && dhi > tol) {
            continue;
        }
        // Does the triangle reach inside the cell (clipped to its planes drawn in by tol)?
        let mut poly = tr.corners.to_vec();
        for p in &planes {
            poly = clip_by(&poly, p.normal, p.offset - tol);
            if poly.len() < 3 {
                break;
            }
        }
        if poly.len() < 3 || super::cut::vector_area(&poly).length() <= tol * tol {
            continue;
        }
        let (below, above) = halves(&cell, &tr.plane, tol);
        let rest: Vec<usize> = active[k + 1..].to_vec();
        for h in [below, above].into_iter().flatten() {
            split_cell(h, tris, rest.clone(), solids, tol, leaves, depth + 1)?;
        }
        return Ok(());
    }
    let centre = cell.centroid();
    let solid = solids.iter().any(|m| crate::vessel::parry::contains(m, centre));
    leaves.push(Leaf { hull: cell, planes, solid, faces: Vec::new() });
    Ok(())
}

/// A convex polygon clipped to `n·x ≤ d`.
fn clip_by(poly: &[DVec3], n: DVec3, d: f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for j in 0..poly.len() {
        let (x, y) = (poly[j], poly[(j + 1) % poly.len()]);
        let (dx, dy) = (n.dot(x) - d, n.dot(y) - d);
        if dx <= 0.0 {
            out.push(x);
        }
        if (dx < 0.0 && dy > 0.0) || (dx > 0.0 && dy < 0.0) {
            out.push(x + (y - x) * (dx / (dx - dy)));
        }
    }
    out
}

/// The two halves of a convex cell on either side of a plane that crosses it.
fn halves(cell: &Hull, p: &Plane, tol: f64) -> (Option<Hull>, Option<Hull>) {
    let d: Vec<f64> = cell.vertices.iter().map(|v| p.normal.dot(*v) - p.offset).collect();
    let (mut below, mut above) = (Vec::new(), Vec::new());
    for (v, &s) in cell.vertices.iter().zip(&d) {
        if s <= tol {
            below.push(*v);
        }
        if s >= -tol {
            above.push(*v);
        }
    }
    for e in &cell.edges {
        let (a, b) = (e[0] as usize, e[1] as usize);
        if (d[a] < -tol && d[b] > tol) || (d[a] > tol && d[b] < -tol) {
            let x = cell.vertices[a] + (cell.vertices[b] - cell.vertices[a]) * (d[a] / (d[a] - d[b]));
            below.push(x);
            above.push(x);
        }
    }
    let make = |pts: Vec<DVec3>| convex_hull(&pts).ok().map(|(h, _)| h).filter(|h| h.volume > tol * tol * tol);
    (make(below), make(above))
}

/// A cell's vertices on one of its face planes.
fn on_plane(h: &Hull, p: &Plane, tol: f64) -> Vec<DVec3> {
    order_ccw(h.vertices.iter().copied().filter(|v| (p.normal.dot(*v) - p.offset).abs() <= tol).collect(), p.normal)
}

/// Whether the plane is one of the root box's sides or its bottom (not the top, the cut).
fn root_side(p: &Plane, lo: DVec3, hi: DVec3, tol: f64) -> bool {
    let n = p.normal;
    let near = |a: f64, b: f64| (a - b).abs() <= tol;
    (n.x < -1.0 + 1e-9 && near(p.offset, -lo.x))
        || (n.x > 1.0 - 1e-9 && near(p.offset, hi.x))
        || (n.z < -1.0 + 1e-9 && near(p.offset, -lo.z))
        || (n.z > 1.0 - 1e-9 && near(p.offset, hi.z))
        || (n.y < -1.0 + 1e-9 && near(p.offset, -lo.y))
}

/// Whether two cells share a piece of face of positive area.
fn touches(a: &[(Plane, Vec<DVec3>)], b: &[(Plane, Vec<DVec3>)], tol: f64) -> bool {
    for (pa, fa) in a {
        for (pb, fb) in b {
            if pa.normal.dot(pb.normal) < -1.0 + 1e-9
                && (pa.offset + pb.offset).abs() <= tol
                && fa.len() >= 3
                && fb.len() >= 3
            {
                let overlap = clip_polygon(fa, fb, pa.normal);
                if overlap.len() >= 3 && super::cut::vector_area(&overlap).length() > tol * tol {
                    return true;
                }
            }
        }
    }
    false
}

/// The convex polygon `a` clipped to the convex polygon `b` (both on one plane of normal `n`).
fn clip_polygon(a: &[DVec3], b: &[DVec3], n: DVec3) -> Vec<DVec3> {
    let cb = b.iter().copied().sum::<DVec3>() / b.len() as f64;
    let mut out = a.to_vec();
    for k in 0..b.len() {
        let (p, q) = (b[k], b[(k + 1) % b.len()]);
        let mut inward = n.cross(q - p);
        if inward.dot(cb - p) < 0.0 {
            inward = -inward;
        }
        let d = |x: DVec3| inward.dot(x - p);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (x, y) = (input[j], input[(j + 1) % input.len()]);
            let (dx, dy) = (d(x), d(y));
            if dx >= 0.0 {
                out.push(x);
            }
            if (dx >= 0.0) != (dy >= 0.0) {
                out.push(x + (y - x) * (dx / (dx - dy)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// Points of one convex face ordered counter-clockwise around its normal `n`.
fn order_ccw(mut pts: Vec<DVec3>, n: DVec3) -> Vec<DVec3> {
    if pts.len() < 3 {
        return pts;
    }
    let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let u = (pts[0] - c).normalize_or_zero();
    let w = n.cross(u);
    pts.sort_by(|a, b| {
        let (da, db) = (*a - c, *b - c);
        da.dot(w).atan2(da.dot(u)).total_cmp(&db.dot(w).atan2(db.dot(u)))
    });
    pts
}
