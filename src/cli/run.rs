//! `decant run SESSION`: step a session and print a summary (human, or `--json`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde_json::json;

use crate::error::Error;
use crate::input::InputError;
use crate::interaction::uphold;
use crate::logging::{self, Sink};
use crate::plan::choice::{Choice, VesselFunctions};
use crate::run::{Interrupt, Prepared, Progress, Record, Setup, Summary, grouped};
use crate::session::{self, Session};
use crate::simulation::{Ran, World};
use crate::tables::Steps;

/// Options of `decant run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Session file (see recordings/).
    session: PathBuf,
    /// Step this many frames instead of the session's own count.
    #[arg(long)]
    frames: Option<u64>,
    /// Uphold solver: bracketed Newton (default) or the paper's fixed-point iteration (Eq. 18).
    #[arg(long, value_enum, default_value_t = super::choices::Uphold::Newton)]
    uphold: super::choices::Uphold,
    /// How the vessel functions are evaluated (default: per vessel, whichever the cost model says
    /// is cheaper over the whole run without erring by more than a particle; the summary says why).
    #[arg(long, value_enum, value_name = "METHOD")]
    vessel_functions: Option<super::choices::Method>,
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
    /// Certify each table's stated bound from the geometry before the run (every cell it
    /// answers from nodes bounded by its corners' errors along H plus the swept strip, split in
    /// quarters up to DEPTH times, 3 when not given), and answer exactly the cells it does not
    /// certify: the bound then holds on every cell, derived, not checked at points; a compound
    /// vessel's part tables the same, the parts' bounds summed at each level. Costs seconds to
    /// minutes for a fine table of a many-sided hull (the summary says how long).
    #[arg(long, value_name = "DEPTH", num_args = 0..=1, default_missing_value = "3",
          value_parser = clap::value_parser!(u32).range(0..=5))]
    certify: Option<u32>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Save the recording to this .rrd file (default: out/{session name}.rrd beside the session).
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
    /// Do not draw the held liquid as a solid (world/vessels/{id}/liquid): a smaller recording
    #[arg(long)]
    no_liquid_body: bool,
    /// End the file without the SDK's footer, the manifest of every chunk that gives the viewer
    /// random access and `rerun rrd verify` checks: it costs about 1.4 kB of file per chunk and
    /// is held in memory until the run ends (1 000 cups: a fifth of the file, 60 MB of memory).
    /// `rerun rrd optimize FILE -o OUT` adds one afterwards.
    #[arg(long, conflicts_with_all = ["spawn", "connect", "no_log"])]
    no_footer: bool,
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
    /// Test every particle against every vessel (the broad phase off: the same results, to
    /// measure what it saves).
    #[arg(long)]
    no_broad_phase: bool,
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// The summary as the JSON object other tools read.
fn summary_json(
    session: &Session,
    world: &World,
    sum: &Summary,
    ran: &Ran,
    method: uphold::Method,
) -> serde_json::Value {
    let vessels: BTreeMap<&str, serde_json::Value> = session
        .vessels
        .iter()
        .zip(&world.vessels)
        .map(|(sv, st)| {
            let mut v = json!({ "volume": st.volume, "height": st.height, "max_volume": st.max_volume,
                                "displaced": st.displaced, "flooded": st.flooded, "head": st.head });
            if sv.vessel.is_compound() {
                // A compound vessel's bodies: parts, level (relative to C) and volume each.
                v["bodies"] = json!(st.bodies);
            }
            (sv.id.as_str(), v)
        })
        .collect();
    let ms = |s: f64| s * 1e3;
    let per_frame = if ran.stepped > 0 { ms(ran.seconds) / ran.stepped as f64 } else { 0.0 };
    let t = &sum.stages;
    json!({
        "session": session.name,
        "frames": ran.stepped,
        "requested_frames": ran.requested,
        "interrupted": ran.interrupted,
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
            "peak_memory_mb": crate::bench::peak_memory_mb(),
            "stages_ms": { "poses": ms(t.poses), "particles": ms(t.particles), "catch": ms(t.catch),
                           "interaction": ms(t.interaction), "spill": ms(t.spill), "emit": ms(t.emit), "finish": ms(t.finish) },
        },
    })
}

