//! `decant import poses` and `decant import session`: a capture in the units and axes a robot,
//! a tracker or a VR runtime wrote, as decant's pose CSV (and a session around it).

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use glam::DVec3;

use super::choices::{Angles, QuaternionOrder, Units, Up};
use crate::capture::{self, Column, Layout, Order, Orientation};
use crate::error::Error;
use crate::input::InputError;

/// `decant import ...`.
#[derive(Debug, Subcommand)]
pub enum ImportCommand {
    /// Read a capture and write decant's pose CSV (`t,x,y,z,qw,qx,qy,qz`); a report on stderr
    /// (or `--json` on stdout).
    Poses(PosesArgs),
    /// As `poses`, and write a session JSON around the poses: the held vessel, what it holds,
    /// and an optional receiving vessel below it.
    Session(SessionArgs),
}

/// What the capture file is, and where the poses go.
#[derive(Debug, Args)]
pub struct PosesArgs {
    /// The capture: a CSV with a header line.
    pub file: PathBuf,
    /// Where decant's pose CSV is written.
    #[arg(long)]
    pub out: PathBuf,
    /// The time column, seconds (a header name or a 0-based index).
    #[arg(long, conflicts_with = "rate")]
    pub time: Option<String>,
    /// Samples per second, when the file has no time column.
    #[arg(long)]
    pub rate: Option<f64>,
    /// The three position columns, COL,COL,COL.
    #[arg(long, value_delimiter = ',', required = true)]
    pub position: Vec<String>,
    /// The position units.
    #[arg(long, value_enum, default_value_t = Units::Cm)]
    pub units: Units,
    /// Which file axis is up: `z` (right-handed, z up) becomes decant's (x, z, −y).
    #[arg(long, value_enum, default_value_t = Up::Y)]
    pub up: Up,
    /// Three Euler angle columns, COL,COL,COL, in `--order`'s axis order.
    #[arg(long, value_delimiter = ',', conflicts_with = "quaternion")]
    pub euler: Option<Vec<String>>,
    /// The Euler order as SciPy spells it: `xyz` extrinsic, `XYZ` intrinsic, any of the twelve.
    #[arg(long)]
    pub order: Option<String>,
    /// Euler angle units.
    #[arg(long, value_enum, default_value_t = Angles::Rad)]
    pub angles: Angles,
    /// Four quaternion columns, COL,COL,COL,COL, in `--quaternion-order`.
    #[arg(long, value_delimiter = ',')]
    pub quaternion: Option<Vec<String>>,
    /// The quaternion's component order.
    #[arg(long, value_enum, default_value_t = QuaternionOrder::Wxyz)]
    pub quaternion_order: QuaternionOrder,
    /// Relative to the first sample: position p(t) − p(0), orientation R(t)·R(0)⁻¹, both in world
    /// axes (a vessel held rigidly, upright at the first sample, where `--offset` puts it).
    #[arg(long)]
    pub relative: bool,
    /// Added to every position, X,Y,Z cm in decant's axes.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub offset: Option<Vec<f64>>,
    /// Resample to this rate, Hz (centre linear, orientation by slerp).
    #[arg(long)]
    pub resample: Option<f64>,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `decant import session`: the poses, and a session around them.
#[derive(Debug, Args)]
pub struct SessionArgs {
    #[command(flatten)]
    pub poses: PosesArgs,
    /// Where the session JSON is written (paths in it are relative to its folder).
    #[arg(long)]
    pub session: PathBuf,
    /// The held vessel's file.
    #[arg(long)]
    pub vessel: PathBuf,
    /// What it holds at the start: cc, or `full` (Vm at the first pose).
    #[arg(long, default_value = "full")]
    pub volume: String,
    /// A receiving vessel, standing on y = 0 under the held vessel where it tilts most.
    #[arg(long)]
    pub receiver: Option<PathBuf>,
    /// Frames per second of the session.
    #[arg(long, default_value_t = 60.0)]
    pub frame_rate: f64,
    /// Seconds the session runs on after the capture ends (the vessel held still at its last
    /// pose), so that what it poured lands.
    #[arg(long, default_value_t = 2.0)]
    pub hold: f64,
}

fn option_error(option: &str, problem: impl Into<String>, fix: impl Into<String>) -> Error {
    InputError::new(None, option, problem, fix).into()
}

fn layout(a: &PosesArgs) -> Result<Layout, Error> {
    let col = |s: &String| Column(s.clone());
    let count = |option: &str, given: usize, want: usize| -> Result<(), Error> {
        if given == want {
            Ok(())
        } else {
            Err(option_error(option, format!("{given} values"), format!("give {want}, separated by commas")))
        }
    };
    count("--position", a.position.len(), 3)?;
    if let Some(e) = &a.euler {
        count("--euler", e.len(), 3)?;
    }
    if let Some(q) = &a.quaternion {
        count("--quaternion", q.len(), 4)?;
    }
    if let Some(o) = &a.offset {
        count("--offset", o.len(), 3)?;
    }
    let orientation = match (&a.euler, &a.quaternion) {
        (Some(e), None) => {
            let spelled = a.order.as_deref().ok_or_else(|| {
                option_error(
                    "--order",
                    "is missing",
                    "give the Euler order with --euler, e.g. --order xyz (extrinsic) or XYZ (intrinsic)",
                )
            })?;
            let order = Order::parse(spelled).ok_or_else(|| {
                option_error(
                    "--order",
                    format!("`{spelled}` is not an Euler order"),
                    format!(
                        "give one of {} (extrinsic, about the fixed axes) or the same in upper case (intrinsic), as SciPy spells them",
                        capture::euler::ORDERS.join(", ")
                    ),
                )
            })?;
            Orientation::Euler { columns: [col(&e[0]), col(&e[1]), col(&e[2])], order, angles: a.angles.into() }
        }
        (None, Some(q)) => Orientation::Quaternion {
            columns: [col(&q[0]), col(&q[1]), col(&q[2]), col(&q[3])],
            order: a.quaternion_order.into(),
        },
        _ => {
            return Err(option_error(
                "--euler",
                "no orientation columns",
                "give --euler COL,COL,COL with --order, or --quaternion COL,COL,COL,COL",
            ));
        }
    };
    if a.time.is_none() && a.rate.is_none_or(|r| !(r > 0.0 && r.is_finite())) {
        return Err(option_error(
            "--rate",
            "no time column and no positive rate",
            "give --time COL (seconds) or --rate HZ",
        ));
    }
    if let Some(r) = a.resample
        && !(r > 0.0 && r.is_finite() && r <= 1e5)
    {
        return Err(option_error("--resample", format!("{r} Hz is not a rate"), "give a rate in (0, 100000] Hz"));
    }
    let offset = match &a.offset {
        Some(o) if o.iter().all(|x| x.is_finite()) => DVec3::new(o[0], o[1], o[2]),
        Some(_) => return Err(option_error("--offset", "is not finite", "give X,Y,Z in cm")),
        None => DVec3::ZERO,
    };
    Ok(Layout {
        time: a.time.as_ref().map(col),
        rate: a.rate,
        position: [col(&a.position[0]), col(&a.position[1]), col(&a.position[2])],
        units: a.units.into(),
        up: a.up.into(),
        orientation,
        relative: a.relative,
        offset,
    })
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Other(format!("cannot create {}: {e}", dir.display())))?;
    }
    std::fs::write(path, text).map_err(|e| Error::Other(format!("cannot write {}: {e}", path.display())))
}

