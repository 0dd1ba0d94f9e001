//! Look-up tables for the vessel functions, measured against the exact geometry.
//!
//! [`paper::PaperLut`] is the paper's table: V over (θ, φ, H·100/r), trilinear, h from the same
//! interpolant so that v(h(V)) = V. The exact f64 functions stay the reference every table is
//! measured against (`decant report accuracy`).

pub mod paper;

pub use paper::{PaperLut, PaperLutSpec};