/// Run the command.
pub fn run(args: &RunArgs) -> Result<i32, Error> {
    let session = session::file::load(&args.session)?;
    for w in &session.warnings {
        eprintln!("warning: {}: {w}", args.session.display());
    }
    let frames = frames_and_outputs(args, &session)?;
    let setup = setup(args, frames)?;
    if args.plan {
        print_plan(args, &session, frames, &setup);
        return Ok(0);
    }
    let record = sink(args, &session).map(|sink| Record {
        sink,
        command: std::env::args().collect(),
        name: None,
        drawing: logging::Drawing {
            particle_budget: args.particle_budget as usize,
            liquid_body: !args.no_liquid_body,
            footer: !args.no_footer,
        },
    });
    let mut run = Prepared::new(&session, &setup, record.as_ref())?;
    let mut sum = Summary::new(&run.world);
    let mut progress = Progress::new(frames);
    let mut interrupt = Interrupt::catch();
    let ran = run.run(&mut [&mut interrupt, &mut sum, &mut progress])?;
    drop(progress);
    if let Some(path) = run.recorder.as_ref().and_then(|r| r.path.as_ref()) {
        eprintln!("recording: {}", path.display());
    }
    let plan_lines = run.plan.lines(&session);
    let mut value = summary_json(&session, &run.world, &sum, &ran, setup.uphold);
    value["functions"] = functions_json(&run.world, &run.plan.functions, run.build_ms);
    value["plan"] = plan_json(&run.plan, &plan_lines);
    let code = if ran.interrupted { 130 } else { 0 };
    if args.json {
        println!("{value}");
    } else {
        print_summary(&session, &run, &sum, &ran, &value, &plan_lines);
    }
    Ok(code)
}

/// The frames to step (`--frames` or the session's), with `--save` and `--connect` checked.
fn frames_and_outputs(args: &RunArgs, session: &Session) -> Result<u64, Error> {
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
    Ok(frames)
}

/// The run's set-up: the uphold solver, and each vessel's functions (forced or by the cost model,
/// with the table steps given).
fn setup(args: &RunArgs, frames: u64) -> Result<Setup, Error> {
    let method = uphold::Method::from(args.uphold);
    let steps = match (args.dtheta, args.dphi, args.dh) {
        (Some(dtheta), Some(dphi), Some(dh)) => Some(Steps { dtheta, dphi, dh }),
        _ => None,
    };
    if let Some(s) = steps {
        check_steps(s)?;
    }
    let choice = match args.vessel_functions {
        Some(m) => Choice::Forced(m.into(), steps),
        None => Choice::Auto(steps),
    };
    Ok(Setup {
        frames,
        uphold: method,
        choice,
        everything: args.no_plan,
        broad_phase: !args.no_broad_phase,
        certify: args.certify,
    })
}

/// `--plan`: what the run would need and log, without running it.
fn print_plan(args: &RunArgs, session: &Session, frames: u64, setup: &Setup) {
    let plan = setup.plan(session);
    let lines = plan.lines(session);
    if args.json {
        println!("{}", json!({ "session": session.name, "frames": frames, "plan": plan_json(&plan, &lines) }));
    } else {
        println!("plan for session {} ({frames} frames)", session.name);
        for l in &lines {
            println!("  {l}");
        }
    }
}

/// Where the recording goes: `--save`, `--connect`, `--spawn` (a file when the viewer is not
/// installed), none with `--no-log`, else the session's default file.
fn sink(args: &RunArgs, session: &Session) -> Option<Sink> {
    let default_file = || logging::default_path(&session.path, &session.name);
    if args.no_log {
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
    }
}

/// The summary a person reads after the run (`--json` prints `value` instead).
fn print_summary(
    session: &Session,
    run: &Prepared,
    sum: &Summary,
    ran: &Ran,
    value: &serde_json::Value,
    plan_lines: &[String],
) {
    let (world, functions, method) = (&run.world, &run.plan.functions, run.setup.uphold);
    let stepped =
        if ran.interrupted { crate::run::interrupted(ran) } else { format!("{} frames", grouped(ran.stepped)) };
    println!(
        "session {} — {stepped} ({:.2} s simulated) in {:.1} ms ({:.4} ms/frame)",
        session.name,
        world.time(),
        ran.seconds * 1e3,
        value["timing"]["ms_per_frame"].as_f64().unwrap_or(0.0)
    );
    print_states(session, world);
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
    print_functions(world, functions);
    println!("  {} events", sum.events.len());
}

/// One line per vessel (runs of identical ones folded): what it holds, its level, Vm, bodies.
fn print_states(session: &Session, world: &World) {
    let states = session.vessels.iter().zip(&world.vessels).map(|(sv, st)| {
        let mut line = format!(
            "{:>10.3} cc  level {:>8.3} cm  (Vm {:.3} cc{}{})",
            st.volume,
            st.height,
            st.max_volume,
            if st.displaced > 0.0 { format!(", {:.3} cc displaced", st.displaced) } else { String::new() },
            if st.flooded { ", flooded" } else { "" }
        );
        if !st.bodies.is_empty() {
            let bodies: Vec<String> = st
                .bodies
                .iter()
                .map(|b| format!("{:.3} cc at {:.3} cm in parts {:?}", b.volume, b.level, b.parts))
                .collect();
            line += &format!("\nbodies: {}", bodies.join("; "));
        }
        (sv.id.as_str(), line)
    });
    let states = folded(states);
    let width = states.iter().map(|(ids, _)| ids.chars().count()).max().unwrap_or(0).clamp(14, 40);
    for (ids, text) in states {
        let mut lines = text.lines();
        println!("  {ids:<width$} {}", lines.next().unwrap_or_default());
        for more in lines {
            println!("  {:<width$} {more}", "");
        }
    }
}