/// Read, convert, write the CSV, report; returns the capture.
fn poses(a: &PosesArgs) -> Result<capture::Capture, Error> {
    let layout = layout(a)?;
    let mut c = capture::read(&a.file, &layout)?;
    if let Some(rate) = a.resample {
        c = c.resampled(rate);
    }
    write(&a.out, &c.to_csv())?;
    let r = c.report();
    if a.json {
        println!("{}", serde_json::to_string(&r).map_err(|e| Error::Other(e.to_string()))?);
    } else {
        eprintln!(
            "{}: {} samples over {:.3} s ({:.1} Hz) → {}\n  largest step {:.3} cm (at {:.3} s), largest turn {:.3}° (at {:.3} s)\n  tilt {:.1}° to {:.1}°; {} angle wrap-arounds unwrapped, {} quaternion signs made continuous",
            a.file.display(),
            r.samples,
            r.duration_s,
            r.rate_hz,
            a.out.display(),
            r.largest_step_cm,
            r.largest_step_at_s,
            r.largest_turn_deg,
            r.largest_turn_at_s,
            r.tilt_deg[0],
            r.tilt_deg[1],
            r.unwrapped,
            r.flipped
        );
    }
    Ok(c)
}

/// A path as written in a file in `dir`: relative to it when both are relative or both absolute.
fn relative_to(path: &Path, dir: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (p, d) = (abs(path), abs(dir));
    let (pc, dc): (Vec<_>, Vec<_>) = (p.components().collect(), d.components().collect());
    let common = pc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..dc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c);
    }
    out.to_string_lossy().replace('\\', "/")
}

