//! `decant reproduce FILE.rrd`: run the session embedded in a recording again and compare.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::logging::Sink;
use crate::logging::bundle::Bundle;
use crate::logging::readback::Logged;
use crate::plan::choice::Choice;
use crate::run::{Prepared, Record, Setup};

/// Options of `decant reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// A recording written by `decant run`.
    recording: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// One series: frame → value.
type Frames = BTreeMap<i64, f64>;

/// The first logged quantity that differs between two recordings.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Difference {
    /// Frame number.
    pub frame: i64,
    /// Entity path.
    pub entity: String,
    /// Value in the first recording (None: not logged there).
    pub recorded: Option<f64>,
    /// Value in the second.
    pub reproduced: Option<f64>,
}

/// Compare the scalar series and particle counts of two recordings; the first difference by
/// frame, then entity. Returns it and how many values were compared.
pub fn compare(a: &Logged, b: &Logged) -> (Option<Difference>, usize) {
    let counts = |l: &Logged| {
        l.points
            .get("world/particles")
            .map(|m| m.iter().map(|(f, p)| (*f, p.len() as f64)).collect())
            .unwrap_or_default()
    };
    let (pa, pb): (Frames, Frames) = (counts(a), counts(b));
    let mut series: Vec<(String, &Frames, &Frames)> = Vec::new();

    let empty = BTreeMap::new();
    let names: BTreeSet<&String> = a.scalars.keys().chain(b.scalars.keys()).collect();
    for name in names {
        series.push((name.clone(), a.scalars.get(name).unwrap_or(&empty), b.scalars.get(name).unwrap_or(&empty)));
    }
    series.push(("world/particles (count)".into(), &pa, &pb));
    let mut first: Option<Difference> = None;
    let mut compared = 0;
    for (name, x, y) in &series {
        let frames: BTreeSet<&i64> = x.keys().chain(y.keys()).collect();
        for f in frames {
            compared += 1;
            let (u, v) = (x.get(f).copied(), y.get(f).copied());
            let same = match (u, v) {
                (Some(p), Some(q)) => p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()),
                _ => false,
            };
            if !same && first.as_ref().is_none_or(|d| (*f, name.as_str()) < (d.frame, d.entity.as_str())) {
                first = Some(Difference { frame: *f, entity: name.clone(), recorded: u, reproduced: v });
            }
        }
    }
    (first, compared)
}

/// Run the command: exit 0 when the new run logs the same numbers, 1 when it does not.
pub fn run(args: &ReproduceArgs) -> Result<i32, Error> {
    let path = &args.recording;
    let old = Logged::from_file(path)?;
    let bundle = old.bundle(path, "give a recording written by `decant run` (re-record it if it is older)")?;
    let new = bundle.in_temp_dir("reproduce", |session_path| reproduce(&bundle, session_path))?;
    let (diff, compared) = compare(&old, &new);
    let frames = old.series("plots/liquid/supplied").map_or(0, |s| s.len());
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "recording": path.display().to_string(), "version": bundle.version,
            "frames": frames, "compared": compared, "identical": diff.is_none(), "first_difference": diff })
        );
    } else {
        match &diff {
            None => println!(
                "{}: reproduced: {compared} logged values over {frames} frames are identical (recorded by decant {})",
                path.display(),
                bundle.version
            ),
            Some(d) => println!(
                "{}: differs first at frame {}, {}: recorded {}, reproduced {}",
                path.display(),
                d.frame,
                d.entity,
                d.recorded.map_or("nothing".into(), |v| v.to_string()),
                d.reproduced.map_or("nothing".into(), |v| v.to_string())
            ),
        }
    }
    Ok(if diff.is_none() { 0 } else { 1 })
}

fn reproduce(bundle: &Bundle, session_path: &Path) -> Result<Logged, Error> {
    let session = crate::session::file::load(session_path)?;
    // The same plan as the run's (it depends on the session alone), with the bundle's functions.
    let setup = Setup {
        frames: bundle.frames,
        uphold: bundle.uphold,
        choice: Choice::Given(bundle.functions.clone()),
        everything: bundle.everything,
        broad_phase: true,
        certify: None,
    };
    let mut run = Prepared::new(&session, &setup, Some(&Record::to(Sink::Memory, bundle.command.clone())))?;
    run.run(&mut [])?;
    let messages = run.recorder.as_ref().map(|r| r.take()).unwrap_or_default();
    Ok(Logged::from_messages(messages)?)
}
