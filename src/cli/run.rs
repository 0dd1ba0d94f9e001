//! `decant run SESSION`: step a session and print a summary (human, or `--json`).

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde_json::json;

use crate::error::{Error, InputError};
use crate::interaction::uphold;
use crate::logging::{self, Level, Recorder, Sink};
use crate::session::bundle::Bundle;
use crate::session::{self, Session};
use crate::simulation::{Options, StageTimes, World};
use crate::tables::plan::{self, VesselFunctions};
use crate::tables::{Method, Steps};

/// Options of `decant run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Session file (see recordings/).
    session: PathBuf,
    /// Step this many frames instead of the session's own count.
    #[arg(long)]
    frames: Option<u64>,
    /// Uphold solver: bracketed Newton (default) or the paper's fixed-point iteration (Eq. 18).
    #[arg(long, value_enum, default_value_t = UpholdArg::Newton)]
    uphold: UpholdArg,
    /// How the vessel functions are evaluated (default: per vessel, whichever the cost model says
    /// is cheaper over the whole run without erring by more than a particle; the summary says why).
    #[arg(long, value_enum, value_name = "METHOD")]
    vessel_functions: Option<Method>,
    /// Table step Δθ, degrees (divides 180; with --dphi and --dh; default: the finest of 0.5°,
    /// 1°, 2.5°, 5° keeping the table within 20 000 tilt cells over the session's tilts).
    #[arg(long, requires_all = ["dphi", "dh"])]
    dtheta: Option<f64>,
    /// Table step Δφ, degrees (divides 360).
    #[arg(long, requires_all = ["dtheta", "dh"])]
    dphi: Option<f64>,
    /// Table step ΔH, r/100 (divides 200).
    #[arg(long, requires_all = ["dtheta", "dphi"])]
    dh: Option<f64>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Save the recording to this .rrd file (default: out/<session name>.rrd beside the session).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["spawn", "connect", "no_log"])]
    save: Option<PathBuf>,
    /// Stream to a Rerun viewer started from PATH (falls back to saving the file if there is none).
    #[arg(long, conflicts_with_all = ["connect", "no_log"])]
    spawn: bool,
    /// Stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy.
    #[arg(long, value_name = "URL", conflicts_with = "no_log")]
    connect: Option<String>,
    /// Most particles drawn in world/particles per frame; beyond it every k-th is drawn and the
    /// event log says so (the true count is always plots/particles/airborne)
    #[arg(long, value_name = "N", default_value_t = logging::PARTICLE_BUDGET as u64, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    particle_budget: u64,
    /// Do not record at all.
    #[arg(long)]
    no_log: bool,
    /// Print the run's plan (tables and tilt ranges, dippable vessels, interfering pairs,
    /// particles, streams, and what it leaves out) and stop without running.
    #[arg(long)]
    plan: bool,
    /// Turn the plan off: test every pair and log every stream (to measure what the plan saves).
    #[arg(long)]
    no_plan: bool,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_interrupt(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Ctrl-C stops the run at the next frame boundary, so the recording is finalized.
fn catch_interrupts() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_interrupt as *const () as libc::sighandler_t);
    }
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum UpholdArg {
    Newton,
    FixedPoint,
}

/// What a whole run measured (plain data; the CLI prints it).
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Frames stepped.
    pub frames: u64,
    /// Worst |conservation error| over all frames, cc.
    pub worst_conservation_error: f64,
    /// Frames on which an uphold solve ran.
    pub uphold_frames: u64,
    /// Most iterations of one uphold solve.
    pub uphold_iterations_max: usize,
    /// Total uphold iterations.
    pub uphold_iterations_total: u64,
    /// Events, as text lines with their frame.
    pub events: Vec<(u64, String)>,
    /// Summed stage times, s.
    pub stages: StageTimes,
    /// Wall time of the stepping, s.
    pub seconds: f64,
    /// Stopped early by Ctrl-C.
    pub interrupted: bool,
}

