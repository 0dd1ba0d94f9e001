//! `decant bench`: speed figures as a markdown table (or `--json`).

use std::path::PathBuf;

use crate::bench::{self, Effort};
use crate::error::Error;
use crate::input::InputError;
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
    /// Run only the logging benchmarks (the paper scene logged, and `logging_scaling`), e.g.
    /// after a change to the recorder.
    #[arg(long)]
    logging_only: bool,
    /// Vessel files to measure.
    #[arg(long, num_args = 1.., default_values = ["vessels/hemisphere_r5.json", "vessels/cube_30.json", "vessels/cylinder_cup.json"])]
    vessels: Vec<PathBuf>,
    /// The paper scene whose frame rate is measured.
    #[arg(long, default_value = "recordings/catch_hold_spill.json")]
    session: PathBuf,
    /// Sessions whose logged runs are measured with the plan and with it off.
    #[arg(long, num_args = 1.., default_values = ["recordings/catch_hold_spill.json", "recordings/skim.json", "recordings/uphold.json", "recordings/pour_between.json", "recordings/recorded_pour.json", "recordings/stability/empty_and_full.json"])]
    plan_sessions: Vec<PathBuf>,
    /// Compound vessels measured next to their convex hulls.
    #[arg(long, num_args = 1.., default_values = ["vessels/compound/bottle.json", "vessels/compound/ice_tray.json"])]
    compound: Vec<PathBuf>,
    /// Sessions with compound vessels timed per whole frame, next to a convex pour (the last).
    #[arg(long, num_args = 1.., default_values = ["recordings/bottle_pour.json", "recordings/tray_fill.json", "recordings/bottle_dip.json", "recordings/pour_between.json"])]
    compound_sessions: Vec<PathBuf>,
    /// A pour with a weir vessel, run with its weir and with the instant spill.
    #[arg(long, default_value = "recordings/weir_pour.json")]
    weir_session: PathBuf,
    /// Cup counts of the scaling benchmark (a generated grid of tilting cups under faucets).
    #[arg(long, value_delimiter = ',', default_values_t = [10usize, 30, 100, 300, 1000])]
    scaling: Vec<usize>,
    /// Cup counts of the logging benchmark (the same grid, bare and logged, each in its own process).
    #[arg(long, value_delimiter = ',', default_values_t = [10usize, 100, 300, 1000])]
    logging_scaling: Vec<usize>,
    /// The cup of the scaling benchmark.
    #[arg(long, default_value = "vessels/cylinder_cup.json")]
    scaling_cup: PathBuf,
    /// Particles in flight for the stepping benchmark.
    #[arg(long, default_value_t = 1_000_000)]
    particles: u64,
}

/// Run the benchmarks and print them.
pub fn run(args: &BenchArgs) -> Result<i32, Error> {
    check_particles(args)?;
    if args.logging_only {
        return logging_only(args);
    }
    let m = measure(args)?;
    if args.json {
        println!("{}", json(&m));
    } else {
        print(&m);
    }
    Ok(0)
}

/// `--particles` within what decant holds.
fn check_particles(args: &BenchArgs) -> Result<(), Error> {
    // Two copies of the arrays (the stepped ones and the copy baseline) at 56 bytes a particle.
    if args.particles == 0 || args.particles as f64 > crate::session::file::MAX_PARTICLES {
        return Err(InputError::new(
            None,
            "--particles",
            format!(
                "{} particles is out of range (they would take {:.3e} bytes, twice over for the copy baseline)",
                args.particles,
                args.particles as f64 * crate::session::file::PARTICLE_BYTES
            ),
            format!("give 1..={:e} particles", crate::session::file::MAX_PARTICLES),
        )
        .into());
    }
    Ok(())
}

/// Runs of each kind per row of the logging benchmark: whole processes on two cores swing by a
/// fifth from run to run, so five (one with `--quick`).
fn logging_reps(args: &BenchArgs) -> usize {
    if args.quick { 1 } else { 5 }
}

