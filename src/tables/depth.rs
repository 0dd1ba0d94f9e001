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

use super::TableError;
use super::grid::{Cell, TiltGrid};
use super::hull::{hermite, horner, limit_slopes};
use crate::tilt::Tilt;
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
    grid: TiltGrid,
    columns: Vec<Column>,
}

impl DepthLut {
    /// Build the table (columns in parallel; deterministic).
    pub fn build(vessel: &Vessel, spec: DepthLutSpec) -> Result<DepthLut, TableError> {
        let grid = TiltGrid::new(spec.dtheta, spec.dphi)?;
        if !(spec.dd > 0.0 && spec.dd <= 100.0) {
            return Err(TableError::HeightStep { what: "depth", step: spec.dd, rule: "be in (0, 100]" });
        }
        let step = spec.dd * vessel.radius / 100.0;
        let columns = (0..grid.len())
            .into_par_iter()
            .map(|c| {
                let at = vessel.at(grid.tilt(c));
                let (top, bottom) = (at.overflow_height(), at.bottom());
                let n = ((top - bottom) / step).ceil().max(0.0) as usize + 1;
                let mut nodes: Vec<[f64; 2]> = (0..n)
                    .map(|k| {
                        let (v, a) = at.volume_and_area(top - k as f64 * step);
                        [v, -a] // dv/dd = −A
                    })
                    .collect();
                // Keep every piece monotone (v falls with depth).
                limit_slopes(&mut nodes, step);
                Column {
                    overflow: top as f32,
                    vm: at.max_volume() as f32,
                    nodes: nodes.into_iter().map(|[v, d]| [v as f32, d as f32]).collect(),
                }
            })
            .collect();
        Ok(DepthLut { spec, step, grid, columns })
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
        self.grid.cell(tilt)
    }

    fn overflow_of(&self, cell: &Cell) -> f64 {
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].overflow as f64).sum()
    }

    /// The blend at depth node k (exact node values).
    fn node_sum(&self, cell: &Cell, k: usize) -> f64 {
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].node(k)[0]).sum()
    }

    /// The blended cubic (power basis in t ∈ [0, 1]) between depth nodes k and k + 1.
    fn piece(&self, cell: &Cell, k: usize) -> [f64; 4] {
        let mut out = [0.0; 4];
        for c in 0..4 {
            let col = &self.columns[cell.cols[c]];
            let h = hermite(col.node(k), col.node(k + 1), self.step);
            for (o, x) in out.iter_mut().zip(h) {
                *o += cell.w[c] * x;
            }
        }
        out
    }

    /// The blend at depth d ≥ 0 (cm).
    fn at_depth(&self, cell: &Cell, d: f64) -> f64 {
        let x = d / self.step;
        let k = x.floor() as usize;
        horner(&self.piece(cell, k), x - k as f64)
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
        // Within the piece the blend is one cubic in t, falling (each corner's piece is monotone):
        // Newton, kept inside a shrinking bracket.
        let c = self.piece(&cell, a);
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let mut t = 0.5;
        for _ in 0..60 {
            let f = horner(&c, t) - volume;
            if f > 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let slope = (3.0 * c[3] * t + 2.0 * c[2]) * t + c[1];
            let next = if slope < 0.0 { t - f / slope } else { f64::NAN };
            let next = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
            if (next - t).abs() <= 1e-15 || hi - lo <= 1e-15 {
                t = next;
                break;
            }
            t = next;
        }
        top - (a as f64 + t) * self.step
    }
}
