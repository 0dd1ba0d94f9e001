//! A better table: V by depth below the overflow point, cubic Hermite in depth with the exact
//! slope A, bilinear over (θ, φ).
//!
//! The paper's table clamps each column at its own Vm, so near the overflow point neighbouring
//! columns disagree about where the clamp is and the trilinear blend errs by A × (how far F moves
//! per step). Indexing every column by the depth d = F_y − H below its own overflow point, and
//! evaluating all four corners at the depth below the query's (interpolated) F_y, puts the clamp at
//! d = 0 for all of them. Within a column v is piecewise cubic in H and A = dv/dH is known exactly,
//! so Hermite in depth (slopes limited so each piece stays monotone) is nearly exact.

use rayon::prelude::*;

use crate::pose::Tilt;
use crate::vessel::Vessel;

/// Grid steps of a depth table.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DepthLutSpec {
    /// Δθ, degrees (divides 180).
    pub dtheta: f64,
    /// Δφ, degrees (divides 360).
    pub dphi: f64,
    /// Δd in units of r/100.
    pub dd: f64,
}

#[derive(Clone, Debug, PartialEq)]
struct Column {
    overflow: f32,
    vm: f32,
    /// (v, dv/dd) at depths 0, Δd, 2Δd, …; past the last node v is 0.
    nodes: Vec<[f32; 2]>,
}

impl Column {
    /// (v, dv/dd) at node k (k ≥ 0); 0 beyond the band.
    #[inline]
    fn node(&self, k: usize) -> [f64; 2] {
        self.nodes.get(k).map_or([0.0, 0.0], |n| [n[0] as f64, n[1] as f64])
    }
}

/// The depth-indexed Hermite table of one vessel's cavity volume.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthLut {
    spec: DepthLutSpec,
    step: f64,
    ntheta: usize,
    nphi: usize,
    columns: Vec<Column>,
}

struct Cell {
    cols: [usize; 4],
    w: [f64; 4],
}

fn hermite(p: [f64; 2], q: [f64; 2], h: f64, t: f64) -> f64 {
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * p[0]
        + (t3 - 2.0 * t2 + t) * h * p[1]
        + (-2.0 * t3 + 3.0 * t2) * q[0]
        + (t3 - t2) * h * q[1]
}

impl DepthLut {
    /// Build the table (columns in parallel; deterministic).
    pub fn build(vessel: &Vessel, spec: DepthLutSpec) -> Result<DepthLut, String> {
        let ok = |x: f64, range: f64| x > 0.0 && (range / x - (range / x).round()).abs() < 1e-9;
        if !(ok(spec.dtheta, 180.0) && ok(spec.dphi, 360.0) && spec.dd > 0.0 && spec.dd <= 100.0) {
            return Err(format!(
                "steps {}° × {}° × {} r/100 must divide 180° and 360°, and the depth step be in (0, 100]",
                spec.dtheta, spec.dphi, spec.dd
            ));
        }
        let ntheta = (180.0 / spec.dtheta).round() as usize + 1;
        let nphi = (360.0 / spec.dphi).round() as usize;
        let step = spec.dd * vessel.radius / 100.0;
        let columns = (0..ntheta * nphi)
            .into_par_iter()
            .map(|c| {
                let (i, j) = (c / nphi, c % nphi);
                let at = vessel.at(Tilt::from_degrees(-90.0 + i as f64 * spec.dtheta, -180.0 + j as f64 * spec.dphi));
                let (top, bottom) = (at.overflow_height(), at.bottom());
                let n = ((top - bottom) / step).ceil().max(0.0) as usize + 1;
                let mut nodes: Vec<[f64; 2]> = (0..n)
                    .map(|k| {
                        let (v, a) = at.volume_and_area(top - k as f64 * step);
                        [v, -a] // dv/dd = −A
                    })
                    .collect();
                // Fritsch–Carlson: keep every piece monotone (v falls with depth).
                for k in 0..n.saturating_sub(1) {
                    let secant = (nodes[k + 1][0] - nodes[k][0]) / step;
                    if secant == 0.0 {
                        nodes[k][1] = 0.0;
                        nodes[k + 1][1] = 0.0;
                        continue;
                    }
                    let (a, b) = (nodes[k][1] / secant, nodes[k + 1][1] / secant);
                    let s = a * a + b * b;
                    if s > 9.0 {
                        let tau = 3.0 / s.sqrt();
                        nodes[k][1] = tau * a * secant;
                        nodes[k + 1][1] = tau * b * secant;
                    }
                }
                Column {
                    overflow: top as f32,
                    vm: at.max_volume() as f32,
                    nodes: nodes.into_iter().map(|[v, d]| [v as f32, d as f32]).collect(),
                }
            })
            .collect();
        Ok(DepthLut { spec, step, ntheta, nphi, columns })
    }