/// `--logging-only`: the logging benchmarks alone: the paper scene logged to a file against
/// its bare run ([`bench::logged_fps`]), and the grid of cups ([`bench::logging_scaling`]).
fn logging_only(args: &BenchArgs) -> Result<i32, Error> {
    let session = crate::session::file::load(&args.session)?;
    eprintln!("running {} with logging ...", session.name);
    let logged = paper_logged(args, &session, logging_reps(args))?;
    let rows = bench::logging_scaling(&args.scaling_cup, &args.logging_scaling, logging_reps(args))?;
    if args.json {
        println!("{}", serde_json::json!({ "logged": logged, "logging_scaling": rows }));
    } else {
        print_logged(&logged, logging_reps(args));
        print_logging(&rows);
    }
    Ok(0)
}

/// The paper scene logged ([`bench::logged_fps`], in this process) and the same frames run as
/// processes ([`bench::logged_process`]), `reps` runs each.
fn paper_logged(args: &BenchArgs, session: &crate::session::Session, reps: usize) -> Result<bench::LoggedBench, Error> {
    let mut logged = bench::logged_fps(session, reps)?;
    eprintln!("running {} with logging, each run its own process ...", session.name);
    logged.process = Some(bench::logged_process(&args.session, logged.frames, reps)?);
    Ok(logged)
}

/// Every measurement of a full `decant bench`.
struct Measured {
    effort: Effort,
    reps: usize,
    rows: Vec<bench::GeometryBench>,
    tables: Vec<bench::AccuracyRow>,
    compounds: Vec<bench::CompoundBench>,
    scaling: Vec<bench::ScalingRow>,
    logging_scaling: Vec<bench::LoggingRow>,
    frames: Vec<bench::MethodFrames>,
    scene: bench::SessionBench,
    logged: bench::LoggedBench,
    savings: Vec<bench::PlanSaving>,
    parts: bench::ParticleBench,
    part_log: bench::ParticleLogBench,
    weir: bench::WeirBench,
    mesh_load: bench::MeshLoadBench,
}

/// Run every benchmark, saying on stderr what runs.
fn measure(args: &BenchArgs) -> Result<Measured, Error> {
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
    let specs = [
        bench::TableSpec::Paper(crate::tables::PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }),
        bench::TableSpec::Hull(crate::tables::HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: None }),
        bench::TableSpec::Hull(crate::tables::HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: Some(0.1) }),
    ];
    let mut tables = Vec::new();
    for path in &args.vessels {
        let vessel = file::load(path)?.vessel;
        eprintln!("building and timing tables of {} ...", vessel.name);
        tables.extend(bench::accuracy(&vessel, &specs, effort));
    }
    let mut compounds = Vec::new();
    for path in &args.compound {
        let Some(c) = crate::vessel::file::load_compound(path)? else {
            return Err(InputError::new(
                Some(path),
                "--compound",
                "is not a compound vessel",
                "give a vessel file with `parts` or a `lathe`",
            )
            .into());
        };
        compounds.push(bench::compound(&c.name, &c.vessel, c.centred(), effort));
    }
    let reps = if args.quick { 1 } else { 5 };
    let ns: Vec<usize> =
        if args.quick { args.scaling.iter().copied().filter(|&n| n <= 30).collect() } else { args.scaling.clone() };
    let scaling = bench::scaling(&args.scaling_cup, &ns, if args.quick { 1 } else { 3 })?;
    let logging_ns: Vec<usize> = if args.quick {
        args.logging_scaling.iter().copied().filter(|&n| n <= 100).collect()
    } else {
        args.logging_scaling.clone()
    };
    let logging_scaling = bench::logging_scaling(&args.scaling_cup, &logging_ns, logging_reps(args))?;
    let mut frames = Vec::new();
    for p in &args.compound_sessions {
        let s = crate::session::file::load(p)?;
        eprintln!("running {} ...", s.name);
        frames.push(bench::method_frames(&s, reps)?);
    }
    let session = crate::session::file::load(&args.session)?;
    eprintln!("running {} ...", session.name);
    let scene = bench::session_fps(&session, reps)?;
    eprintln!("running {} with logging ...", session.name);
    let logged = paper_logged(args, &session, reps)?;
    let mut savings = Vec::new();
    for p in &args.plan_sessions {
        let s = crate::session::file::load(p)?;
        eprintln!("running {} with its plan and without ...", s.name);
        savings.push(bench::plan_saving(&s, reps)?);
    }
    eprintln!("stepping {} particles ...", args.particles);
    let parts = bench::particles(&session, args.particles as usize, if args.quick { 3 } else { 11 })?;
    eprintln!("logging {} particles ...", args.particles);
    let part_log = bench::particle_logging(&session, args.particles as usize, if args.quick { 2 } else { 5 })?;
    let weir_session = crate::session::file::load(&args.weir_session)?;
    eprintln!("running {} with its weir and with the instant spill ...", weir_session.name);
    let weir = bench::weir_frames(&weir_session, if args.quick { 1 } else { 5 })?;
    eprintln!("loading a mesh vessel of 100 000 triangles ...");
    let mesh_load = bench::mesh_loading(100_000, if args.quick { 1 } else { 5 })?;
    Ok(Measured {
        effort,
        reps,
        rows,
        tables,
        compounds,
        scaling,
        logging_scaling,
        frames,
        scene,
        logged,
        savings,
        parts,
        part_log,
        weir,
        mesh_load,
    })
}

