//! `decant report accuracy VESSEL...`: error against run time for each way of evaluating v and h.

use std::path::PathBuf;

use crate::bench::{self, Effort, TableSpec};
use crate::error::Error;
use crate::tables::{DepthLutSpec, HullLutSpec, PaperLutSpec};
use crate::vessel::file;

/// Options of `decant report`.
#[derive(Debug, clap::Subcommand)]
pub enum ReportCommand {
    /// Tables of several resolutions against exact: build time, memory, ns per query, errors.
    Accuracy {
        /// Vessel files.
        #[arg(required = true)]
        vessels: Vec<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Also the paper's full 1° × 1° × r/100 grid (slow to build for fine meshes).
        #[arg(long)]
        full: bool,
        /// Fewer samples and batches (a smoke test, not a measurement).
        #[arg(long)]
        quick: bool,
    },
}

/// Run the command.
pub fn run(cmd: &ReportCommand) -> Result<i32, Error> {
    let ReportCommand::Accuracy { vessels, json, full, quick } = cmd;
    let mut specs = vec![
        TableSpec::Paper(PaperLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0 }),
        TableSpec::Paper(PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }),
        TableSpec::Depth(DepthLutSpec { dtheta: 5.0, dphi: 5.0, dd: 2.0 }),
        TableSpec::Depth(DepthLutSpec { dtheta: 2.5, dphi: 2.5, dd: 1.0 }),
        TableSpec::Hull(HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: Some(0.1) }),
        TableSpec::Hull(HullLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0, tolerance: Some(0.1) }),
    ];
    if *full {
        specs.push(TableSpec::Paper(PaperLutSpec::PAPER));
    }
    let effort = if *quick { Effort { batches: 3, calls: 300 } } else { Effort { batches: 15, calls: 2000 } };
    let mut rows = Vec::new();
    for path in vessels {
        let v = file::load(path)?.vessel;
        eprintln!("measuring {} ...", v.name);
        rows.extend(bench::accuracy(&v, &specs, effort));
    }
    if *json {
        println!("{}", serde_json::json!({ "samples": effort.calls, "rows": rows }));
        return Ok(0);
    }
    println!(
        "Error against exact over {} fixed-seed (tilt, level) and (tilt, volume) samples, all tilts; ns are medians\n",
        effort.calls
    );
    println!(
        "| vessel | method | build ms | memory | v ns | h ns | worst ΔV cc | mean ΔV cc | worst ΔV / volume | worst ΔH cm | stated bound cc | exact cells |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} | {} | {:.0} | {:.0} | {:.3e} | {:.3e} | {:.2e} | {:.3e} | {} | {:.1}% |",
            r.vessel,
            r.method,
            r.build_ms,
            human_bytes(r.bytes),
            r.v_ns,
            r.h_ns,
            r.worst_dv,
            r.mean_dv,
            r.worst_dv_relative,
            r.worst_dh,
            if r.stated_bound.is_nan() { "—".to_string() } else { format!("{:.3e}", r.stated_bound) },
            100.0 * r.exact_cells
        );
    }
    Ok(0)
}

fn human_bytes(b: usize) -> String {
    match b {
        0 => "—".into(),
        b if b < 1 << 20 => format!("{:.0} KiB", b as f64 / 1024.0),
        b => format!("{:.1} MiB", b as f64 / (1 << 20) as f64),
    }
}
