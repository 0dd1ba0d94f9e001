//! The paper's table: V over (θ, φ, H·100/r) with trilinear interpolation (section 4).
//!
//! θ ∈ [−90°, 90°], φ ∈ [−180°, 180°) wrapping, H·100/r ∈ [−100, 100], steps chosen by the user.
//! Each (θ, φ) column stores only its band, from the last node below the bottom to the first node
//! above the overflow point; below it V is 0, above it Vm. h searches the same interpolant, so
//! v(h(V)) = V and h is monotone.

use rayon::prelude::*;

use super::Located;
use super::TableError;
use super::grid::{Cell, TiltGrid, divides};
use crate::tilt::Tilt;
use crate::vessel::Vessel;

/// Grid steps of a paper table.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PaperLutSpec {
    /// Δθ, degrees (divides 180).
    pub dtheta: f64,
    /// Δφ, degrees (divides 360).
    pub dphi: f64,
    /// ΔH in units of r/100.
    pub dh: f64,
}

impl PaperLutSpec {
    /// The paper's own grid: 1° × 1° × r/100.
    pub const PAPER: PaperLutSpec = PaperLutSpec { dtheta: 1.0, dphi: 1.0, dh: 1.0 };
}

/// One (θ, φ) column: node values from `first` on, 0 below them and `vm` above.
#[derive(Clone, Debug, PartialEq)]
struct Column {
    first: i32,
    values: Vec<f32>,
    vm: f32,
}

impl Column {
    #[inline]
    fn at(&self, k: i32) -> f32 {
        let i = k - self.first;
        if i < 0 {
            0.0
        } else if (i as usize) < self.values.len() {
            self.values[i as usize]
        } else {
            self.vm
        }
    }
}

/// The paper's look-up table of one vessel's cavity volume.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperLut {
    spec: PaperLutSpec,
    radius: f64,
    grid: TiltGrid,
    nh: i32,
    columns: Vec<Column>,
    bound: f64,
}

impl PaperLut {
    /// Build the table for `vessel` (exact values at every node, columns in parallel; the result
    /// does not depend on the thread count).
    pub fn build(vessel: &Vessel, spec: PaperLutSpec) -> Result<PaperLut, TableError> {
        Self::build_of(vessel, spec, false)
    }

    /// The second table of the paper: v⁺, the outer hull's volume below H (walls included),
    /// clamped at the overflow point like v.
    pub fn build_outer(vessel: &Vessel, spec: PaperLutSpec) -> Result<PaperLut, TableError> {
        Self::build_of(vessel, spec, true)
    }

    fn build_of(vessel: &Vessel, spec: PaperLutSpec, outer: bool) -> Result<PaperLut, TableError> {
        let grid = TiltGrid::new(spec.dtheta, spec.dphi)?;
        if !divides(spec.dh, 200.0) {
            return Err(TableError::HeightStep { what: "height", step: spec.dh, rule: "divide 200" });
        }
        let nh = (200.0 / spec.dh).round() as i32 + 1;
        let r = vessel.radius;
        let height = |k: i32| (-100.0 + k as f64 * spec.dh) * r / 100.0;
        let columns: Vec<Column> = (0..grid.len())
            .into_par_iter()
            .map(|c| {
                let at = vessel.at(grid.tilt(c));
                let v = |h: f64| if outer { at.outer_volume(h) } else { at.volume(h) };
                let vm = v(at.overflow_height());
                let node = |h: f64| (h / r * 100.0 + 100.0) / spec.dh;
                let last = (node(at.overflow_height()).ceil() as i32).clamp(0, nh - 1);
                // From the last node at zero (the outer hull starts below the cavity's bottom).
                let mut first = (node(at.bottom()).floor() as i32).clamp(0, last);
                while first > 0 && v(height(first)) > 0.0 {
                    first -= 1;
                }
                let values = (first..=last).map(|k| v(height(k)) as f32).collect();
                Column { first, values, vm: vm as f32 }
            })
            .collect();
        let mut lut = PaperLut { spec, radius: r, grid, nh, columns, bound: 0.0 };
        lut.bound = lut.estimate_bound();
        Ok(lut)
    }

    /// The grid steps.
    pub fn spec(&self) -> PaperLutSpec {
        self.spec
    }

    /// Bytes held by the table.
    pub fn bytes(&self) -> usize {
        self.columns.iter().map(|c| c.values.len() * 4 + std::mem::size_of::<Column>()).sum::<usize>()
            + std::mem::size_of::<Self>()
    }

    /// The stored volumes as a dense (θ, φ, H) array over the nodes any column's band holds.
    pub fn dense(&self) -> super::Dense {
        let bands: Vec<(i32, usize)> = self.columns.iter().map(|c| (c.first, c.values.len())).collect();
        let step = self.spec.dh * self.radius / 100.0;
        super::Dense::gather(&self.grid, &bands, |c, k| self.columns[c].at(k), -self.radius, step)
    }

    /// Nodes stored.
    pub fn nodes(&self) -> usize {
        self.columns.iter().map(|c| c.values.len()).sum()
    }

    /// The table's own bound on |v_table − v_exact|, cc: a quarter of the largest second
    /// difference of the node values along any axis (the trilinear error term h²·v″/8, doubled),
    /// plus the f32 rounding of the largest value.
    pub fn error_bound(&self) -> f64 {
        self.bound
    }