/// The measurements as one JSON object.
fn json(m: &Measured) -> serde_json::Value {
    // The simulation's query: v through a view set up once per tilt; worst over the vessels.
    let worst_view = |pick: &dyn Fn(&str) -> bool| {
        m.tables.iter().filter(|r| pick(&r.method)).map(|r| r.v_ns_view).fold(0.0, f64::max)
    };
    let ratio = m.rows.iter().map(|r| r.v_vs_baseline).fold(0.0, f64::max);
    serde_json::json!({
        "effort": { "batches": m.effort.batches, "calls": m.effort.calls },
        "geometry": m.rows,
        "tables": m.tables,
        // The pure hull table (no tolerance: only level-mouth cells answer exactly).
        "table_ns_per_query": worst_view(&|name| name.starts_with("hull-lut") && !name.contains('≤')),
        "particle_table_ns_per_query": worst_view(&|name| name.starts_with("hull-lut") && name.contains('≤')),
        "paper_table_ns_per_query": worst_view(&|name| name.starts_with("paper-lut")),
        "exact_ns_per_query": worst_view(&|name| name == "exact"),
        "exact_vs_baseline": ratio,
        "paper_scene": m.scene,
        "paper_fps_bare": m.logged.fps_bare,
        "paper_fps_logged": m.logged.fps_logged,
        "logging": m.logged,
        "particles": m.parts,
        "particle_step_vs_memcpy": m.parts.world_step_vs_memcpy,
        "particle_logging": m.part_log,
        "plan": m.savings,
        "compound": m.compounds,
        "compound_frames": m.frames,
        "scaling": m.scaling,
        "logging_scaling": m.logging_scaling,
        "mesh_load": m.mesh_load,
        "weir": m.weir,
    })
}

/// The measurements as markdown tables, section by section.
fn print(m: &Measured) {
    print_geometry(m);
    print_tables(m);
    print_scene(m);
    print_plan(m);
    print_particles(m);
    print_compounds(m);
    print_scaling(m);
    print_weir_and_mesh(m);
    print_compound_frames(m);
}

