//! Implementation of the command line, not part of the library API: `decant vessel`, `run`, `reproduce`, `report`, `bench`, `check`, `import`. `run` returns the exit code.

mod bench;
mod check;
pub mod choices;
mod diff;
pub mod import;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod run;
mod test;
mod vessel;

use std::ffi::OsString;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use choices::Method;

use crate::error::Error;

/// decant: liquid in convex vessels (Funahashi & Iwahori), stepped and logged to Rerun.
#[derive(Debug, Parser)]
#[command(name = "decant", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Inspect a vessel file, query its exact functions, or record them for the viewer.
    Vessel {
        #[command(subcommand)]
        command: VesselCommand,
    },
    /// Step a pose session through the model and print a summary.
    Run(run::RunArgs),
    /// Reports: error against run time of the vessel-function methods.
    Report {
        #[command(subcommand)]
        command: report::ReportCommand,
    },
    /// Run the session embedded in a recording again and report the first logged difference.
    Reproduce(reproduce::ReproduceArgs),
    /// Run each session that states expectations ("expect") and check them against its recording
    /// read back (or check a recording against the session it embeds): one line per check, exit 1
    /// when one fails.
    Test(test::TestArgs),
    /// Compare two recordings: every logged scalar, point-cloud size and mesh volume per entity
    /// and frame, and the sessions they embed; exit 1 when they differ.
    Diff(diff::DiffArgs),
    /// Measure speed: medians, with a baseline measured in the same run.
    Bench(bench::BenchArgs),
    /// Import real captures: pose recordings in the units and axes robots and trackers write.
    Import {
        #[command(subcommand)]
        command: import::ImportCommand,
    },
    /// Checks: the numerical stability suite.
    Check {
        #[command(subcommand)]
        command: check::CheckCommand,
    },
}

#[derive(Debug, Subcommand)]
enum VesselCommand {
    /// Print one JSON object describing the vessel (centre, radius, volumes, hull, mouth).
    Info {
        /// Vessel file (.json or .obj).
        file: PathBuf,
    },
    /// Answer JSON-line queries from stdin, one JSON line per query on stdout.
    ///
    /// A query: {"theta": deg, "phi": deg, "psi": deg (optional), "height": cm} or with "volume": cc.
    Query {
        /// Vessel file (.json or .obj).
        file: PathBuf,
        /// How to evaluate the vessel functions (`lut` is `paper-lut`).
        #[arg(long, value_enum, default_value_t = Method::Exact)]
        method: Method,
        /// Table step Δθ, degrees (with a table; default 2.5 for paper-lut, 5 for hull-lut).
        #[arg(long)]
        dtheta: Option<f64>,
        /// Table step Δφ, degrees (with a table; default 2.5 for paper-lut, 5 for hull-lut).
        #[arg(long)]
        dphi: Option<f64>,
        /// Table step ΔH, in units of r/100 (with a table; default 1 for paper-lut, 2 for hull-lut).
        #[arg(long)]
        dh: Option<f64>,
    },
    /// Record the vessel's geometry and functions for the viewer: a `tilt` timeline to scrub
    /// (the vessel, its fullest surface and F, v(H) and A(H)), and Vm and each table's error as
    /// maps over every tilt.
    Show(vessel::ShowArgs),
}

/// Parse `args` and run the command; returns the process exit code.
pub fn run<I, T>(args: I) -> Result<i32, Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return Ok(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match cli.command {
        Command::Vessel { command: VesselCommand::Info { file } } => vessel::info(&file),
        Command::Vessel { command: VesselCommand::Query { file, method, dtheta, dphi, dh } } => {
            let method = crate::tables::Method::from(method);
            let hull = method == crate::tables::Method::HullLut;
            let steps = crate::tables::Steps {
                dtheta: dtheta.unwrap_or(if hull { 5.0 } else { 2.5 }),
                dphi: dphi.unwrap_or(if hull { 5.0 } else { 2.5 }),
                dh: dh.unwrap_or(if hull { 2.0 } else { 1.0 }),
            };
            vessel::query(&file, method, steps)
        }
        Command::Vessel { command: VesselCommand::Show(args) } => vessel::show(&args),
        Command::Run(args) => run::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Test(args) => test::run(&args),
        Command::Diff(args) => diff::run(&args),
        Command::Report { command } => report::run(&command),
        Command::Bench(args) => bench::run(&args),
        Command::Check { command } => check::run(&command),
        Command::Import { command } => import::run(&command),
    }
}
