//! decant's integration tests in one binary (as parry keeps them): every test binary links the
//! Rerun SDK, and on two cores one link instead of eight is most of a warm CI run.

mod bounds;
mod capture;
mod cli;
mod closed_forms;
mod common;
mod compound;
mod expect;
mod fuzz;
mod hull;
mod inspector;
mod layers;
mod liquid_body;
mod meshes;
mod properties;
mod recording;
mod simulation;
mod stability;
mod swing;
mod tables;
mod weir;