/// One line per vessel's functions (folded likewise): the method, its table and why.
fn print_functions(world: &World, functions: &[VesselFunctions]) {
    let lines = functions.iter().enumerate().map(|(j, f)| {
        let table = world.tables(j).map_or(String::new(), |t| {
            let exact = t.cavity.exact_fraction();
            let certified = t.certified.map_or(String::new(), |c| {
                if c.cells == 0 {
                    return "; no cell answers from nodes, so nothing to certify".to_string();
                }
                format!(
                    "; its stated bound {:.3} cc certified from the geometry on {} of the {} cells it answers from \
                     nodes, the other {} answered exactly ({:.0} ms)",
                    t.cavity.error_bound().unwrap_or(f64::NAN),
                    c.certified,
                    c.cells,
                    c.cells - c.certified,
                    c.ms
                )
            });
            format!(
                " {} ({:.0} KiB, built in {:.0} ms; {:.0}% of its cells answer exactly: a face level within \
                 the cell, or an error that finer --dtheta/--dphi would need for one particle{certified})",
                t.cavity.name(),
                t.bytes() as f64 / 1024.0,
                t.build_ms,
                100.0 * exact
            )
        });
        let fell = if world.fallbacks(j) > 0 {
            format!("; {} frames outside the table's tilt range answered exactly", world.fallbacks(j))
        } else {
            String::new()
        };
        (f.id.as_str(), format!("{}{table} — {}{fell}", f.method, f.reason))
    });
    for (ids, line) in folded(lines) {
        println!("  functions of {ids}: {line}");
    }
}

/// Rows of (id, text) with each run of consecutive rows of the same text folded into one, named
/// by its first and last id and its length: a grid of a thousand identical cups prints one line
/// for them, and nothing is lost (`--json` lists every vessel too).
fn folded<'a>(rows: impl IntoIterator<Item = (&'a str, String)>) -> Vec<(String, String)> {
    let mut runs: Vec<(&str, &str, usize, String)> = Vec::new();
    for (id, text) in rows {
        match runs.last_mut() {
            Some((_, last, n, t)) if *t == text => {
                *last = id;
                *n += 1;
            }
            _ => runs.push((id, id, 1, text)),
        }
    }
    runs.into_iter()
        .map(|(first, last, n, text)| {
            let ids = match n {
                1 => first.to_string(),
                2 => format!("{first}, {last}"),
                _ => format!("{first} … {last} ({n} vessels)"),
            };
            (ids, text)
        })
        .collect()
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
                format!("{} does not divide {range} into whole steps (of at least 0.01)", crate::input::num(v)),
                format!("give a step that divides {range}, e.g. 1, 2.5 or 5"),
            )
            .into());
        }
    }
    Ok(())
}

/// The run's vessel functions as JSON: per vessel the plan, the table's size and build time, and
/// how many frames fell back to exact outside the table's tilt range.
fn functions_json(world: &World, functions: &[VesselFunctions], build_ms: f64) -> serde_json::Value {
    let per: Vec<serde_json::Value> = functions
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let mut v = serde_json::to_value(f).unwrap_or_default();
            if let Some(t) = world.tables(j) {
                v["table"] = json!({ "name": t.cavity.name(), "bytes": t.bytes(), "build_ms": t.build_ms,
                                     "stated_bound": t.cavity.error_bound(), "exact_cells": t.cavity.exact_fraction(),
                                     "certified": t.certified });
            }
            v["fallback_frames"] = json!(world.fallbacks(j));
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

#[cfg(test)]
mod tests {
    use super::folded;

    #[test]
    fn runs_of_the_same_text_fold_into_one_row_and_nothing_else_does() {
        let rows = [("a", "x"), ("b", "x"), ("c", "y"), ("d", "x"), ("e", "z"), ("f", "z"), ("g", "z")];
        let got = folded(rows.iter().map(|&(id, t)| (id, t.to_string())));
        let want = [("a, b", "x"), ("c", "y"), ("d", "x"), ("e … g (3 vessels)", "z")];
        assert_eq!(got, want.iter().map(|&(i, t)| (i.to_string(), t.to_string())).collect::<Vec<_>>());
        assert!(folded(std::iter::empty()).is_empty());
    }
}
