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
        /// Also save the rows as a Rerun recording: log10 error against log10 ns per v query.
        #[arg(long, value_name = "FILE.rrd")]
        save: Option<PathBuf>,
        /// Also draw worst |ΔV| against ns per v query (log–log, one series per vessel and
        /// method, each point labelled with its resolution) as an SVG file.
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
    },
    /// The hull table's stated bound held against exact on generated convex vessels (random
    /// hulls cut by slanted mouths, prisms, troughs, wedges, thin plates, needles, scaled and
    /// walled ones): exits 1 when any sample exceeds the bound its table states.
    Bounds {
        /// Vessels to generate (they cycle through the families).
        #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        vessels: u64,
        /// Random (tilt, level) samples per vessel.
        #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
        samples: u64,
        /// Seed of the vessels and the samples.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Tilt steps Δθ = Δφ, degrees (the runs' default 5).
        #[arg(long, default_value_t = 5.0)]
        step: f64,
        /// Height step, r/100 (the runs' default 2).
        #[arg(long, default_value_t = 2.0)]
        dh: f64,
        /// Cells whose error could exceed this many cc answer exactly (the runs' default: one
        /// particle, 0.1 cc at 10 particles per cc); 0 for a pure table.
        #[arg(long, default_value_t = 0.1)]
        tolerance: f64,
        /// Generated bottles (stacked frusta, half of them walled) and their part tables, for any
        /// body and the outer solid, instead of convex vessels.
        #[arg(long)]
        compound: bool,
        /// Certify each table's stated bound from the geometry first (`tables::certify`: each
        /// cell's corners' errors bounded along H plus the swept strip, cells split in quarters
        /// up to DEPTH times; with --compound each part's, summed over the parts at each level)
        /// and answer exactly the cells it does not certify; then sample.
        #[arg(long, value_name = "DEPTH", value_parser = clap::value_parser!(u32).range(0..=5))]
        certify: Option<u32>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A session run with each vessel-function method: ms per frame against the worst deviation of
    /// every vessel's volume and level, and of particle counts, from the exact run.
    Session {
        /// Session file.
        session: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Runs per method (the median ms per frame is reported).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1000))]
        repeats: u64,
        /// Also save the rows as a Rerun recording: log10 deviation against ms per frame.
        #[arg(long, value_name = "FILE.rrd")]
        save: Option<PathBuf>,
    },
}

