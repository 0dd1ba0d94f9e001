//! A mesh cut by a level plane (everything above it cut away), its connected pieces and their
//! open boundary loops.

use glam::DVec3;

use super::Mesh;
use super::repair::{Edges, key};
use crate::vessel::hull::IndexMap;

/// Cut away everything of `mesh` above `y = level` (cm): triangles wholly above go, triangles
/// across are clipped (a cut point on an edge is shared by both triangles of the edge), and
/// points within `tol` of the plane are put on it exactly. Triangles lying in the plane go.
/// Returns how many triangles were clipped.
pub fn cut(mesh: &mut Mesh, level: f64, tol: f64) -> usize {
    for p in &mut mesh.positions {
        if (p.y - level).abs() <= tol {
            p.y = level;
        }
    }
    let mut split: IndexMap<(u32, u32), u32> = IndexMap::default();
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut object_of = Vec::with_capacity(mesh.triangles.len());
    let mut warp = Vec::with_capacity(mesh.triangles.len());
    let mut clipped = 0;
    for (t, tri) in mesh.triangles.clone().into_iter().enumerate() {
        let d = tri.map(|i| mesh.positions[i as usize].y - level);
        if d.iter().all(|x| *x >= 0.0) {
            continue; // above, or in the plane
        }
        if d.iter().all(|x| *x <= 0.0) {
            triangles.push(tri);
            object_of.push(mesh.object_of[t]);
            warp.push(mesh.warp[t]);
            continue;
        }
        clipped += 1;
        let mut poly: Vec<u32> = Vec::with_capacity(4);
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let (da, db) = (d[k], d[(k + 1) % 3]);
            if da <= 0.0 {
                poly.push(a);
            }
            if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                let id = *split.entry(key(a, b)).or_insert_with(|| {
                    let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
                    let (ha, hb) = (pa.y - level, pb.y - level);
                    let mut p = pa + (pb - pa) * (ha / (ha - hb));
                    p.y = level;
                    mesh.positions.push(p);
                    (mesh.positions.len() - 1) as u32
                });
                poly.push(id);
            }
        }
        for j in 1..poly.len().saturating_sub(1) {
            let t3 = [poly[0], poly[j], poly[j + 1]];
            let [a, b, c] = t3.map(|i| mesh.positions[i as usize]);
            if (b - a).cross(c - a).length() > 0.0 {
                triangles.push(t3);
                object_of.push(mesh.object_of[t]);
                warp.push(mesh.warp[t]);
            }
        }
    }
    mesh.triangles = triangles;
    mesh.object_of = object_of;
    mesh.warp = warp;
    super::repair::drop_unused(mesh);
    clipped
}

/// The connected pieces of a triangle mesh (triangles joined through any shared edge): each
/// triangle's piece and the number of pieces.
pub fn pieces(triangles: &[[u32; 3]], edges: &Edges) -> (Vec<u32>, usize) {
    super::repair::components(triangles, edges, |_| true)
}

/// The open boundary loops of oriented triangles, piece by piece (`piece_of` each triangle's
/// piece): each loop's vertices in the direction its triangles run their open edges, with one
/// triangle on it. A boundary that meets itself at a vertex (a figure eight) is split there into
/// simple loops; the second number counts those splits.
pub fn boundary_loops(triangles: &[[u32; 3]], edges: &Edges, piece_of: &[u32]) -> (Vec<(Vec<u32>, u32)>, usize) {
    let mut out: IndexMap<(u32, u32), Vec<(u32, u32)>> = IndexMap::default();
    let mut starts: Vec<(u32, u32)> = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if edges.valence(a, b) == 1 {
                out.entry((a, piece_of[t])).or_default().push((b, t as u32));
                starts.push((a, piece_of[t]));
            }
        }
    }
    starts.sort_unstable();
    starts.dedup();
    for list in out.values_mut() {
        list.reverse(); // popped in file order
    }
    // Walk cycles greedily (Hierholzer), splicing a cycle found from a vertex of the current
    // loop into it, so every connected boundary is one loop.
    let mut loops = Vec::new();
    let mut splits = 0;
    for &s in &starts {
        if out.get(&s).is_none_or(|l| l.is_empty()) {
            continue;
        }
        let mut tri = u32::MAX;
        let piece = s.1;
        let mut stack = vec![s.0];
        let mut circuit = Vec::new();
        while let Some(&v) = stack.last() {
            match out.get_mut(&(v, piece)).and_then(|l| l.pop()) {
                Some((w, t)) => {
                    tri = t;
                    stack.push(w);
                }
                None => {
                    circuit.push(v);
                    stack.pop();
                }
            }
        }
        circuit.reverse();
        circuit.pop(); // the start, repeated at the end
        // Split at repeated vertices: each time the walk comes back to a vertex on it, the
        // sub-loop since is a simple loop of its own.
        let mut path: Vec<u32> = Vec::new();
        for v in circuit {
            if let Some(at) = path.iter().position(|&u| u == v) {
                let sub: Vec<u32> = path.drain(at..).collect();
                if sub.len() >= 2 {
                    loops.push((sub, tri));
                    splits += 1;
                }
            }
            path.push(v);
        }
        if path.len() >= 2 {
            loops.push((path, tri));
        }
    }
    (loops, splits)
}

/// A loop's vector area (½ Σ pᵢ × pᵢ₊₁), cm².
pub fn vector_area(points: &[DVec3]) -> DVec3 {
    let m = points.iter().copied().sum::<DVec3>() / points.len().max(1) as f64;
    let mut s = DVec3::ZERO;
    for k in 0..points.len() {
        s += (points[k] - m).cross(points[(k + 1) % points.len()] - m);
    }
    s / 2.0
}

/// Whether the point (x, z) is inside the polygon's projection on the level plane (even–odd rule).
pub fn inside_xz(polygon: &[DVec3], p: DVec3) -> bool {
    let mut inside = false;
    let n = polygon.len();
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        if (a.z > p.z) != (b.z > p.z) {
            let x = a.x + (p.z - a.z) / (b.z - a.z) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}
