//! The (θ, φ) grid the tables share: θ ∈ [−90°, 90°] with both ends, φ ∈ [−180°, 180°) wrapping,
//! or only the part of it a session's poses reach ([`TiltRange`]).

use super::TableError;
use crate::tilt::Tilt;

/// A range of tilts, degrees: θ from `theta[0]` to `theta[1]`, and φ from `phi_start` going up by
/// `phi_span` (≥ 360 means all around; the range may cross ±180°).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TiltRange {
    /// θ range, degrees, within [−90, 90].
    pub theta: [f64; 2],
    /// Where the φ range starts, degrees.
    pub phi_start: f64,
    /// How far the φ range goes up from `phi_start`, degrees (≥ 360: all around).
    pub phi_span: f64,
}

impl TiltRange {
    /// Every tilt.
    pub const ALL: TiltRange = TiltRange { theta: [-90.0, 90.0], phi_start: -180.0, phi_span: 360.0 };

    /// Whether this is every tilt.
    pub fn is_all(&self) -> bool {
        self.theta[0] <= -90.0 && self.theta[1] >= 90.0 && self.phi_span >= 360.0
    }

    /// The smallest range holding every tilt in `tilts` (φ by the largest gap left uncovered),
    /// widened by `margin` degrees on each side. Empty input gives the upright tilt.
    pub fn covering(tilts: impl IntoIterator<Item = Tilt>, margin: f64) -> TiltRange {
        let (mut tlo, mut thi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut phis = Vec::new();
        for t in tilts {
            let th = t.theta.to_degrees();
            tlo = tlo.min(th);
            thi = thi.max(th);
            // Near a pole φ is meaningless: the whole circle is needed there.
            if th.abs() > 89.0 {
                phis.extend([-180.0, -90.0, 0.0, 90.0]);
            }
            phis.push((t.phi.to_degrees() + 180.0).rem_euclid(360.0) - 180.0);
        }
        if phis.is_empty() {
            return TiltRange { theta: [-margin, margin], phi_start: -margin, phi_span: 2.0 * margin };
        }
        phis.sort_by(f64::total_cmp);
        // The largest gap between consecutive φ (cyclically) is the part left out.
        let (mut gap, mut start) = (phis[0] + 360.0 - phis[phis.len() - 1], phis[0]);
        for w in phis.windows(2) {
            if w[1] - w[0] > gap {
                gap = w[1] - w[0];
                start = w[1];
            }
        }
        TiltRange { theta: [tlo, thi], phi_start: start, phi_span: 360.0 - gap }.widened(margin)
    }

    /// The range widened by `margin` degrees on each side (θ kept within the poles).
    pub fn widened(self, margin: f64) -> TiltRange {
        TiltRange {
            theta: [(self.theta[0] - margin).max(-90.0), (self.theta[1] + margin).min(90.0)],
            phi_start: self.phi_start - margin,
            phi_span: (self.phi_span + 2.0 * margin).min(360.0),
        }
    }
}

/// A tilt grid with steps that divide the ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltGrid {
    /// Δθ, degrees.
    pub dtheta: f64,
    /// Δφ, degrees.
    pub dphi: f64,
    /// Nodes along θ (both ends included).
    pub ntheta: usize,
    /// Nodes along φ (when wrapping, −180° is included and +180° is the same node).
    pub nphi: usize,
    /// θ of the first node, degrees.
    pub theta0: f64,
    /// φ of the first node, degrees.
    pub phi0: f64,
    /// Whether φ wraps all around.
    pub wrap: bool,
}

/// Where a tilt falls: the four surrounding nodes (column indices) and their bilinear weights.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Column indices, row-major in θ then φ.
    pub cols: [usize; 4],
    /// Bilinear weights (sum 1).
    pub w: [f64; 4],
}