/// Run the command.
pub fn run(cmd: &ReportCommand) -> Result<i32, Error> {
    let (vessels, json, full, quick, save, plot) = match cmd {
        ReportCommand::Accuracy { vessels, json, full, quick, save, plot } => (vessels, json, full, quick, save, plot),
        ReportCommand::Session { session, json, repeats, save } => {
            return session_report(session, *json, *repeats as usize, save);
        }
        ReportCommand::Bounds { vessels, samples, seed, step, dh, tolerance, compound, certify, json } => {
            let tolerance = (*tolerance > 0.0).then_some(*tolerance);
            let spec = HullLutSpec { dtheta: *step, dphi: *step, dh: *dh, tolerance };
            return bounds_report(*vessels as usize, *samples as usize, *seed, spec, *compound, *certify, *json);
        }
    };
    let mut specs = vec![
        TableSpec::Paper(PaperLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0 }),
        TableSpec::Paper(PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }),
        TableSpec::Depth(DepthLutSpec { dtheta: 5.0, dphi: 5.0, dd: 2.0 }),
        TableSpec::Depth(DepthLutSpec { dtheta: 2.5, dphi: 2.5, dd: 1.0 }),
        TableSpec::Hull(HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 2.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 4.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0, tolerance: None }),
        TableSpec::Hull(HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: Some(0.1) }),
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
    // One series per vessel (marker) and method kind (colour); each point is one resolution.
    let mut series: Vec<super::plot::Series> = Vec::new();
    let (mut kinds, mut names): (Vec<String>, Vec<&str>) = (Vec::new(), Vec::new());
    for r in &rows {
        let (kind, steps) = r.method.split_once(' ').unwrap_or((r.method.as_str(), ""));
        let kind = if steps.contains('≤') { format!("{kind} (stiff cells exact)") } else { kind.to_string() };
        let name = format!("{} {kind}", r.vessel);
        let label = if steps.is_empty() { kind.clone() } else { steps.split(' ').next().unwrap_or("").to_string() };
        let colour = kinds.iter().position(|k| *k == kind).unwrap_or_else(|| {
            kinds.push(kind.clone());
            kinds.len() - 1
        });
        let marker = names.iter().position(|v| *v == r.vessel).unwrap_or_else(|| {
            names.push(&r.vessel);
            names.len() - 1
        });
        match series.iter_mut().find(|s| s.name == name) {
            Some(s) => s.points.push((r.v_ns, r.worst_dv, label)),
            None => {
                series.push(super::plot::Series { name, colour, marker, points: vec![(r.v_ns, r.worst_dv, label)] })
            }
        }
    }
    if let Some(path) = save {
        crate::logging::save_plot(
            path,
            "Error against run time: the vessel functions",
            "ns per v query (new tilt)",
            "worst |ΔV| against exact (cc)",
            &series,
        )?;
        eprintln!("recording: {}", path.display());
    }
    if let Some(path) = plot {
        let svg = super::plot::scatter(
            "Error against run time: the vessel functions",
            "ns per v query (new tilt)",
            "worst |ΔV| against exact (cc)",
            &series,
        );
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| crate::logging::LogError::Io {
                what: "create",
                path: dir.to_path_buf(),
                source,
            })?;
        }
        std::fs::write(path, svg).map_err(|source| crate::logging::LogError::Io {
            what: "write",
            path: path.clone(),
            source,
        })?;
        eprintln!("plot: {}", path.display());
    }
    // The audit: a table whose samples exceed the bound it states fails the report.
    let exceeded: Vec<&bench::AccuracyRow> =
        rows.iter().filter(|r| r.stated_bound.is_finite() && r.worst_dv > r.stated_bound).collect();
    for r in &exceeded {
        eprintln!(
            "error: {} {}: a sample errs by {:.3e} cc, above the bound the table states, {:.3e} cc",
            r.vessel, r.method, r.worst_dv, r.stated_bound
        );
    }
    let code = if exceeded.is_empty() { 0 } else { 1 };
    if *json {
        println!("{}", serde_json::json!({ "samples": effort.calls, "rows": rows, "exceeded": exceeded.len() }));
        return Ok(code);
    }
    println!(
        "Error against exact over {} fixed-seed (tilt, level) and (tilt, volume) samples, all tilts; ns are medians \
         (new tilt: the tilt's set-up included; view: a simulation view set up once at the tilt)\n",
        effort.calls
    );
    println!(
        "| vessel | method | build ms | memory | v ns (new tilt) | h ns (new tilt) | v ns (view) | h ns (view) | worst ΔV cc | mean ΔV cc | worst ΔV / volume | worst ΔH cm | stated bound cc | exact cells |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} | {} | {:.0} | {:.0} | {} | {} | {:.3e} | {:.3e} | {:.2e} | {:.3e} | {} | {:.1}% |",
            r.vessel,
            r.method,
            r.build_ms,
            human_bytes(r.bytes),
            r.v_ns,
            r.h_ns,
            dash_nan(r.v_ns_view),
            dash_nan(r.h_ns_view),
            r.worst_dv,
            r.mean_dv,
            r.worst_dv_relative,
            r.worst_dh,
            if r.stated_bound.is_nan() { "—".to_string() } else { format!("{:.3e}", r.stated_bound) },
            100.0 * r.exact_cells
        );
    }
    Ok(code)
}

/// A median in ns, or a dash where it was not measured.
fn dash_nan(ns: f64) -> String {
    if ns.is_nan() { "—".into() } else { format!("{ns:.0}") }
}

/// Bytes as KiB or MiB (a dash for none).
pub(crate) fn human_bytes(b: usize) -> String {
    match b {
        0 => "—".into(),
        b if b < 1 << 20 => format!("{:.0} KiB", b as f64 / 1024.0),
        b => format!("{:.1} MiB", b as f64 / (1 << 20) as f64),
    }
}

/// One method's run of a session against the exact run.
#[derive(Clone, Debug, serde::Serialize)]
struct SessionRow {
    method: String,
    ms_per_frame: f64,
    build_ms: f64,
    worst_dv: f64,
    worst_dh: f64,
    worst_airborne: u64,
    spilled: u64,
    caught: u64,
    worst_conservation_error: f64,
}

/// Per frame, each vessel's (volume cc, level cm).
type States = Vec<Vec<(f64, f64)>>;

