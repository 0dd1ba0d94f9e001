//! A convex hull cut by a plane, as a closed triangle mesh: the operation the liquid solids
//! (`surface::liquid`) and a compound vessel's wall overlaps (`compound::Walls`) are made of.
//! See `README.md` in `src/surface/` for the clipping and the volume.

use std::collections::HashMap;

use glam::DVec3;

use super::hull::Hull;

/// A closed triangle mesh (e.g. of liquid in its vessel's frame); triangles counter-clockwise
/// seen from outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Body {
    /// Vertices, cm.
    pub positions: Vec<DVec3>,
    /// Triangles (indices into `positions`).
    pub triangles: Vec<[u32; 3]>,
}

impl Body {
    /// The enclosed volume, cc: Σ a·(b × c) / 6 over the triangles (the divergence theorem).
    pub fn volume(&self) -> f64 {
        let p = &self.positions;
        self.triangles.iter().map(|t| p[t[0] as usize].dot(p[t[1] as usize].cross(p[t[2] as usize]))).sum::<f64>() / 6.0
    }

    /// Append the part of the closed convex `hull` below the plane `up·x = level` (its walls
    /// below and the cap on the plane), each vertex mapped by `place`; with `hollow` turned inside
    /// out, so that its volume is taken away.
    pub fn add_below(&mut self, hull: &Hull, up: DVec3, level: f64, place: impl Fn(DVec3) -> DVec3, hollow: bool) {
        let d: Vec<f64> = hull.vertices.iter().map(|v| up.dot(*v) - level).collect();
        if d.iter().all(|&x| x > 0.0) {
            return;
        }
        let mut index: Vec<u32> = vec![u32::MAX; hull.vertices.len()];
        let mut cut: HashMap<(u32, u32), u32> = HashMap::new();
        let mut cap: Vec<u32> = Vec::new();
        let mut polygon: Vec<u32> = Vec::with_capacity(4);
        let vertex = |index: &mut [u32], i: u32, positions: &mut Vec<DVec3>| {
            if index[i as usize] == u32::MAX {
                index[i as usize] = positions.len() as u32;
                positions.push(place(hull.vertices[i as usize]));
            }
            index[i as usize]
        };
        for cl in &hull.clusters {
            // A run of triangles wholly above the plane adds nothing; one wholly below adds its
            // triangles as they are.
            let h = up.dot(cl.center) - level;
            if h - cl.radius > 0.0 {
                continue;
            }
            if h + cl.radius < 0.0 {
                for &i in &cl.vertices {
                    vertex(&mut index, i, &mut self.positions);
                }
                let map = |t: &[u32; 3]| {
                    let t = t.map(|i| index[i as usize]);
                    if hollow { [t[0], t[2], t[1]] } else { t }
                };
                self.triangles.extend(hull.triangles[cl.range.clone()].iter().map(map));
                continue;
            }
            for t in &hull.triangles[cl.range.clone()] {
                polygon.clear();
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let (da, db) = (d[a as usize], d[b as usize]);
                    if da <= 0.0 {
                        polygon.push(vertex(&mut index, a, &mut self.positions));
                    }
                    if (da <= 0.0) != (db <= 0.0) {
                        let key = (a.min(b), a.max(b));
                        let i = *cut.entry(key).or_insert_with(|| {
                            let (xa, xb) = (hull.vertices[key.0 as usize], hull.vertices[key.1 as usize]);
                            let (d0, d1) = (d[key.0 as usize], d[key.1 as usize]);
                            let p = xa + (xb - xa) * (d0 / (d0 - d1));
                            let p = p + up * (level - up.dot(p)); // exactly on the plane
                            self.positions.push(place(p));
                            cap.push(self.positions.len() as u32 - 1);
                            self.positions.len() as u32 - 1
                        });
                        polygon.push(i);
                    }
                }
                for k in 1..polygon.len().saturating_sub(1) {
                    let t = [polygon[0], polygon[k], polygon[k + 1]];
                    self.triangles.push(if hollow { [t[0], t[2], t[1]] } else { t });
                }
            }
        }
        if cap.len() >= 3 {
            // The cut is a convex polygon on the plane: ordered around its centre, counter-
            // clockwise seen from above (outward for the solid below), and fanned.
            let local: Vec<DVec3> = cap.iter().map(|&i| self.positions[i as usize]).collect();
            let centre = local.iter().copied().sum::<DVec3>() / local.len() as f64;
            let n = place(up) - place(DVec3::ZERO);
            let u = n.any_orthonormal_vector();
            let w = n.cross(u);
            let mut order: Vec<(f64, u32)> =
                cap.iter().zip(&local).map(|(&i, p)| ((*p - centre).dot(w).atan2((*p - centre).dot(u)), i)).collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0));
            for k in 1..order.len() - 1 {
                self.push([order[0].1, order[k].1, order[k + 1].1], hollow);
            }
        }
    }

    fn push(&mut self, t: [u32; 3], hollow: bool) {
        self.triangles.push(if hollow { [t[0], t[2], t[1]] } else { t });
    }
}
