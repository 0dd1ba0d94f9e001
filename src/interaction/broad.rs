//! The broad phase of the catch tests (issue 15): a uniform grid over the vessels' swept boxes for
//! a step, so a particle's path is tested only against the vessels whose swept box its own box
//! overlaps. Both boxes are conservative (a path that catches lies in both), so the narrow test
//! ([`super::Sweep::catches`]) on the candidates, in catch order, finds exactly what testing
//! every vessel finds.

use glam::DVec3;

/// Vessels (indices into a step's sweeps) binned by the grid cells their boxes overlap.
#[derive(Clone, Debug)]
pub struct Grid {
    origin: DVec3,
    inv_cell: f64,
    dims: [i64; 3],
    /// Cell c's items are `items[starts[c]..starts[c + 1]]`, ascending.
    starts: Vec<u32>,
    items: Vec<u32>,
    boxes: Vec<[DVec3; 2]>,
}

impl Grid {
    /// A grid over `boxes` (min, max corners): cells about the size of the largest box, at most
    /// 4 per box along each axis of the whole extent.
    pub fn new(boxes: Vec<[DVec3; 2]>) -> Grid {
        let (lo, hi) =
            boxes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), b| (lo.min(b[0]), hi.max(b[1])));
        let largest = boxes.iter().map(|b| (b[1] - b[0]).max_element()).fold(0.0, f64::max).max(1e-9);
        let extent = (hi - lo).max(DVec3::splat(1e-9));
        // Cells no smaller than the largest box, and not more cells than 64 per box in all.
        let mut cell = largest;
        let budget = 64.0 * boxes.len().max(1) as f64;
        while (extent.x / cell).ceil() * (extent.y / cell).ceil() * (extent.z / cell).ceil() > budget {
            cell *= 2.0;
        }
        let dims = [
            ((extent.x / cell).ceil() as i64).max(1),
            ((extent.y / cell).ceil() as i64).max(1),
            ((extent.z / cell).ceil() as i64).max(1),
        ];
        let inv_cell = 1.0 / cell;
        let mut g = Grid { origin: lo, inv_cell, dims, starts: Vec::new(), items: Vec::new(), boxes };
        let ncells = (dims[0] * dims[1] * dims[2]) as usize;
        let mut count = vec![0u32; ncells + 1];
        for b in &g.boxes {
            g.each_cell(b[0], b[1], |c| count[c + 1] += 1);
        }
        for c in 0..ncells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[ncells] as usize];
        for (k, b) in g.boxes.iter().enumerate() {
            g.each_cell(b[0], b[1], |c| {
                items[fill[c] as usize] = k as u32;
                fill[c] += 1;
            });
        }
        g.starts = count;
        g.items = items;
        g
    }

    fn cell_range(&self, lo: DVec3, hi: DVec3) -> Option<([i64; 3], [i64; 3])> {
        let a = ((lo - self.origin) * self.inv_cell).floor();
        let b = ((hi - self.origin) * self.inv_cell).floor();
        let mut from = [0i64; 3];
        let mut to = [0i64; 3];
        for k in 0..3 {
            let (x, y) = (a[k] as i64, b[k] as i64);
            if y < 0 || x >= self.dims[k] || !(a[k].is_finite() && b[k].is_finite()) {
                return None;
            }
            from[k] = x.max(0);
            to[k] = y.min(self.dims[k] - 1);
        }
        Some((from, to))
    }

    fn each_cell(&self, lo: DVec3, hi: DVec3, mut f: impl FnMut(usize)) {
        let Some((a, b)) = self.cell_range(lo, hi) else { return };
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    f(((z * self.dims[1] + y) * self.dims[0] + x) as usize);
                }
            }
        }
    }

    /// The grid's lowest corner (cell boundaries are at `origin + k · cell`).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The cells' edge, cm.
    pub fn cell(&self) -> f64 {
        1.0 / self.inv_cell
    }

    /// The boxes (indices, ascending, once each) that overlap [lo, hi] (closed: touching counts).
    pub fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        out.clear();
        self.each_cell(lo, hi, |c| {
            for &k in &self.items[self.starts[c] as usize..self.starts[c + 1] as usize] {
                let b = self.boxes[k as usize];
                if b[0].cmple(hi).all() && b[1].cmpge(lo).all() {
                    out.push(k);
                }
            }
        });
        out.sort_unstable();
        out.dedup();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_finds_exactly_the_overlapping_boxes_even_on_cell_boundaries() {
        let mut rng = crate::rng::SplitMix64::new(15);
        let boxes: Vec<[DVec3; 2]> = (0..300)
            .map(|_| {
                let c = DVec3::new(rng.range(-100.0, 100.0), rng.range(-10.0, 10.0), rng.range(-100.0, 100.0));
                let h = DVec3::splat(rng.range(0.5, 5.0));
                [c - h, c + h]
            })
            .collect();
        let g = Grid::new(boxes.clone());
        let mut out = Vec::new();
        for i in 0..2000 {
            // Every fourth query sits exactly on a box's face (and so on a cell boundary when the
            // face does).
            let (lo, hi) = if i % 4 == 0 {
                let b = boxes[i % boxes.len()];
                (DVec3::new(b[1].x, b[0].y, b[0].z), DVec3::new(b[1].x, b[0].y, b[0].z))
            } else {
                let c = DVec3::new(rng.range(-110.0, 110.0), rng.range(-15.0, 15.0), rng.range(-110.0, 110.0));
                (c, c + DVec3::splat(rng.range(0.0, 3.0)))
            };
            g.query(lo, hi, &mut out);
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&k| {
                    let b = boxes[k as usize];
                    b[0].cmple(hi).all() && b[1].cmpge(lo).all()
                })
                .collect();
            assert_eq!(out, want, "query {lo:?}..{hi:?}");
        }
        // A grid cell boundary itself: the origin plus whole cells.
        let p = g.origin + DVec3::splat(1.0 / g.inv_cell);
        g.query(p, p, &mut out);
        let want: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&k| boxes[k as usize][0].cmple(p).all() && boxes[k as usize][1].cmpge(p).all())
            .collect();
        assert_eq!(out, want);
    }
}
