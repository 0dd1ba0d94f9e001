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
    /// The paper scene whose frame rate is measured.
    #[arg(long, default_value = "recordings/catch_hold_spill.json")]
    session: PathBuf,
    /// Particles in flight for the stepping benchmark.
    #[arg(long, default_value_t = 1_000_000)]
    particles: usize,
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
    let session = crate::session::file::load(&args.session)?;
    eprintln!("running {} ...", session.name);
    let reps = if args.quick { 1 } else { 5 };
    let scene = bench::session_fps(&session, reps);
    eprintln!("running {} with logging ...", session.name);
    let logged = bench::logged_fps(&session, reps)?;
    eprintln!("stepping {} particles ...", args.particles);
    let parts = bench::particles(&session, args.particles, if args.quick { 3 } else { 11 });
    if args.json {
        let ratio = rows.iter().map(|r| r.v_vs_baseline).fold(0.0, f64::max);
        let value = serde_json::json!({
            "effort": { "batches": effort.batches, "calls": effort.calls },
            "geometry": rows,
            "exact_ns_per_query": rows.iter().map(|r| r.v_ns).fold(0.0, f64::max),
            "exact_vs_baseline": ratio,
            "paper_scene": scene,
            "paper_fps_bare": logged.fps_bare,
            "paper_fps_logged": logged.fps_logged,
            "logging": logged,
            "particles": parts,
            "particle_step_vs_memcpy": parts.world_step_vs_memcpy,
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
    println!("\nPaper scene without logging (median of {reps} runs)\n");
    println!("| session | frames | peak particles | frames/s | ms/frame |\n|---|---:|---:|---:|---:|");
    println!(
        "| {} | {} | {} | {:.0} | {:.4} |",
        scene.session, scene.frames, scene.peak_particles, scene.fps, scene.ms_per_frame
    );
    println!("\nLogging to a .rrd file (medians of {reps} runs each, measured in the same call)\n");
    println!(
        "| frames/s bare | frames/s logged | logging cost (bare / logged) | bytes per frame | open ms | in per-frame calls ms | finish ms |\n|---:|---:|---:|---:|---:|---:|---:|"
    );
    println!(
        "| {:.0} | {:.0} | {:.2} | {:.0} | {:.1} | {:.1} | {:.1} |",
        logged.fps_bare,
        logged.fps_logged,
        logged.logging_cost,
        logged.bytes_per_frame,
        logged.open_ms,
        logged.frames_ms,
        logged.finish_ms
    );
    println!(
        "\nParticle stepping at {} particles (ns per particle per step, medians; baseline: copying the same arrays)\n",
        parts.particles
    );
    println!("| memcpy | move | move / memcpy | world step | world step / memcpy |\n|---:|---:|---:|---:|---:|");
    println!(
        "| {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
        parts.memcpy_ns, parts.move_ns, parts.move_vs_memcpy, parts.world_step_ns, parts.world_step_vs_memcpy
    );
    Ok(0)
}