/// Whether `step` divides `range` (to 1e-9 relative).
pub fn divides(step: f64, range: f64) -> bool {
    step > 0.0 && step <= range && (range / step - (range / step).round()).abs() < 1e-9
}

impl TiltGrid {
    /// The grid over every tilt with steps Δθ, Δφ (degrees), or why not.
    pub fn new(dtheta: f64, dphi: f64) -> Result<TiltGrid, TableError> {
        Self::over(dtheta, dphi, TiltRange::ALL)
    }

    /// The grid with steps Δθ, Δφ (degrees) whose cells cover `range`, or why not. Nodes sit on
    /// multiples of the steps from θ = −90° and φ = −180°, so a smaller range gives a sub-grid of
    /// the full one.
    pub fn over(dtheta: f64, dphi: f64, range: TiltRange) -> Result<TiltGrid, TableError> {
        if !(divides(dtheta, 180.0) && divides(dphi, 360.0)) {
            return Err(TableError::TiltSteps { dtheta, dphi });
        }
        let full_t = (180.0 / dtheta).round() as i64;
        let i0 = (((range.theta[0] + 90.0) / dtheta + 1e-9).floor() as i64).clamp(0, full_t - 1);
        let i1 = (((range.theta[1] + 90.0) / dtheta - 1e-9).ceil() as i64).clamp(i0 + 1, full_t);
        let full_p = (360.0 / dphi).round() as i64;
        let (phi0, nphi, wrap) = if range.phi_span + 2.0 * dphi >= 360.0 || !range.phi_span.is_finite() {
            (-180.0, full_p as usize, true)
        } else {
            let j0 = ((range.phi_start + 180.0) / dphi + 1e-9).floor() as i64;
            let j1 = ((range.phi_start + range.phi_span + 180.0) / dphi - 1e-9).ceil() as i64;
            (-180.0 + j0 as f64 * dphi, (j1 - j0 + 1).max(2) as usize, false)
        };
        Ok(TiltGrid {
            dtheta,
            dphi,
            ntheta: (i1 - i0 + 1) as usize,
            nphi,
            theta0: -90.0 + i0 as f64 * dtheta,
            phi0,
            wrap,
        })
    }

    /// The tilts this grid covers.
    pub fn range(&self) -> TiltRange {
        TiltRange {
            theta: [self.theta0, self.theta0 + (self.ntheta - 1) as f64 * self.dtheta],
            phi_start: self.phi0,
            phi_span: if self.wrap { 360.0 } else { (self.nphi - 1) as f64 * self.dphi },
        }
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.ntheta * self.nphi
    }

    /// Cells along φ in a row: every gap between φ nodes, and the one across ±180° when φ wraps.
    pub fn cells_per_row(&self) -> usize {
        if self.wrap { self.nphi } else { self.nphi - 1 }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        (self.ntheta - 1) * self.cells_per_row()
    }

    /// The tilt at the centre of cell `n` (row-major over [`TiltGrid::cells`]) and its cell: where
    /// a bilinear blend errs most, so where the tables check themselves.
    pub fn cell_centre(&self, n: usize) -> (Tilt, Cell) {
        let per_row = self.cells_per_row();
        let tilt = self.tilt_at((n / per_row) as f64 + 0.5, (n % per_row) as f64 + 0.5);
        (tilt, self.cell(tilt))
    }

    /// The tilt at fractions (`s`, `t`) of cell `n` along θ and φ (½, ½ is its centre), and the
    /// cell.
    pub fn cell_point(&self, n: usize, s: f64, t: f64) -> (Tilt, Cell) {
        let per_row = self.cells_per_row();
        let tilt = self.tilt_at((n / per_row) as f64 + s, (n % per_row) as f64 + t);
        (tilt, self.cell(tilt))
    }

    /// The cosine of a cell's diagonal: a face whose normal is within it of ±up is level
    /// somewhere in the cell (a kink in v that no check at nodes resolves).
    pub fn level_cos(&self) -> f64 {
        (self.dtheta.powi(2) + self.dphi.powi(2)).sqrt().to_radians().cos()
    }