/// Run `decant import`.
pub fn run(command: &ImportCommand) -> Result<i32, Error> {
    match command {
        ImportCommand::Poses(a) => poses(a).map(|_| 0),
        ImportCommand::Session(s) => {
            if !(s.hold >= 0.0 && s.hold.is_finite()) {
                return Err(option_error("--hold", format!("{} is not a duration", s.hold), "give seconds ≥ 0"));
            }
            if !(s.frame_rate > 0.0 && s.frame_rate.is_finite()) {
                return Err(option_error(
                    "--frame-rate",
                    format!("{} is not a rate", s.frame_rate),
                    "give frames per second > 0",
                ));
            }
            let volume = match s.volume.as_str() {
                "full" => serde_json::json!("full"),
                v => match v.parse::<f64>() {
                    Ok(x) if x >= 0.0 && x.is_finite() => serde_json::json!(x),
                    _ => {
                        return Err(option_error("--volume", format!("`{v}` is not a volume"), "give cc ≥ 0, or full"));
                    }
                },
            };
            // The vessels must load before anything is written.
            let held = crate::vessel::file::load_compound(&s.vessel)
                .map(|c| c.map(|c| c.vessel))
                .and_then(|c| c.map_or_else(|| crate::vessel::file::load(&s.vessel).map(|l| l.vessel), Ok))?;
            let receiver = s
                .receiver
                .as_ref()
                .map(|r| {
                    crate::vessel::file::load_compound(r)
                        .map(|c| c.map(|c| c.vessel))
                        .and_then(|c| c.map_or_else(|| crate::vessel::file::load(r).map(|l| l.vessel), Ok))
                })
                .transpose()?;
            let c = poses(&s.poses)?;
            let dir = s.session.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let duration = c.times.last().unwrap() - c.times[0];
            let name = s.session.file_stem().and_then(|n| n.to_str()).unwrap_or("imported").to_string();
            let mut vessels = vec![serde_json::json!({
                "id": "held", "shape": relative_to(&s.vessel, dir), "volume": volume,
                "pose": relative_to(&s.poses.out, dir),
            })];
            if let (Some(path), Some(v)) = (&s.receiver, &receiver) {
                // Standing on y = 0 under the held vessel where it tilts most (where it pours).
                let tilt = |p: &crate::pose::Pose| (p.rotation * DVec3::Y).angle_between(DVec3::Y);
                let most = c.poses.iter().max_by(|a, b| tilt(a).total_cmp(&tilt(b))).unwrap_or(&c.poses[0]);
                let p0 = c.poses[0].center;
                let centre = [most.center.x, -v.bounds[0].y, most.center.z];
                vessels.push(serde_json::json!({ "id": "receiver", "shape": relative_to(path, dir), "volume": 0, "pose": { "center": centre } }));
                let top = v.bounds[1].y - v.bounds[0].y;
                if p0.y - held.radius < top {
                    eprintln!(
                        "warning: the held vessel starts {:.1} cm up, within reach of the receiver's rim at {top:.1} cm: give --offset to lift it",
                        p0.y
                    );
                }
            }
            let session = serde_json::json!({
                "name": name,
                "description": format!("Imported from {} by decant import session.", s.poses.file.display()),
                "frame_rate": s.frame_rate,
                "frames": ((duration + s.hold) * s.frame_rate).ceil() as u64,
                "vessels": vessels,
            });
            write(
                &s.session,
                &(serde_json::to_string_pretty(&session).map_err(|e| Error::Other(e.to_string()))? + "\n"),
            )?;
            eprintln!("session → {} (run it: decant run {})", s.session.display(), s.session.display());
            Ok(0)
        }
    }
}