/// The exact vessel functions against their baseline.
fn print_geometry(m: &Measured) {
    let Measured { effort, rows, .. } = m;
    println!(
        "Exact vessel functions (median of {} batches × {} calls; baseline: one unclipped pass over the same triangles)\n",
        effort.batches, effort.calls
    );
    println!(
        "| vessel | triangles | faces | v ns (new tilt) | v ns (same tilt) | baseline ns | v / baseline | h ns (warm) | v evals per h (warm) | v evals per h (cold) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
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
}

/// The tables next to exact.
fn print_tables(m: &Measured) {
    let Measured { effort, tables, .. } = m;
    println!(
        "\nTables next to exact (median ns per query; new tilt: the tilt's set-up included; view: set up once per tilt, \
         as a simulation frame asks; ΔV: worst over {} fixed-seed samples)\n",
        effort.calls
    );
    println!(
        "| vessel | method | memory | build ms | v ns (new tilt) | h ns (new tilt) | v ns (view) | h ns (view) | v view / exact view | worst ΔV cc |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in tables {
        let exact =
            tables.iter().find(|e| e.vessel == r.vessel && e.method == "exact").map_or(f64::NAN, |e| e.v_ns_view);
        println!(
            "| {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} | {:.3e} |",
            r.vessel,
            r.method,
            super::report::human_bytes(r.bytes),
            r.build_ms,
            r.v_ns,
            r.h_ns,
            r.v_ns_view,
            r.h_ns_view,
            r.v_ns_view / exact,
            r.worst_dv
        );
    }
}

/// The paper scene bare, logged, and with the liquid drawn as a solid.
fn print_scene(m: &Measured) {
    let Measured { reps, scene, logged, .. } = m;
    println!("\nPaper scene without logging (median of {reps} runs)\n");
    println!("| session | frames | peak particles | frames/s | ms/frame |\n|---|---:|---:|---:|---:|");
    println!(
        "| {} | {} | {} | {:.0} | {:.4} |",
        scene.session, scene.frames, scene.peak_particles, scene.fps, scene.ms_per_frame
    );
    print_logged(logged, *reps);
}

/// The paper scene logged to a file ([`bench::LoggedBench`], medians of `reps` runs).
fn print_logged(logged: &bench::LoggedBench, reps: usize) {
    if let Some(p) = &logged.process {
        println!(
            "\nLogging to a .rrd file, the scene stepped {} frames by `decant run` in its own process, bare (--no-log) and saving the file, alternating (medians of {reps}; aim: at most 1.5×)\n",
            p.frames
        );
        println!("| s bare | s logged | logged / bare |\n|---:|---:|---:|");
        println!("| {:.3} | {:.3} | {:.2} |", p.bare_s, p.logged_s, p.ratio);
    }
    println!(
        "\nThe same inside one process: the stepping and the recording alone (medians of {reps} runs each, measured in the same call; opening and finishing a file are a fixed {:.0} ms or so beside a bare run of {:.0} ms)\n",
        logged.open_ms + logged.finish_ms,
        logged.frames as f64 / logged.fps_bare * 1e3
    );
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
        "\nThe liquid drawn as a solid (world/vessels/{{id}}/liquid), the same logged run with it and without (aim: at most 1.2×)\n"
    );
    println!(
        "| frames/s logged without | cost (with / without) | µs per frame | bytes per frame |\n|---:|---:|---:|---:|"
    );
    println!(
        "| {:.0} | {:.2} | {:.1} | {:.0} |",
        logged.fps_logged_without_body,
        logged.liquid_body_cost,
        logged.liquid_body_us_per_frame,
        logged.liquid_body_bytes_per_frame
    );
}

