//! Look-up tables for the vessel functions, measured against the exact geometry.
//!
//! [`paper::PaperLut`] is the paper's table: V over (θ, φ, H·100/r), trilinear, h from the same
//! interpolant so that v(h(V)) = V. The exact f64 functions stay the reference every table is
//! measured against (`decant report accuracy`).

pub mod audit;
mod bound;
pub mod certify;
pub mod grid;
pub mod paper;
pub mod sweep;

pub use paper::{PaperLut, PaperLutSpec};
pub mod depth;

pub use depth::{DepthLut, DepthLutSpec};
pub mod hull;

pub use grid::TiltRange;
pub use hull::{HullLut, HullLutSpec};
pub mod parts;
pub mod view;

pub use parts::PartsLut;
pub use view::{Method, Steps, VesselTables, View};

use crate::tilt::Tilt;

/// Why a table cannot be built, or cannot answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Tilt steps that do not divide the tilt ranges.
    #[error("steps {dtheta}° × {dphi}° must divide 180° and 360°")]
    TiltSteps {
        /// Δθ, degrees.
        dtheta: f64,
        /// Δφ, degrees.
        dphi: f64,
    },
    /// A height (or depth) step that does not fit its range.
    #[error("the {what} step {step} r/100 must {rule}")]
    HeightStep {
        /// `height` or `depth`.
        what: &'static str,
        /// The step, r/100.
        step: f64,
        /// What it must do (`divide 200`).
        rule: &'static str,
    },
    /// A tilt outside the range the table covers.
    #[error(
        "tilt (θ {theta:.3}°, φ {phi:.3}°) is outside the table's range θ ∈ [{}°, {}°], φ ∈ [{}°, {}°]",
        range.theta[0], range.theta[1], range.phi_start, range.phi_start + range.phi_span
    )]
    OutsideRange {
        /// θ asked, degrees.
        theta: f64,
        /// φ asked, degrees.
        phi: f64,
        /// The range covered.
        range: TiltRange,
    },
    /// Exact evaluation was asked to build a table.
    #[error("exact evaluation needs no table")]
    ExactNeedsNoTable,
    /// A table kind that does not cover compound vessels.
    #[error(
        "a compound vessel's tables are the hull table's, per part: {method} does not cover it (use hull-lut or exact)"
    )]
    CompoundNeedsHullLut {
        /// The kind asked for.
        method: &'static str,
    },
    /// Per-part tables asked of a convex vessel (it has one part: its hull table covers it).
    #[error("vessel {name} is convex: per-part tables are for compound vessels (use its hull table)")]
    NotCompound {
        /// The vessel's name.
        name: String,
    },
    /// A table of one of a session's vessels.
    #[error("vessel {id}: {source}")]
    Vessel {
        /// The vessel's id.
        id: String,
        /// What went wrong.
        source: Box<TableError>,
    },
}

/// The last node `a` in `lo..hi` with `sum(a) ≤ v`, for a non-decreasing `sum` with
/// `sum(lo) ≤ v < sum(hi)`: the binary search both tables' h runs over their blended nodes.
fn last_node_at_most(lo: i32, hi: i32, v: f64, sum: impl Fn(i32) -> f64) -> i32 {
    let (mut a, mut b) = (lo, hi);
    while b - a > 1 {
        let m = (a + b) / 2;
        if sum(m) <= v {
            a = m;
        } else {
            b = m;
        }
    }
    a
}

/// A table's node values as a dense (θ, φ, H) array, with what each index means.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    /// Sizes along θ, φ and H.
    pub shape: [usize; 3],
    /// Values (cc), row-major: θ, then φ, then H.
    pub values: Vec<f32>,
    /// θ and φ of index 0 (degrees) and their steps (degrees).
    pub tilt0: [f64; 2],
    /// Δθ, Δφ, degrees.
    pub tilt_step: [f64; 2],
    /// H of index 0 and the H step, cm relative to C.
    pub height: [f64; 2],
}

