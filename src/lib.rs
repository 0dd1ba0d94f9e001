//! decant: the liquid-in-vessel model of Funahashi & Iwahori, stepped and logged to Rerun.
//!
//! Units throughout: centimetres, cubic centimetres (cc), seconds; angles in radians inside,
//! degrees in files and on the command line. World coordinates are y-up.
//!
//! The layers, each depending only on those above it: [`vessel`] (exact geometry), [`tables`]
//! (look-up tables measured against it), [`session`] (scene and pose stream), [`interaction`]
//! (catch, uphold, flow-in), [`simulation`] (the step and the one stepping loop with its
//! observers), [`plan`] (what a run needs and logs), [`logging`] (the one module that talks to
//! Rerun), [`run`] (a run set up and stepped, as every command makes one).

#![deny(missing_docs)]
// `!(x > 0.0)` is used on purpose: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[doc(hidden)]
pub mod bench;
pub mod capture;
#[doc(hidden)]
pub mod cli;
pub mod error;
pub mod interaction;
pub mod liquid;
pub mod logging;
pub mod plan;
pub mod pose;
pub mod rng;
pub mod run;
pub mod session;
pub mod simulation;
pub mod stability;
pub mod surface;
pub mod swing;
pub mod tables;
pub mod vessel;

pub use error::{Error, InputError};
pub use pose::Tilt;
pub use run::{Prepared, Record, Setup, prepare};
pub use simulation::{Observer, World};
pub use tables::Method;
pub use vessel::Vessel;
