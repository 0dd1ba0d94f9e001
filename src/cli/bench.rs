//! `decant bench`: speed figures as a markdown table (or `--json`).

use std::path::PathBuf;

use crate::bench::{self, Effort};
use crate::error::{Error, InputError};
use crate::vessel::file;

/// Options of `decant bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Fewer, shorter batches (a smoke test, not a measurement).
    #[arg(long)]
    quick: bool,
    /// Vessel files to measure.
    #[arg(long, num_args = 1.., default_values = ["vessels/hemisphere_r5.json", "vessels/cube_30.json", "vessels/cylinder_cup.json"])]
    vessels: Vec<PathBuf>,
}

/// Run the benchmarks and print them.
pub fn run(args: &BenchArgs) -> Result<i32, Error> {
    let effort = if args.quick { Effort::QUICK } else { Effort::FULL };
    let mut rows = Vec::new();
    for path in &args.vessels {
        let loaded = file::load(path).map_err(|e| {
            if e.location.is_empty() && e.problem.starts_with("cannot read") {
                InputError { fix: "run from the repository root, or pass --vessels FILE...".into(), ..e }
            } else {
                e
            }
        })?;
        eprintln!("measuring {} ...", loaded.vessel.name);
        rows.push(bench::geometry(&loaded.vessel, effort));
    }
    if args.json {
        let ratio = rows.iter().map(|r| r.v_vs_baseline).fold(0.0, f64::max);
        let value = serde_json::json!({
            "effort": { "batches": effort.batches, "calls": effort.calls },
            "geometry": rows,
            "exact_ns_per_query": rows.iter().map(|r| r.v_ns).fold(0.0, f64::max),
            "exact_vs_baseline": ratio,
        });
        println!("{value}");
        return Ok(0);
    }
    println!(
        "Exact vessel functions (median of {} batches × {} calls; baseline: one unclipped pass over the same triangles)\n",
        effort.batches, effort.calls
    );
    println!(
        "| vessel | triangles | faces | v ns (new tilt) | v ns (same tilt) | baseline ns | v / baseline | h ns (warm) | v evals per h (warm) | v evals per h (cold) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.2} | {:.0} | {:.2} | {:.2} |",
            r.vessel,
            r.triangles,
            r.faces,
            r.v_ns,
            r.v_same_tilt_ns,
            r.baseline_ns,
            r.v_vs_baseline,
            r.h_warm_ns,
            r.h_warm_evaluations,
            r.h_cold_evaluations
        );
    }
    Ok(0)
}