impl Dense {
    /// The columns of `grid` as one dense array over the H nodes any of them holds: column `c`
    /// holds `bands[c] = (first node, count)`, and `at(c, k)` reads its value at node `k` (also
    /// outside its band). Node k sits at H = `origin + k·step` (cm).
    fn gather(
        grid: &grid::TiltGrid,
        bands: &[(i32, usize)],
        at: impl Fn(usize, i32) -> f32,
        origin: f64,
        step: f64,
    ) -> Dense {
        let lo = bands.iter().map(|b| b.0).min().unwrap_or(0);
        let hi = bands.iter().map(|b| b.0 + b.1 as i32).max().unwrap_or(1);
        let nk = (hi - lo).max(1) as usize;
        let mut values = Vec::with_capacity(bands.len() * nk);
        for c in 0..bands.len() {
            values.extend((lo..lo + nk as i32).map(|k| at(c, k)));
        }
        Dense {
            shape: [grid.ntheta, grid.nphi, nk],
            values,
            tilt0: [grid.theta0, grid.phi0],
            tilt_step: [grid.dtheta, grid.dphi],
            height: [origin + lo as f64 * step, step],
        }
    }
}

/// A tilt looked up in a table once, for several queries at it (a simulation view holds one per
/// vessel per frame, so its queries skip the cell search, the trigonometry and the F search).
#[derive(Clone, Copy, Debug)]
pub struct Located {
    /// The tilt.
    pub tilt: Tilt,
    /// Its cell and bilinear weights (meaningless for a table that does not locate).
    pub cell: grid::Cell,
    /// The overflow height F_y the table clamps at, cm relative to C (NaN where unused).
    pub top: f64,
    /// The table hands this tilt to exact evaluation (a stiff cell).
    pub exact: bool,
}

impl Located {
    /// A tilt with nothing precomputed: the table answers from the tilt itself.
    pub fn unlocated(tilt: Tilt) -> Located {
        Located { tilt, cell: grid::Cell { cols: [0; 4], w: [0.0; 4] }, top: f64::NAN, exact: false }
    }
}

/// What every table answers: the paper's functions at a tilt, from stored data (cc, cm).
pub trait Table: Send + Sync {
    /// A short name with the steps, e.g. `paper-lut 5°×5°×2r/100`.
    fn name(&self) -> String;
    /// v(θ, φ, H), cc.
    fn volume(&self, tilt: Tilt, height: f64) -> f64;
    /// h(θ, φ, V) from the same interpolant, cm.
    fn height(&self, tilt: Tilt, volume: f64) -> f64;
    /// dv/dH of the interpolant, cm² (0 above the overflow point).
    fn area(&self, tilt: Tilt, height: f64) -> f64;
    /// (v, dv/dH) together, for callers that need both (the uphold solver's Newton steps).
    fn volume_and_area(&self, tilt: Tilt, height: f64) -> (f64, f64) {
        (self.volume(tilt, height), self.area(tilt, height))
    }
    /// Vm(θ, φ), cc.
    fn max_volume(&self, tilt: Tilt) -> f64;
    /// Bytes held.
    fn bytes(&self) -> usize;
    /// The table's own bound on |v − v_exact|, cc, if it states one.
    fn error_bound(&self) -> Option<f64>;
    /// Whether the table covers `tilt` (a table built over a session's tilt range may not).
    fn covers(&self, _tilt: Tilt) -> bool {
        true
    }
    /// Whether the table hands `tilt` to exact evaluation (a stiff cell of the hull table).
    fn exact_at(&self, _tilt: Tilt) -> bool {
        false
    }
    /// The stored node values as one dense array for display (`None` if the kind has none).
    fn dense(&self) -> Option<Dense> {
        None
    }
    /// The fraction of tilt cells answered by exact evaluation instead (0 for a pure table).
    fn exact_fraction(&self) -> f64 {
        0.0
    }
    /// Look `tilt` up once for the `*_at` queries (by default nothing is precomputed).
    fn locate(&self, tilt: Tilt) -> Located {
        Located::unlocated(tilt)
    }
    /// v at a located tilt, cc.
    fn volume_at(&self, at: &Located, height: f64) -> f64 {
        self.volume(at.tilt, height)
    }
    /// (v, dv/dH) at a located tilt, cc and cm².
    fn volume_and_area_at(&self, at: &Located, height: f64) -> (f64, f64) {
        self.volume_and_area(at.tilt, height)
    }
    /// h at a located tilt, cm.
    fn height_at(&self, at: &Located, volume: f64) -> f64 {
        self.height(at.tilt, volume)
    }
    /// Vm at a located tilt, cc.
    fn max_volume_at(&self, at: &Located) -> f64 {
        self.max_volume(at.tilt)
    }
}