    fn estimate_bound(&self) -> f64 {
        let (nt, np) = (self.grid.ntheta, self.grid.nphi);
        let col = |i: usize, j: usize| &self.columns[i * np + j % np];
        let mut worst: f64 = 0.0;
        for i in 0..nt {
            for j in 0..np {
                let c = col(i, j);
                let (lo, hi) = (c.first - 1, c.first + c.values.len() as i32 + 1);
                for k in lo..=hi {
                    let v = c.at(k) as f64;
                    let dh = (c.at(k - 1) as f64 - 2.0 * v + c.at(k + 1) as f64).abs();
                    let dp = (col(i, j + np - 1).at(k) as f64 - 2.0 * v + col(i, j + 1).at(k) as f64).abs();
                    let dt = if i > 0 && i + 1 < nt {
                        (col(i - 1, j).at(k) as f64 - 2.0 * v + col(i + 1, j).at(k) as f64).abs()
                    } else {
                        0.0
                    };
                    worst = worst.max(dh + dp + dt);
                }
            }
        }
        let vmax = self.columns.iter().map(|c| c.vm as f64).fold(0.0, f64::max);
        worst / 4.0 + vmax * f32::EPSILON as f64
    }

    fn cell(&self, tilt: Tilt) -> Cell {
        self.grid.cell(tilt)
    }

    /// Locate `tilt` (cell and weights) once for several queries at it.
    pub fn locate(&self, tilt: Tilt) -> Located {
        Located { cell: self.cell(tilt), ..Located::unlocated(tilt) }
    }

    /// dv/dH of the interpolant at H (cm²): the free-surface area the table implies.
    pub fn area(&self, tilt: Tilt, height: f64) -> f64 {
        self.area_at(&self.locate(tilt), height)
    }

    /// dv/dH at a located tilt, cm².
    pub fn area_at(&self, at: &Located, height: f64) -> f64 {
        let cell = &at.cell;
        let x = (height / self.radius * 100.0 + 100.0) / self.spec.dh;
        if x < 0.0 || x > (self.nh - 1) as f64 {
            return 0.0;
        }
        let k = (x.floor() as i32).min(self.nh - 2);
        (self.node_sum(cell, k + 1) - self.node_sum(cell, k)) / (self.spec.dh * self.radius / 100.0)
    }

    /// The interpolant's value summed over a cell's columns at H node `k`.
    #[inline]
    fn node_sum(&self, cell: &Cell, k: i32) -> f64 {
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].at(k) as f64).sum()
    }

    /// v(θ, φ, H) from the table, cc.
    pub fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        self.volume_at(&self.locate(tilt), height)
    }

    /// v at a located tilt, cc.
    pub fn volume_at(&self, at: &Located, height: f64) -> f64 {
        let cell = &at.cell;
        let x = ((height / self.radius * 100.0 + 100.0) / self.spec.dh).clamp(0.0, (self.nh - 1) as f64);
        let k = (x.floor() as i32).min(self.nh - 2);
        let w = x - k as f64;
        let (a, b) = (self.node_sum(cell, k), self.node_sum(cell, k + 1));
        a + (b - a) * w
    }

    /// Vm(θ, φ) from the table, cc.
    pub fn max_volume(&self, tilt: Tilt) -> f64 {
        self.max_volume_at(&self.locate(tilt))
    }

    /// Vm at a located tilt, cc.
    pub fn max_volume_at(&self, at: &Located) -> f64 {
        let cell = &at.cell;
        (0..4).map(|c| cell.w[c] * self.columns[cell.cols[c]].vm as f64).sum()
    }

    /// h(θ, φ, V) by searching the same interpolant: v(h(V)) = V for 0 < V < Vm, and h is
    /// monotone in V. Outside, the ends of the interpolant's rising part.
    pub fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        self.height_at(&self.locate(tilt), volume)
    }

    /// h at a located tilt, cm.
    pub fn height_at(&self, at: &Located, volume: f64) -> f64 {
        let cell = &at.cell;
        let node_h = |k: i32, frac: f64| (-100.0 + (k as f64 + frac) * self.spec.dh) * self.radius / 100.0;
        // The rising part of the interpolant lies between the lowest and highest band nodes.
        let lo_k = cell.cols.iter().map(|&c| self.columns[c].first - 1).min().unwrap_or(0).max(0);
        let hi_k = cell
            .cols
            .iter()
            .map(|&c| self.columns[c].first + self.columns[c].values.len() as i32)
            .max()
            .unwrap_or(self.nh - 1)
            .min(self.nh - 1);
        if !(volume > 0.0) {
            // The highest node still at zero.
            let mut k = lo_k;
            while k < hi_k && self.node_sum(cell, k + 1) <= 0.0 {
                k += 1;
            }
            return node_h(k, 0.0);
        }
        let (a, mut b) = (lo_k, hi_k);
        if self.node_sum(cell, b) <= volume {
            // At or above Vm: the first node where the interpolant gets there.
            let top = self.node_sum(cell, b);
            while b > a && self.node_sum(cell, b - 1) >= top {
                b -= 1;
            }
            return node_h(b, 0.0);
        }
        // Binary search: S(a) ≤ V < S(a + 1).
        let a = super::last_node_at_most(a, b, volume, |m| self.node_sum(cell, m));
        let b = a + 1;
        let (sa, sb) = (self.node_sum(cell, a), self.node_sum(cell, b));
        node_h(a, (volume - sa) / (sb - sa))
    }
}
