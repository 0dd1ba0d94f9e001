//! `decant diff A.rrd B.rrd`: every logged scalar, point-cloud size and mesh volume compared per
//! entity and frame, and the sessions the two recordings embed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use crate::error::Error;
use crate::input::InputError;
use crate::logging::bundle::Bundle;
use crate::logging::readback::{Logged, Mesh};

/// Options of `decant diff`.
#[derive(Debug, clap::Args)]
pub struct DiffArgs {
    /// The first recording.
    a: PathBuf,
    /// The second recording.
    b: PathBuf,
    /// Values within this share of the larger of the two count as the same.
    #[arg(long, default_value_t = 0.0)]
    relative: f64,
    /// Values within this much count as the same (default 0: exact to f64).
    #[arg(long, default_value_t = 0.0)]
    absolute: f64,
    /// Compare only the entities whose path matches this glob (e.g. `plots/vessels/*/volume`).
    #[arg(long, value_name = "GLOB")]
    path: Option<String>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// One entity whose series differ.
#[derive(Clone, Debug, serde::Serialize)]
struct Differs {
    entity: String,
    /// The first frame it differs at, its time (s, from the first recording's frame rate), and
    /// the value in each (None: not logged there).
    first_frame: i64,
    first_time: Option<f64>,
    a: Option<f64>,
    b: Option<f64>,
    /// The largest |a − b| over the frames both log.
    largest: f64,
    /// Frames that differ.
    frames: usize,
}

/// The signed volume a logged triangle mesh encloses, cc (about 0).
fn mesh_volume((v, t): &Mesh) -> f64 {
    let positions: Vec<glam::DVec3> = v.iter().map(|p| glam::DVec3::from_array(p.map(f64::from))).collect();
    crate::vessel::mesh::signed_volume(&positions, t, glam::DVec3::ZERO)
}

/// Every compared series of a recording: its scalars, each point cloud's size (`… (points)`)
/// and each mesh's volume (`… (mesh volume)`).
fn series(l: &Logged) -> BTreeMap<String, BTreeMap<i64, f64>> {
    let mut out = l.scalars.clone();
    for (e, frames) in &l.points {
        out.insert(format!("{e} (points)"), frames.iter().map(|(f, p)| (*f, p.len() as f64)).collect());
    }
    for (e, frames) in &l.meshes {
        out.insert(format!("{e} (mesh volume)"), frames.iter().map(|(f, m)| (*f, mesh_volume(m))).collect());
    }
    out
}

/// Run the command: 0 when the recordings log the same, 1 when they differ, 2 on bad input.
pub fn run(args: &DiffArgs) -> Result<i32, Error> {
    for (field, x) in [("--relative", args.relative), ("--absolute", args.absolute)] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(InputError::new(None, field, format!("{x} is not a tolerance"), "give a number ≥ 0").into());
        }
    }
    let pattern = args
        .path
        .as_deref()
        .map(|g| {
            glob::Pattern::new(g.trim_start_matches('/')).map_err(|e| {
                InputError::new(None, "--path", format!("`{g}` is not a glob: {e}"), "give e.g. plots/vessels/*/volume")
            })
        })
        .transpose()?;
    let (a, b) = (Logged::from_file(&args.a)?, Logged::from_file(&args.b)?);
    let (sa, sb) = (series(&a), series(&b));
    let (ba, bb) = (a.bundle(&args.a, "").ok(), b.bundle(&args.b, "").ok());
    let rate = ba.as_ref().and_then(|x| {
        serde_json::from_str::<serde_json::Value>(x.files.get(&x.session)?).ok()?.get("frame_rate")?.as_f64()
    });
    let empty = BTreeMap::new();
    let names: BTreeSet<&String> = sa.keys().chain(sb.keys()).collect();
    let mut differs = Vec::new();
    let mut compared = 0usize;
    for name in names {
        let entity = name.split(" (").next().unwrap_or(name);
        if pattern.as_ref().is_some_and(|p| !p.matches(entity)) {
            continue;
        }
        let (x, y) = (sa.get(name).unwrap_or(&empty), sb.get(name).unwrap_or(&empty));
        let frames: BTreeSet<&i64> = x.keys().chain(y.keys()).collect();
        let mut d: Option<Differs> = None;
        for f in frames {
            compared += 1;
            let (u, v) = (x.get(f).copied(), y.get(f).copied());
            let same = match (u, v) {
                (Some(p), Some(q)) => {
                    p.to_bits() == q.to_bits()
                        || (p.is_nan() && q.is_nan())
                        || (p - q).abs() <= args.absolute.max(args.relative * p.abs().max(q.abs()))
                }
                _ => false,
            };
            if same {
                continue;
            }
            let gap = match (u, v) {
                (Some(p), Some(q)) => (p - q).abs(),
                _ => 0.0,
            };
            match &mut d {
                None => {
                    d = Some(Differs {
                        entity: name.clone(),
                        first_frame: *f,
                        first_time: rate.map(|r| *f as f64 / r),
                        a: u,
                        b: v,
                        largest: gap,
                        frames: 1,
                    })
                }
                Some(d) => {
                    d.largest = d.largest.max(gap);
                    d.frames += 1;
                }
            }
        }
        differs.extend(d);
    }
    // What changed in the input: the sessions' fields that differ (wherever each file was),
    // then the other embedded files that differ.
    let inputs: Vec<String> = match (&ba, &bb) {
        (Some(x), Some(y)) => {
            let parse =
                |b: &Bundle| b.files.get(&b.session).and_then(|t| serde_json::from_str::<serde_json::Value>(t).ok());
            let mut out = Vec::new();
            if let (Some(p), Some(q)) = (parse(x), parse(y)) {
                json_differences("session", &p, &q, &mut out);
            }
            let keys: BTreeSet<&String> =
                x.files.keys().chain(y.files.keys()).chain(x.binary.keys()).chain(y.binary.keys()).collect();
            out.extend(
                keys.into_iter()
                    .filter(|k| **k != x.session && **k != y.session)
                    .filter(|k| x.files.get(*k) != y.files.get(*k) || x.binary.get(*k) != y.binary.get(*k))
                    .map(|k| format!("{k}: differs")),
            );
            out
        }
        _ => Vec::new(),
    };
    let same = differs.is_empty();
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "a": args.a.display().to_string(), "b": args.b.display().to_string(),
                                "compared": compared, "same": same, "differs": differs, "inputs_differ": inputs })
        );
    } else {
        for f in &inputs {
            println!("input {f}");
        }
        for d in &differs {
            let show = |v: Option<f64>| v.map_or("nothing".to_string(), |v| v.to_string());
            println!(
                "{}: differs first at frame {}{}: {} against {}; largest difference {} over {} frames",
                d.entity,
                d.first_frame,
                d.first_time.map_or(String::new(), |t| format!(" (t = {t:.4} s)")),
                show(d.a),
                show(d.b),
                d.largest,
                d.frames
            );
        }
        if same {
            println!("same: {compared} logged values compared");
        } else {
            println!("{} entities differ ({compared} logged values compared)", differs.len());
        }
    }
    Ok(if same { 0 } else { 1 })
}

/// The fields where two JSON values differ, as `path: a against b` (at most 50).
fn json_differences(at: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    if out.len() >= 50 || a == b {
        return;
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => json_differences(&format!("{at}.{k}"), p, q, out),
                    (p, q) => out.push(format!(
                        "{at}.{k}: {} against {}",
                        p.map_or("nothing".into(), |v| v.to_string()),
                        q.map_or("nothing".into(), |v| v.to_string())
                    )),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (k, (p, q)) in x.iter().zip(y).enumerate() {
                json_differences(&format!("{at}[{k}]"), p, q, out);
            }
        }
        _ => out.push(format!("{at}: {a} against {b}")),
    }
}
