//! Look-up tables for the vessel functions, measured against the exact geometry.
//!
//! [`paper::PaperLut`] is the paper's table: V over (θ, φ, H·100/r), trilinear, h from the same
//! interpolant so that v(h(V)) = V. The exact f64 functions stay the reference every table is
//! measured against (`decant report accuracy`).

pub mod grid;
pub mod paper;

pub use paper::{PaperLut, PaperLutSpec};
pub mod depth;

pub use depth::{DepthLut, DepthLutSpec};

use crate::pose::Tilt;

/// What every table answers: the paper's functions at a tilt, from stored data (cc, cm).
pub trait Table: Send + Sync {
    /// A short name with the steps, e.g. `paper-lut 5°×5°×2r/100`.
    fn name(&self) -> String;
    /// v(θ, φ, H), cc.
    fn volume(&self, tilt: Tilt, height: f64) -> f64;
    /// h(θ, φ, V) from the same interpolant, cm.
    fn height(&self, tilt: Tilt, volume: f64) -> f64;
    /// Vm(θ, φ), cc.
    fn max_volume(&self, tilt: Tilt) -> f64;
    /// Bytes held.
    fn bytes(&self) -> usize;
    /// The table's own bound on |v − v_exact|, cc, if it states one.
    fn error_bound(&self) -> Option<f64>;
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
    fn max_volume(&self, tilt: Tilt) -> f64 {
        PaperLut::max_volume(self, tilt)
    }
    fn bytes(&self) -> usize {
        PaperLut::bytes(self)
    }
    fn error_bound(&self) -> Option<f64> {
        Some(PaperLut::error_bound(self))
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