    /// Whether the grid has no columns (never, for a valid grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The tilt of column `c`.
    pub fn tilt(&self, c: usize) -> Tilt {
        let (i, j) = (c / self.nphi, c % self.nphi);
        Tilt::from_degrees(self.theta0 + i as f64 * self.dtheta, self.phi0 + j as f64 * self.dphi)
    }

    /// The tilt at real grid coordinates (i along θ, j along φ; φ wraps, θ is clamped to the
    /// grid's ends, and, without wrapping, φ to its ends).
    pub fn tilt_at(&self, i: f64, j: f64) -> Tilt {
        let i = i.clamp(0.0, (self.ntheta - 1) as f64);
        let j = if self.wrap { j } else { j.clamp(0.0, (self.nphi - 1) as f64) };
        Tilt::from_degrees(self.theta0 + i * self.dtheta, self.phi0 + j * self.dphi)
    }

    /// Grid coordinates of a tilt: (θ index, φ index) as reals, φ wrapped; φ outside a
    /// non-wrapping range is returned as is (negative or past the last node).
    fn coords(&self, tilt: Tilt) -> (f64, f64) {
        let t = (tilt.theta.to_degrees() - self.theta0) / self.dtheta;
        let p = (tilt.phi.to_degrees() - self.phi0).rem_euclid(360.0) / self.dphi;
        (t, if self.wrap { p.rem_euclid(self.nphi as f64) } else { p })
    }

    fn cell_at(&self, t: f64, p: f64) -> Cell {
        let t = t.clamp(0.0, (self.ntheta - 1) as f64);
        let i = (t.floor() as usize).min(self.ntheta - 2);
        let wt = t - i as f64;
        let (j, j1, wp) = if self.wrap {
            let j = (p.floor() as usize) % self.nphi;
            (j, (j + 1) % self.nphi, p - p.floor())
        } else {
            let p = p.clamp(0.0, (self.nphi - 1) as f64);
            let j = (p.floor() as usize).min(self.nphi - 2);
            (j, j + 1, p - j as f64)
        };
        let np = self.nphi;
        Cell {
            cols: [i * np + j, i * np + j1, (i + 1) * np + j, (i + 1) * np + j1],
            w: [(1.0 - wt) * (1.0 - wp), (1.0 - wt) * wp, wt * (1.0 - wp), wt * wp],
        }
    }

    /// The cell holding `tilt` (θ clamped to the grid's ends, φ wrapped or clamped).
    pub fn cell(&self, tilt: Tilt) -> Cell {
        let (t, p) = self.coords(tilt);
        self.cell_at(t, p)
    }

    /// The cell holding `tilt`, or why the grid does not reach it (to 1e-9 of a step).
    pub fn cell_within(&self, tilt: Tilt) -> Result<Cell, TableError> {
        let (t, p) = self.coords(tilt);
        let outside_t = !(t >= -1e-9 && t <= (self.ntheta - 1) as f64 + 1e-9);
        let outside_p = !(self.wrap || p <= (self.nphi - 1) as f64 + 1e-9 || p >= 360.0 / self.dphi - 1e-9);
        if outside_t || outside_p {
            return Err(TableError::OutsideRange {
                theta: tilt.theta.to_degrees(),
                phi: tilt.phi.to_degrees(),
                range: self.range(),
            });
        }
        // Just below φ0 (within rounding) counts as φ0 in a range that does not wrap; in one that
        // does, past the last node is the seam's cell (it once snapped to φ0's: queries between
        // the last φ node and 180° read the wrong cell, by up to 1.1 cc on generated bottles).
        let p = if !self.wrap && p > (self.nphi - 1) as f64 + 1e-9 { 0.0 } else { p };
        Ok(self.cell_at(t, p))
    }
}
