//! The (θ, φ) grid the tables share: θ ∈ [−90°, 90°] with both ends, φ ∈ [−180°, 180°) wrapping.

use crate::pose::Tilt;

/// A tilt grid with steps that divide the ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltGrid {
    /// Δθ, degrees.
    pub dtheta: f64,
    /// Δφ, degrees.
    pub dphi: f64,
    /// Nodes along θ (both poles included).
    pub ntheta: usize,
    /// Nodes along φ (−180° included, +180° is the same node).
    pub nphi: usize,
}

/// Where a tilt falls: the four surrounding nodes (column indices) and their bilinear weights.
pub struct Cell {
    /// Column indices, row-major in θ then φ.
    pub cols: [usize; 4],
    /// Bilinear weights (sum 1).
    pub w: [f64; 4],
}

/// Whether `step` divides `range` (to 1e-9 relative).
pub fn divides(step: f64, range: f64) -> bool {
    step > 0.0 && (range / step - (range / step).round()).abs() < 1e-9
}

impl TiltGrid {
    /// The grid with steps Δθ, Δφ (degrees), or why not.
    pub fn new(dtheta: f64, dphi: f64) -> Result<TiltGrid, String> {
        if !(divides(dtheta, 180.0) && divides(dphi, 360.0)) {
            return Err(format!("steps {dtheta}° × {dphi}° must divide 180° and 360°"));
        }
        Ok(TiltGrid {
            dtheta,
            dphi,
            ntheta: (180.0 / dtheta).round() as usize + 1,
            nphi: (360.0 / dphi).round() as usize,
        })
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.ntheta * self.nphi
    }

    /// Whether the grid has no columns (never, for a valid grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The tilt of column `c`.
    pub fn tilt(&self, c: usize) -> Tilt {
        let (i, j) = (c / self.nphi, c % self.nphi);
        Tilt::from_degrees(-90.0 + i as f64 * self.dtheta, -180.0 + j as f64 * self.dphi)
    }

    /// The cell holding `tilt` (θ clamped to the poles, φ wrapped).
    pub fn cell(&self, tilt: Tilt) -> Cell {
        let t = ((tilt.theta.to_degrees() + 90.0) / self.dtheta).clamp(0.0, (self.ntheta - 1) as f64);
        let i = (t.floor() as usize).min(self.ntheta - 2);
        let wt = t - i as f64;
        let p = ((tilt.phi.to_degrees() + 180.0) / self.dphi).rem_euclid(self.nphi as f64);
        let j = (p.floor() as usize) % self.nphi;
        let wp = p - p.floor();
        let (np, j1) = (self.nphi, (j + 1) % self.nphi);
        Cell {
            cols: [i * np + j, i * np + j1, (i + 1) * np + j, (i + 1) * np + j1],
            w: [(1.0 - wt) * (1.0 - wp), (1.0 - wt) * wp, wt * (1.0 - wp), wt * wp],
        }
    }
}