fn session_report(path: &std::path::Path, json: bool, repeats: usize, save: &Option<PathBuf>) -> Result<i32, Error> {
    use crate::plan::choice::Choice;
    use crate::run::{Setup, prepare};
    use crate::tables::Method;
    let session = crate::session::file::load(path)?;
    let frames = session.frames;
    let n = session.vessels.len();
    let mut rows = Vec::new();
    let mut reference: Option<(States, Vec<usize>)> = None;
    for method in [Method::Exact, Method::PaperLut, Method::HullLut] {
        let setup = Setup { choice: Choice::Forced(method, None), ..Setup::frames(frames) };
        let mut times = Vec::new();
        let mut last = None;
        let mut run = prepare(&session, &setup)?;
        let build_ms = run.build_ms;
        for _ in 0..repeats.max(1) {
            run.restart();
            let trace = run.trace(&mut [])?;
            times.push(trace.ms / frames.max(1) as f64);
            last = Some(trace);
        }
        times.sort_by(f64::total_cmp);
        let t = last.expect("at least one run");
        let (states, airborne, worst_cons, totals) = (t.states, t.airborne, t.worst_conservation, t.totals);
        let (r_states, r_air) = reference.get_or_insert_with(|| (states.clone(), airborne.clone()));
        let (mut dv, mut dh, mut da) = (0.0f64, 0.0f64, 0u64);
        for f in 0..states.len() {
            for j in 0..n {
                dv = dv.max((states[f][j].0 - r_states[f][j].0).abs());
                dh = dh.max((states[f][j].1 - r_states[f][j].1).abs());
            }
            da = da.max(airborne[f].abs_diff(r_air[f]) as u64);
        }
        rows.push(SessionRow {
            method: method.name().into(),
            ms_per_frame: times[times.len() / 2],
            build_ms,
            worst_dv: dv,
            worst_dh: dh,
            worst_airborne: da,
            spilled: totals.spilled,
            caught: totals.caught,
            worst_conservation_error: worst_cons,
        });
    }
    if let Some(p) = save {
        let series: Vec<super::plot::Series> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| super::plot::Series {
                name: r.method.clone(),
                colour: k,
                marker: 0,
                points: vec![(r.ms_per_frame, r.worst_dv, r.method.clone())],
            })
            .collect();
        let title = format!("session {}: error against run time", session.name);
        crate::logging::save_plot(p, &title, "ms per frame", "worst |ΔV| against exact (cc)", &series)?;
        eprintln!("recording: {}", p.display());
    }
    if json {
        println!("{}", serde_json::json!({ "session": session.name, "frames": frames, "rows": rows }));
        return Ok(0);
    }
    println!(
        "Session {} ({frames} frames), each method against the exact run; ms per frame is the median of {} runs\n",
        session.name,
        repeats.max(1)
    );
    println!(
        "| method | build ms | ms/frame | worst ΔV cc (any vessel) | worst ΔH cm | worst Δ airborne particles | caught | spilled | worst conservation error cc |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {:.1} | {:.4} | {:.3e} | {:.3e} | {} | {} | {} | {:.1e} |",
            r.method,
            r.build_ms,
            r.ms_per_frame,
            r.worst_dv,
            r.worst_dh,
            r.worst_airborne,
            r.caught,
            r.spilled,
            r.worst_conservation_error
        );
    }
    Ok(0)
}

/// One generated vessel's audit.
#[derive(Clone, Debug, serde::Serialize)]
struct BoundRow {
    vessel: String,
    family: &'static str,
    volume: f64,
    radius: f64,
    #[serde(flatten)]
    audit: crate::tables::audit::Audit,
    /// With `--certify`: what certifying its table found.
    #[serde(skip_serializing_if = "Option::is_none")]
    certified: Option<Certified>,
}

/// What certifying one generated vessel's table found (`report bounds --certify`): as a run's
/// summary has it, and the share of cells answered exactly before (after: the audit's
/// `exact_cells`).
#[derive(Clone, Debug, serde::Serialize)]
struct Certified {
    exact_before: f64,
    #[serde(flatten)]
    found: crate::tables::view::Certified,
}

