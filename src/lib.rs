//! decant: the liquid-in-vessel model of Funahashi & Iwahori, stepped and logged to Rerun.
//!
//! Units throughout: centimetres, cubic centimetres (cc), seconds; angles in radians inside,
//! degrees in files and on the command line. World coordinates are y-up.

// `!(x > 0.0)` is used on purpose: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod cli;
pub mod error;
pub mod interaction;
pub mod liquid;
pub mod logging;
pub mod plan;
pub mod pose;
pub mod rng;
pub mod session;
pub mod simulation;
pub mod stability;
pub mod tables;
pub mod vessel;

pub use error::{Error, InputError};
pub use pose::Tilt;
pub use vessel::Vessel;