impl Table for PaperLut {
    fn name(&self) -> String {
        let s = self.spec();
        format!("paper-lut {}°×{}°×{}r/100", s.dtheta, s.dphi, s.dh)
    }
    fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        PaperLut::volume(self, tilt, height)
    }
    fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        PaperLut::height(self, tilt, volume)
    }
    fn area(&self, tilt: Tilt, height: f64) -> f64 {
        PaperLut::area(self, tilt, height)
    }
    fn max_volume(&self, tilt: Tilt) -> f64 {
        PaperLut::max_volume(self, tilt)
    }
    fn bytes(&self) -> usize {
        PaperLut::bytes(self)
    }
    fn error_bound(&self) -> Option<f64> {
        Some(PaperLut::error_bound(self))
    }
    fn dense(&self) -> Option<Dense> {
        Some(PaperLut::dense(self))
    }
    fn locate(&self, tilt: Tilt) -> Located {
        PaperLut::locate(self, tilt)
    }
    fn volume_at(&self, at: &Located, height: f64) -> f64 {
        PaperLut::volume_at(self, at, height)
    }
    fn volume_and_area_at(&self, at: &Located, height: f64) -> (f64, f64) {
        (PaperLut::volume_at(self, at, height), PaperLut::area_at(self, at, height))
    }
    fn height_at(&self, at: &Located, volume: f64) -> f64 {
        PaperLut::height_at(self, at, volume)
    }
    fn max_volume_at(&self, at: &Located) -> f64 {
        PaperLut::max_volume_at(self, at)
    }
}

impl Table for DepthLut {
    fn name(&self) -> String {
        let s = self.spec();
        format!("depth-lut {}°×{}°×{}r/100", s.dtheta, s.dphi, s.dd)
    }
    fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        DepthLut::volume(self, tilt, height)
    }
    fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        DepthLut::height(self, tilt, volume)
    }
    fn area(&self, tilt: Tilt, height: f64) -> f64 {
        let e = 1e-4 * self.spec().dd;
        (DepthLut::volume(self, tilt, height + e) - DepthLut::volume(self, tilt, height - e)) / (2.0 * e)
    }
    fn max_volume(&self, tilt: Tilt) -> f64 {
        DepthLut::max_volume(self, tilt)
    }
    fn bytes(&self) -> usize {
        DepthLut::bytes(self)
    }
    fn error_bound(&self) -> Option<f64> {
        None
    }
}

impl Table for HullLut {
    fn name(&self) -> String {
        let s = self.spec();
        match s.tolerance {
            Some(t) => format!("hull-lut {}°×{}°×{}r/100 ≤{t}cc", s.dtheta, s.dphi, s.dh),
            None => format!("hull-lut {}°×{}°×{}r/100", s.dtheta, s.dphi, s.dh),
        }
    }
    fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        HullLut::volume(self, tilt, height)
    }
    fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        HullLut::height(self, tilt, volume)
    }
    fn area(&self, tilt: Tilt, height: f64) -> f64 {
        HullLut::area(self, tilt, height)
    }
    fn volume_and_area(&self, tilt: Tilt, height: f64) -> (f64, f64) {
        HullLut::volume_and_area(self, tilt, height)
    }
    fn max_volume(&self, tilt: Tilt) -> f64 {
        HullLut::max_volume(self, tilt)
    }
    fn bytes(&self) -> usize {
        HullLut::bytes(self)
    }
    fn error_bound(&self) -> Option<f64> {
        Some(HullLut::error_bound(self))
    }
    fn covers(&self, tilt: Tilt) -> bool {
        self.cell(tilt).is_ok()
    }
    fn exact_at(&self, tilt: Tilt) -> bool {
        self.is_stiff_at(tilt)
    }
    fn dense(&self) -> Option<Dense> {
        Some(HullLut::dense(self))
    }
    fn locate(&self, tilt: Tilt) -> Located {
        HullLut::locate(self, tilt)
    }
    fn volume_at(&self, at: &Located, height: f64) -> f64 {
        HullLut::volume_and_area_at(self, at, height).0
    }
    fn volume_and_area_at(&self, at: &Located, height: f64) -> (f64, f64) {
        HullLut::volume_and_area_at(self, at, height)
    }
    fn height_at(&self, at: &Located, volume: f64) -> f64 {
        HullLut::height_at(self, at, volume)
    }
    fn max_volume_at(&self, at: &Located) -> f64 {
        HullLut::max_volume_at(self, at)
    }
    fn exact_fraction(&self) -> f64 {
        let (cells, stiff) = self.stiff_cells();
        stiff as f64 / cells.max(1) as f64
    }
}