/// Step `world` for `frames` frames, logging each to `recorder` if given, with a progress bar on
/// a terminal for long runs. Stops early (and says so) on Ctrl-C.
pub fn step_all(world: &mut World, frames: u64, mut recorder: Option<&mut Recorder>) -> Result<RunSummary, Error> {
    let progress = (frames >= 2000 && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(frames);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {pos}/{len} frames {wide_bar} {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let mut sum = RunSummary {
        frames,
        worst_conservation_error: world.conservation_error().abs(),
        uphold_frames: 0,
        uphold_iterations_max: 0,
        uphold_iterations_total: 0,
        events: Vec::new(),
        stages: StageTimes::default(),
        seconds: 0.0,
        interrupted: false,
    };
    // Tests inject a failure here to check that a failed run keeps its recording.
    let fail_at: Option<u64> = std::env::var("DECANT_TEST_FAIL_AT_FRAME").ok().and_then(|v| v.parse().ok());
    let start = Instant::now();
    for _ in 0..frames {
        if INTERRUPTED.load(Ordering::SeqCst) {
            sum.interrupted = true;
            sum.frames = world.frame;
            break;
        }
        if fail_at == Some(world.frame + 1) {
            panic!("DECANT_TEST_FAIL_AT_FRAME={} (a failure injected for tests)", world.frame + 1);
        }
        let report = world.step();
        let err = world.conservation_error();
        debug_assert!(
            err.abs() <= 1e-9 * world.supplied().max(1.0),
            "frame {}: conservation error {err} cc",
            report.frame
        );
        if let Some(r) = recorder.as_deref_mut() {
            r.frame(world, Some(&report))?;
            if err.abs() > 1e-9 * world.supplied().max(1.0) {
                r.event(Level::Error, &format!("conservation error {err:.3e} cc exceeds 1e-9 of the supply"))?;
            }
        }
        sum.worst_conservation_error = sum.worst_conservation_error.max(err.abs());
        if !report.upholds.is_empty() {
            sum.uphold_frames += 1;
        }
        for u in &report.upholds {
            sum.uphold_iterations_max = sum.uphold_iterations_max.max(u.solve.iterates.len());
            sum.uphold_iterations_total += u.solve.iterates.len() as u64;
        }
        for e in &report.events {
            sum.events.push((report.frame, serde_json::to_string(e).unwrap_or_default()));
        }
        let t = &report.timings;
        let s = &mut sum.stages;
        s.poses += t.poses;
        s.particles += t.particles;
        s.catch += t.catch;
        s.interaction += t.interaction;
        s.spill += t.spill;
        s.emit += t.emit;
        s.finish += t.finish;
        if let Some(bar) = &progress {
            bar.inc(1);
        }
    }
    sum.seconds = start.elapsed().as_secs_f64();
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    Ok(sum)
}

/// The summary as the JSON object other tools read.
pub fn summary_json(session: &Session, world: &World, sum: &RunSummary, method: uphold::Method) -> serde_json::Value {
    let vessels: BTreeMap<&str, serde_json::Value> = session
        .vessels
        .iter()
        .zip(&world.vessels)
        .map(|(sv, st)| {
            (
                sv.id.as_str(),
                json!({ "volume": st.volume, "height": st.height, "max_volume": st.max_volume,
                        "displaced": st.displaced, "flooded": st.flooded }),
            )
        })
        .collect();
    let ms = |s: f64| s * 1e3;
    let per_frame = if sum.frames > 0 { ms(sum.seconds) / sum.frames as f64 } else { 0.0 };
    let t = &sum.stages;
    json!({
        "session": session.name,
        "frames": sum.frames,
        "time": world.time(),
        "vessels": vessels,
        "particles": {
            "emitted": world.totals.emitted, "caught": world.totals.caught, "spilled": world.totals.spilled,
            "drained": world.totals.drained, "airborne": world.particles.len(),
        },
        "supplied": world.supplied(),
        "airborne_volume": world.airborne(),
        "drained_volume": world.drained(),
        "conservation_error": world.conservation_error(),
        "worst_conservation_error": sum.worst_conservation_error,
        "uphold": {
            "method": method, "frames": sum.uphold_frames, "iterations_max": sum.uphold_iterations_max,
            "iterations_mean": if sum.uphold_frames > 0 { sum.uphold_iterations_total as f64 / sum.uphold_frames as f64 } else { 0.0 },
        },
        "events": sum.events.len(),
        "state_hash": format!("{:016x}", world.state_hash()),
        "timing": {
            "ms_per_frame": per_frame,
            "stages_ms": { "poses": ms(t.poses), "particles": ms(t.particles), "catch": ms(t.catch),
                           "interaction": ms(t.interaction), "spill": ms(t.spill), "emit": ms(t.emit), "finish": ms(t.finish) },
        },
    })
}

/// Run the command.
pub fn run(args: &RunArgs) -> Result<i32, Error> {
    let session = session::file::load(&args.session)?;
    let frames = args.frames.unwrap_or(session.frames);
    if frames > session::file::MAX_FRAMES {
        return Err(InputError::new(
            None,
            "--frames",
            format!("{frames} frames is too many"),
            session::file::frames_fix(frames),
        )
        .into());
    }
    if let Some(path) = &args.save {
        check_writable(path, "--save")?;
    }
    if let Some(url) = &args.connect
        && !["rerun://", "rerun+http://", "rerun+https://"].iter().any(|p| url.starts_with(p))
    {
        return Err(InputError::new(
            None,
            "--connect",
            format!("`{url}` is not a Rerun viewer address"),
            "give rerun+http://HOST:PORT/proxy, e.g. rerun+http://127.0.0.1:9876/proxy",
        )
        .into());
    }
    let method = match args.uphold {
        UpholdArg::Newton => uphold::Method::Newton,
        UpholdArg::FixedPoint => uphold::Method::FixedPoint,
    };
    let method_name = if method == uphold::Method::Newton { "newton" } else { "fixed-point" };
    let steps = match (args.dtheta, args.dphi, args.dh) {
        (Some(dtheta), Some(dphi), Some(dh)) => Some(Steps { dtheta, dphi, dh }),
        _ => None,
    };
    if let Some(s) = steps {
        check_steps(s)?;
    }
    let the_plan = crate::plan::Plan::make(&session, frames, args.vessel_functions, steps, args.no_plan);
    let plan_lines = the_plan.lines(&session);
    if args.plan {
        if args.json {
            let plan = plan_json(&the_plan, &plan_lines);
            println!("{}", serde_json::json!({ "session": session.name, "frames": frames, "plan": plan }));
        } else {
            println!("plan for session {} ({frames} frames)", session.name);
            for l in &plan_lines {
                println!("  {l}");
            }
        }
        return Ok(0);
    }
    let functions = the_plan.functions.clone();
    let build_start = Instant::now();
    let tables = plan::build(&session, &functions).map_err(|e| Error::Other(format!("building tables: {e}")))?;
    let build_ms = build_start.elapsed().as_secs_f64() * 1e3;
    let mut world = World::with_tables(&session, Options { uphold: method }, tables);
    world.limit_pairs(the_plan.pair_matrix(session.vessels.len()));
    let default_file = || logging::default_path(&session.path, &session.name);
    let sink = if args.no_log {
        None
    } else if let Some(path) = &args.save {
        Some(Sink::File(path.clone()))
    } else if let Some(url) = &args.connect {
        Some(Sink::Connect(url.clone()))
    } else if args.spawn {
        if on_path("rerun") {
            Some(Sink::Spawn)
        } else {
            eprintln!(
                "the Rerun viewer is not on PATH: install it with `pip install rerun-sdk==0.36.3`; saving to {} instead",
                default_file().display()
            );
            Some(Sink::File(default_file()))
        }
    } else {
        Some(Sink::File(default_file()))
    };
    let mut recorder = match &sink {
        None => None,
        Some(sink) => {
            let mut bundle = Bundle::of(&session, std::env::args().collect(), frames, method_name)?;
            bundle.functions = functions.clone();
            bundle.everything = args.no_plan;
            let mut r = Recorder::open_with(sink, &session, &world, &bundle, the_plan.streams.clone(), &plan_lines)?;
            r.set_particle_budget(args.particle_budget as usize);
            Some(r)
        }
    };
    catch_interrupts();
    let outcome = catch_unwind(AssertUnwindSafe(|| step_all(&mut world, frames, recorder.as_mut())));
    let sum = match outcome {
        Ok(Ok(sum)) => sum,
        Ok(Err(e)) => {
            if let Some(r) = &recorder {
                let _ = r.event(Level::Error, &format!("run failed at frame {}: {e}", world.frame));
                let _ = r.finish();
            }
            return Err(e);
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            let msg = format!("internal error at frame {}: {what}", world.frame + 1);
            if let Some(r) = &recorder {
                let _ = r.event(Level::Error, &msg);
                let _ = r.finish();
            }
            return Err(Error::Other(msg));
        }
    };
    if let Some(r) = &recorder {
        if sum.interrupted {
            r.event(Level::Warn, &format!("interrupted (Ctrl-C) after frame {}", world.frame))?;
        }
        r.finish()?;
        if let Some(path) = &r.path {
            eprintln!("recording: {}", path.display());
        }
    }
    let mut value = summary_json(&session, &world, &sum, method);
    value["functions"] = functions_json(&world, &functions, build_ms);
    value["plan"] = plan_json(&the_plan, &plan_lines);
    let code = if sum.interrupted { 130 } else { 0 };
    if args.json {
        println!("{value}");
        return Ok(code);
    }
    println!(
        "session {} — {} frames ({:.2} s simulated) in {:.1} ms ({:.4} ms/frame)",
        session.name,
        frames,
        world.time(),
        sum.seconds * 1e3,
        value["timing"]["ms_per_frame"].as_f64().unwrap_or(0.0)
    );
    for (sv, st) in session.vessels.iter().zip(&world.vessels) {
        println!(
            "  {:<14} {:>10.3} cc  level {:>8.3} cm  (Vm {:.3} cc{}{})",
            sv.id,
            st.volume,
            st.height,
            st.max_volume,
            if st.displaced > 0.0 { format!(", {:.3} cc displaced", st.displaced) } else { String::new() },
            if st.flooded { ", flooded" } else { "" }
        );
    }
    let t = world.totals;
    println!(
        "  particles: {} emitted, {} caught, {} spilled, {} drained, {} airborne",
        t.emitted,
        t.caught,
        t.spilled,
        t.drained,
        world.particles.len()
    );
    println!(
        "  supplied {:.3} cc; conservation error {:.3e} cc (worst {:.3e})",
        world.supplied(),
        world.conservation_error(),
        sum.worst_conservation_error
    );
    if sum.uphold_frames > 0 {
        println!(
            "  uphold ({:?}): {} frames, {} iterations at most, {:.2} on average",
            method,
            sum.uphold_frames,
            sum.uphold_iterations_max,
            sum.uphold_iterations_total as f64 / sum.uphold_frames as f64
        );
    }
    for line in plan_lines.iter().filter(|l| !l.starts_with("functions of")) {
        println!("  plan: {line}");
    }
    for (j, f) in functions.iter().enumerate() {
        let table = world.tables(j).map_or(String::new(), |t| {
            format!(" {} ({:.0} KiB, built in {:.0} ms)", t.cavity.name(), t.bytes() as f64 / 1024.0, t.build_ms)
        });
        let fell = if world.fallbacks[j] > 0 {
            format!("; {} frames outside the table's tilt range answered exactly", world.fallbacks[j])
        } else {
            String::new()
        };
        println!("  functions of {}: {}{table} — {}{fell}", f.id, f.method, f.reason);
    }
    println!("  {} events", sum.events.len());
    Ok(code)
}

/// Refuse table steps that do not divide their ranges, naming the option.
fn check_steps(steps: Steps) -> Result<(), Error> {
    for (name, v, range) in
        [("--dtheta", steps.dtheta, 180.0), ("--dphi", steps.dphi, 360.0), ("--dh", steps.dh, 200.0)]
    {
        if !crate::tables::grid::divides(v, range) || !(v >= 0.01) {
            return Err(InputError::new(
                None,
                name,
                format!("{} does not divide {range} into whole steps (of at least 0.01)", crate::error::num(v)),
                format!("give a step that divides {range}, e.g. 1, 2.5 or 5"),
            )
            .into());
        }
    }
    Ok(())
}

/// The run's vessel functions as JSON: per vessel the plan, the table's size and build time, and
/// how many frames fell back to exact outside the table's tilt range.
pub fn functions_json(world: &World, functions: &[VesselFunctions], build_ms: f64) -> serde_json::Value {
    let per: Vec<serde_json::Value> = functions
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let mut v = serde_json::to_value(f).unwrap_or_default();
            if let Some(t) = world.tables(j) {
                v["table"] = json!({ "name": t.cavity.name(), "bytes": t.bytes(), "build_ms": t.build_ms,
                                     "stated_bound": t.cavity.error_bound(), "exact_cells": t.cavity.exact_fraction() });
            }
            v["fallback_frames"] = json!(world.fallbacks[j]);
            v
        })
        .collect();
    json!({ "vessels": per, "build_ms": build_ms })
}

/// The plan as JSON: its fields and, under `lines`, the plan as a person reads it.
fn plan_json(plan: &crate::plan::Plan, lines: &[String]) -> serde_json::Value {
    let mut v = serde_json::to_value(plan).unwrap_or_default();
    v["lines"] = json!(lines);
    v
}

/// Refuse an output path up front (exit code 2) when it cannot be written: a directory, or a
/// folder that cannot be created.
pub(crate) fn check_writable(path: &std::path::Path, option: &str) -> Result<(), Error> {
    let bad = |problem: String| -> Error {
        InputError::new(None, option, problem, "give a writable file path, e.g. recordings/out/run.rrd").into()
    };
    if path.is_dir() {
        return Err(bad(format!("{} is a directory", path.display())));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| bad(format!("cannot create the folder {}: {e}", dir.display())))?;
    }
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map_err(|e| bad(format!("cannot write {}: {e}", path.display())))?;
    if !existed {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}
