//! decant: the liquid-in-vessel model of Funahashi & Iwahori, stepped and logged to Rerun.
//!
//! Units throughout: centimetres, cubic centimetres (cc), seconds; angles in radians inside,
//! degrees in files and on the command line. World coordinates are y-up.
//!
//! # Layers
//!
//! Each module uses only the modules listed before it (`tests/suite/layers.rs` reads this list
//! and checks every `crate::` and `super::` path in `src/` against it, with no exceptions):
//!
//! 1. [`input`]: bad input, as every layer reports it (exit code 2)
//! 2. [`rng`]: the seeded random numbers tests and generated inputs use
//! 3. [`tilt`]: the paper's orientation conventions, tilt (θ, φ) and heading ψ
//! 4. [`pose`]: a vessel's pose and the stream of poses that drives it
//! 5. [`vessel`]: a vessel's exact geometry, convex or compound, and its functions V(h), h(V)
//! 6. [`tables`]: look-up tables over tilt and height, measured against the exact geometry
//! 7. [`particles`]: liquid in free fall
//! 8. [`swing`]: a surface that swings with the hand (effective gravity, the pendulum)
//! 9. [`interaction`]: catch, spill (instant or over a weir), uphold, flow-in between vessels
//! 10. [`session`]: a scene and its pose streams, as a session file gives them
//! 11. [`simulation`]: the world, its step, and the one stepping loop with its observers
//! 12. [`surface`]: the free surfaces and liquid solids drawn from the world
//! 13. [`plan`]: what a run needs (vessel functions, tables, streams) and what it leaves out
//! 14. [`capture`]: real pose captures turned into sessions
//! 15. [`logging`]: the one module that talks to Rerun, recordings written and read back
//! 16. [`error`]: every layer's errors, converted into the one a command reports
//! 17. [`run`]: a run set up and stepped, as every command makes one
//! 18. [`stability`]: the numerical-stability suite
//! 19. [`bench`]: the benchmarks behind `decant bench`
//! 20. [`cli`]: the command line, which maps its choices onto the model's types

#![deny(missing_docs)]
// `!(x > 0.0)` is used on purpose: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[doc(hidden)]
pub mod bench;
pub mod capture;
#[doc(hidden)]
pub mod cli;
pub mod error;
pub mod input;
pub mod interaction;
pub mod logging;
pub mod particles;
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
pub mod tilt;
pub mod vessel;

pub use error::Error;
pub use input::InputError;
pub use run::{Prepared, Record, Setup, prepare};
pub use simulation::{Observer, World};
pub use tables::Method;
pub use tilt::Tilt;
pub use vessel::Vessel;