    /// The grid steps.
    pub fn spec(&self) -> DepthLutSpec {
        self.spec
    }

    /// Bytes held by the table.
    pub fn bytes(&self) -> usize {
        self.columns.iter().map(|c| c.nodes.len() * 8 + std::mem::size_of::<Column>()).sum::<usize>()
            + std::mem::size_of::<Self>()
    }

    fn cell(&self, tilt: Tilt) -> Cell {
        let t = ((tilt.theta.to_degrees() + 90.0) / self.spec.dtheta).clamp(0.0, (self.ntheta - 1) as f64);
        let i = (t.floor() as usize).min(self.ntheta - 2);
        let wt = t - i as f64;
        let p = ((tilt.phi.to_degrees() + 180.0) / self.spec.dphi).rem_euclid(self.nphi as f64);
        let j = (p.floor() as usize) % self.nphi;
        let wp = p - p.floor();
        let (np, j1) = (self.nphi, (j + 1) % self.nphi);
        Cell {
            cols: [i * np + j, i * np + j1, (i + 1) * np + j, (i + 1) * np + j1],
            w: [(1.0 - wt) * (1.0 - wp), (1.0 - wt) * wp, wt * (1.0 - wp), wt * wp],
        }
    }

    fn overflow_of(&self, cell: &Cell) -> f64 {
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].overflow as f64).sum()
    }

    /// The blend at depth node k (exact node values).
    fn node_sum(&self, cell: &Cell, k: usize) -> f64 {
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].node(k)[0]).sum()
    }

    /// The blend at depth d ≥ 0 (cm).
    fn at_depth(&self, cell: &Cell, d: f64) -> f64 {
        let x = d / self.step;
        let k = x.floor() as usize;
        let t = x - k as f64;
        (0..4)
            .map(|c| {
                let col = &self.columns[cell.cols[c]];
                cell.w[c] * hermite(col.node(k), col.node(k + 1), self.step, t).max(0.0)
            })
            .sum()
    }

    /// v(θ, φ, H) from the table, cc.
    pub fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        let cell = self.cell(tilt);
        let d = self.overflow_of(&cell) - height;
        if d <= 0.0 {
            return self.max_volume_of(&cell);
        }
        self.at_depth(&cell, d)
    }

    fn max_volume_of(&self, cell: &Cell) -> f64 {
        self.node_sum(cell, 0)
    }

    /// Vm(θ, φ) from the table, cc.
    pub fn max_volume(&self, tilt: Tilt) -> f64 {
        self.max_volume_of(&self.cell(tilt))
    }

    /// h(θ, φ, V) by inverting the same interpolant: v(h(V)) = V for 0 < V < Vm.
    pub fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        let cell = self.cell(tilt);
        let top = self.overflow_of(&cell);
        let n = cell.cols.iter().map(|&c| self.columns[c].nodes.len()).max().unwrap_or(1);
        if volume >= self.node_sum(&cell, 0) {
            return top;
        }
        let volume = volume.max(0.0);
        // Depth nodes: the blend falls with k. Find S(a) > V ≥ S(b).
        let (mut a, mut b) = (0usize, n);
        while b - a > 1 {
            let m = (a + b) / 2;
            if self.node_sum(&cell, m) > volume {
                a = m;
            } else {
                b = m;
            }
        }
        // Solve within [a, b]·step by bisection refined with secant steps.
        let (mut lo, mut hi) = (a as f64 * self.step, b as f64 * self.step);
        let (mut flo, mut fhi) = (self.at_depth(&cell, lo) - volume, self.at_depth(&cell, hi) - volume);
        for _ in 0..100 {
            if hi - lo <= 1e-13 * self.step.max(1e-300) * 100.0 {
                break;
            }
            let mut m = if flo != fhi { lo + (hi - lo) * flo / (flo - fhi) } else { 0.5 * (lo + hi) };
            if !(m > lo && m < hi) {
                m = 0.5 * (lo + hi);
            }
            let fm = self.at_depth(&cell, m) - volume;
            if fm == 0.0 {
                return top - m;
            }
            if fm > 0.0 {
                lo = m;
                flo = fm;
            } else {
                hi = m;
                fhi = fm;
            }
            // Keep shrinking from both sides (Illinois-style): halve the stale end's weight.
            if (hi - lo) > 0.5 * (b - a) as f64 * self.step {
                let mid = 0.5 * (lo + hi);
                let fmid = self.at_depth(&cell, mid) - volume;
                if fmid > 0.0 {
                    lo = mid;
                    flo = fmid;
                } else {
                    hi = mid;
                    fhi = fmid;
                }
            }
        }
        top - if flo.abs() < fhi.abs() { lo } else { hi }
    }
}