/// `decant report bounds`: the hull table of each generated vessel against exact.
fn bounds_report(
    count: usize,
    samples: usize,
    seed: u64,
    spec: HullLutSpec,
    compound: bool,
    certify: Option<u32>,
    json: bool,
) -> Result<i32, Error> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let rows: Vec<Result<BoundRow, crate::tables::TableError>> = (0..count)
        .into_par_iter()
        .map(|k| {
            let found = |c: crate::tables::certify::Certificate, exact_before: f64| Certified {
                exact_before,
                found: crate::tables::view::Certified {
                    cells: c.cells,
                    certified: c.certified,
                    depth: c.depth,
                    ms: c.seconds * 1e3,
                },
            };
            let (v, family, audit, certified) = if compound {
                let v = crate::vessel::random::compound(k, seed);
                let mut table = crate::tables::PartsLut::build(&v, spec, crate::tables::TiltRange::ALL, true)?;
                let certified = match certify {
                    Some(depth) => {
                        let (cells, stiff) = table.stiff_cells();
                        Some(found(table.certify(&v, depth)?, stiff as f64 / cells.max(1) as f64))
                    }
                    None => None,
                };
                let audit = crate::tables::audit::audit_parts(&v, &table, samples, seed.wrapping_add(k as u64))?;
                (v, crate::vessel::random::COMPOUND, audit, certified)
            } else {
                let (v, family) = crate::vessel::random::vessel(k, seed);
                let mut table = crate::tables::HullLut::build(&v, spec, crate::tables::TiltRange::ALL)?;
                let certified = certify.map(|depth| {
                    let before = crate::tables::Table::exact_fraction(&table);
                    found(table.certify(&v, depth), before)
                });
                let audit = crate::tables::audit::audit(&v, &table, samples, seed.wrapping_add(k as u64));
                (v, family, audit, certified)
            };
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_multiple_of(20) || n == count {
                eprint!("\r{n}/{count} vessels, {:.1} s", start.elapsed().as_secs_f64());
            }
            Ok(BoundRow { vessel: v.name.clone(), family, volume: v.cavity.volume, radius: v.radius, audit, certified })
        })
        .collect();
    eprintln!();
    let rows: Vec<BoundRow> = rows.into_iter().collect::<Result<_, _>>()?;
    let exceeded: Vec<&BoundRow> = rows.iter().filter(|r| r.audit.exceeded()).collect();
    let code = if exceeded.is_empty() { 0 } else { 1 };
    let ratio = |rs: &[&BoundRow]| rs.iter().map(|r| r.audit.ratio()).fold(0.0, f64::max);
    if json {
        println!(
            "{}",
            serde_json::json!({ "spec": spec, "seed": seed, "samples": samples, "rows": rows,
                                "exceeded": exceeded.len(), "worst_ratio": ratio(&rows.iter().collect::<Vec<_>>()) })
        );
        return Ok(code);
    }
    println!(
        "{} {}°×{}°×{}r/100{} on {count} generated vessels, {samples} samples each (tilts over the sphere, levels over the height), seed {seed}\n",
        if compound { "part tables" } else { "hull-lut" },
        spec.dtheta,
        spec.dphi,
        spec.dh,
        spec.tolerance.map_or(String::new(), |t| format!(" ≤{t}cc"))
    );
    let certifying = certify.is_some();
    if let Some(depth) = certify {
        println!(
            "each table certified first (cells split in quarters up to {depth} times), the cells it does not certify answered exactly\n"
        );
    }
    println!(
        "| family | vessels | worst sample / stated bound | exceeded | largest stated bound cc | exact cells (mean) |{}",
        if certifying { " cells certified | exact cells before (mean) | certifying s (mean) |" } else { "" }
    );
    println!("|---|---:|---:|---:|---:|---:|{}", if certifying { "---:|---:|---:|" } else { "" });
    for family in crate::vessel::random::FAMILIES.iter().chain(&[crate::vessel::random::COMPOUND]) {
        let of: Vec<&BoundRow> = rows.iter().filter(|r| r.family == *family).collect();
        if of.is_empty() {
            continue;
        }
        let certified: Vec<&Certified> = of.iter().filter_map(|r| r.certified.as_ref()).collect();
        let extra = if certified.is_empty() {
            String::new()
        } else {
            let mean =
                |f: &dyn Fn(&Certified) -> f64| certified.iter().map(|c| f(c)).sum::<f64>() / certified.len() as f64;
            format!(
                " {:.1}% | {:.1}% | {:.2} |",
                100.0 * certified.iter().map(|c| c.found.certified).sum::<usize>() as f64
                    / certified.iter().map(|c| c.found.cells).sum::<usize>().max(1) as f64,
                100.0 * mean(&|c| c.exact_before),
                mean(&|c| c.found.ms / 1e3)
            )
        };
        println!(
            "| {family} | {} | {:.3} | {} | {:.3e} | {:.1}% |{extra}",
            of.len(),
            ratio(&of),
            of.iter().filter(|r| r.audit.exceeded()).count(),
            of.iter().map(|r| r.audit.bound).fold(0.0, f64::max),
            100.0 * of.iter().map(|r| r.audit.exact_cells).sum::<f64>() / of.len() as f64
        );
    }
    for r in exceeded.iter().take(20) {
        eprintln!(
            "error: {} ({:.4} cc, r {:.4} cm): a sample at θ {:.3}° φ {:.3}° H {:.6} cm errs by {:.3e} cc, above the stated bound {:.3e} cc",
            r.vessel,
            r.volume,
            r.radius,
            r.audit.worst_at[0],
            r.audit.worst_at[1],
            r.audit.worst_at[2],
            r.audit.worst,
            r.audit.bound
        );
    }
    Ok(code)
}