/// What the plan saves.
fn print_plan(m: &Measured) {
    let Measured { reps, savings, .. } = m;
    println!(
        "\nWhat the plan saves: each session logged to a file with its plan and with it off (--no-plan), medians of {reps} runs\n"
    );
    println!(
        "| session | plan ms | ms with plan | ms, everything on | time saved | .rrd with plan | .rrd, everything on | size saved |\n|---|---:|---:|---:|---:|---:|---:|---:|"
    );
    for p in savings {
        println!(
            "| {} | {:.2} | {:.1} | {:.1} | {:.0}% | {} | {} | {:.1}% |",
            p.session,
            p.plan_ms,
            p.ms_planned,
            p.ms_everything,
            100.0 * (1.0 - p.ms_planned / p.ms_everything),
            p.bytes_planned,
            p.bytes_everything,
            100.0 * (1.0 - p.bytes_planned as f64 / p.bytes_everything.max(1) as f64)
        );
    }
}

/// Stepping and logging many particles.
fn print_particles(m: &Measured) {
    let Measured { parts, part_log, .. } = m;
    println!(
        "\nParticle stepping at {} particles (ns per particle per step, medians; baseline: copying the same arrays)\n",
        parts.particles
    );
    println!("| memcpy | move | move / memcpy | world step | world step / memcpy |\n|---:|---:|---:|---:|---:|");
    println!(
        "| {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
        parts.memcpy_ns, parts.move_ns, parts.move_vs_memcpy, parts.world_step_ns, parts.world_step_vs_memcpy
    );
    println!(
        "\nLogging {} particles to a file, {} frames (medians; the budget draws every k-th particle, the true count is still logged)\n",
        part_log.particles, part_log.frames
    );
    println!("| drawn per frame | ms per frame | bytes per frame |\n|---|---:|---:|");
    println!(
        "| budget {} | {:.1} | {:.0} |\n| all {} | {:.1} | {:.0} |",
        part_log.budget,
        part_log.ms_per_frame_budget,
        part_log.bytes_per_frame_budget,
        part_log.particles,
        part_log.ms_per_frame_all,
        part_log.bytes_per_frame_all
    );
}

/// Compound vessels next to their convex hulls.
fn print_compounds(m: &Measured) {
    let Measured { compounds, .. } = m;
    println!(
        "\nCompound vessels next to the convex hull of their points (exact v at a new tilt, medians; settle: where a volume poured in comes to rest; turn: what a frame of a turning vessel adds, re-settling its bodies and Vm)\n"
    );
    println!(
        "| vessel | parts | triangles | hull triangles | fill v ns | parts alone ns | fill / parts | hull v ns | fill / hull | settle µs | turn µs | turn in part v's |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for c in compounds {
        println!(
            "| {} | {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.0} | {:.2} | {:.1} | {:.1} | {:.0} |",
            c.vessel,
            c.parts,
            c.triangles,
            c.convex_triangles,
            c.fill_ns,
            c.parts_ns,
            c.fill_vs_parts,
            c.convex_ns,
            c.fill_vs_convex,
            c.settle_us,
            c.turn_us,
            c.turn_in_parts
        );
    }
}

/// The scaling and logging-scaling grids.
fn print_scaling(m: &Measured) {
    let Measured { scaling, logging_scaling, .. } = m;
    println!(
        "\nScaling: a grid of n cups, each tilting under its own faucet (192 frames, bare, medians); without the broad phase up to 100 cups; every cup with its own copy of the shape at the largest n\n"
    );
    println!(
        "| cups | ms per frame | without broad phase | own shapes | most airborne | ms per cup | per cup / at the smallest n |\n|---:|---:|---:|---:|---:|---:|---:|"
    );
    let opt = |m: Option<f64>| m.map_or("—".to_string(), |m| format!("{m:.3}"));
    for r in scaling {
        println!(
            "| {} | {:.3} | {} | {} | {} | {:.4} | {:.2} |",
            r.cups,
            r.ms_per_frame,
            opt(r.ms_per_frame_without_broad_phase),
            opt(r.ms_per_frame_own_shapes),
            r.airborne,
            r.ms_per_cup,
            r.vs_smallest
        );
    }
    println!(
        "\nLogging scaling: the grid above run by `decant run` in its own process, bare and logged to a file (particles within 1 000 a frame), medians; aims: logged within 2× bare, at most 300 bytes per vessel-frame at 300 cups, at most 300 MB at 1 000 cups\n"
    );
    print_logging(logging_scaling);
}

/// The weir outflow and a mesh vessel's load.
fn print_weir_and_mesh(m: &Measured) {
    let Measured { weir, mesh_load, .. } = m;
    println!(
        "\nThe weir outflow ({}, the {} frames where a vessel spills with it and with the instant spill; fastest of the runs, median over the frames): step {:.3} ms against {:.3} ms instant ({:.2}×), spill stage {:.1} µs against {:.1} µs",
        weir.session,
        weir.frames,
        weir.weir_step_ms,
        weir.instant_step_ms,
        weir.step_ratio,
        weir.weir_spill_us,
        weir.instant_spill_us
    );
    println!(
        "\nLoading a mesh vessel: a walled cup as an OBJ in metres, z up, cut below its rim (medians; aim: under 1 s)\n"
    );
    println!("| triangles | read ms | whole load ms | cavity cc |\n|---:|---:|---:|---:|");
    println!(
        "| {} | {:.1} | {:.1} | {:.3} |",
        mesh_load.triangles, mesh_load.read_ms, mesh_load.load_ms, mesh_load.volume
    );
}

/// Whole frames with compound vessels, and their per-part tables.
fn print_compound_frames(m: &Measured) {
    let Measured { reps, compounds, frames, .. } = m;
    println!("\nWhole frames of sessions with compound vessels, next to a convex pour (bare, medians of {reps})\n");
    println!(
        "| session | frames | ms per frame (chosen) | exact | hull-lut (per part) | most particles |\n|---|---:|---:|---:|---:|---:|"
    );
    for f in frames {
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.4} | {} |",
            f.session, f.frames, f.ms_per_frame, f.ms_per_frame_exact, f.ms_per_frame_hull_lut, f.peak_particles
        );
    }
    println!(
        "\nCompound vessels' per-part tables ({0}° × {0}° × r/100, ≤ 0.1 cc) at the same samples (stiff cells answered exactly)\n",
        compounds.first().map_or(1.0, |c| c.tables.step_deg)
    );
    println!(
        "| vessel | build ms | KiB | stated bound cc | exact cells | answered | all parts v ns (exact) | fill v ns | level ns (exact) | turn µs | turn speed-up |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for c in compounds {
        let t = &c.tables;
        println!(
            "| {} | {:.0} | {:.0} | {:.2e} | {:.1}% | {:.0}% | {:.0} ({:.0}) | {:.0} | {:.0} ({:.0}) | {:.1} | {:.2} |",
            c.vessel,
            t.build_ms,
            t.bytes as f64 / 1024.0,
            t.stated_bound,
            100.0 * t.exact_cells,
            100.0 * t.answered,
            t.parts_ns,
            c.parts_ns,
            t.fill_ns,
            t.level_ns,
            t.level_exact_ns,
            t.turn_us,
            t.turn_speedup
        );
    }
}

/// The logging benchmark's table.
fn print_logging(rows: &[bench::LoggingRow]) {
    println!(
        "| cups | bare ms/frame | logged ms/frame | logged / bare | bytes per vessel-frame | peak MB (bare) | without the footer: logged / bare, bytes, peak MB |\n|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in rows {
        println!(
            "| {} | {:.3} | {:.3} | {:.2} | {:.0} | {:.0} ({:.0}) | {:.2}, {:.0}, {:.0} |",
            r.cups,
            r.bare_ms_per_frame,
            r.logged_ms_per_frame,
            r.ratio,
            r.bytes_per_vessel_frame,
            r.peak_mb,
            r.bare_peak_mb,
            r.no_footer_ratio,
            r.no_footer_bytes_per_vessel_frame,
            r.no_footer_peak_mb
        );
    }
}
