//! Session files (`recordings/*.json`) and recorded pose CSVs, validated into a [`Session`].

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use serde::Deserialize;
use serde_json::Value;

use super::{Faucet, Session, SessionVessel};
use crate::input::{InputError, num};
use crate::pose::{Pose, PoseSource, PoseTrack};
use crate::tilt::{self, Tilt};

/// Most frames a session may ask for (about 11 hours at 24 fps): keeps memory and time bounded.
pub const MAX_FRAMES: u64 = 1_000_000;
/// Most particles per second a session may emit in all (rate × N).
pub const MAX_PARTICLE_RATE: f64 = 1e7;
/// Most particles a session may ever have in flight at once (56 bytes each: 2.8 GB).
pub const MAX_PARTICLES: f64 = 5e7;
/// Bytes a particle takes while it flies (position, velocity, source, skip).
pub const PARTICLE_BYTES: f64 = 56.0;
/// About what a recording takes per frame, bytes (measured on the shipped sessions).
pub const RECORDING_BYTES_PER_FRAME: f64 = 3e3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSession {
    name: Option<String>,
    description: Option<String>,
    frame_rate: f64,
    frames: i64,
    #[serde(default = "default_exchange_rate")]
    exchange_rate: f64,
    #[serde(default = "default_gravity")]
    gravity: f64,
    #[serde(default = "default_drain")]
    drain_height: f64,
    vessels: Vec<RawVessel>,
    #[serde(default)]
    faucets: Vec<RawFaucet>,
    /// The session's own checks (`decant test`).
    #[serde(default)]
    expect: Vec<super::expect::RawExpect>,
}

fn default_exchange_rate() -> f64 {
    10.0
}
fn default_gravity() -> f64 {
    980.665
}
fn default_drain() -> f64 {
    -50.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVessel {
    id: String,
    shape: PathBuf,
    /// cc, or `"full"` (Vm at the first pose).
    #[serde(default)]
    volume: Option<Value>,
    pose: Value,
    /// `"level"` (default), `"quasi-static"`, or `{"swinging": {"frequency_hz": "auto" | Hz, "damping": ζ}}`.
    #[serde(default)]
    surface: Option<Value>,
    /// Scripted keyframes: `"linear"` (default) or `"cubic"`.
    #[serde(default)]
    interpolation: Option<String>,
    /// A recorded pose stream's smoothing window for its acceleration, s.
    #[serde(default)]
    smoothing_s: Option<f64>,
    /// `"instant"` (default) or `{"weir": {"discharge_coefficient": Cd}}`.
    #[serde(default)]
    outflow: Option<Value>,
}

/// A vessel's `outflow` field.
fn outflow(file: &Path, at: &str, v: Option<&Value>) -> Result<crate::interaction::weir::Outflow, InputError> {
    use crate::interaction::weir::{DEFAULT_DISCHARGE_COEFFICIENT, Outflow};
    let fix = "give \"instant\" (the paper's) or {\"weir\": {\"discharge_coefficient\": Cd}} with 0 < Cd ≤ 10⁶ (a sharp crest: 0.60–0.62, the default 0.6; the larger, the nearer the instant spill)";
    match v {
        None => Ok(Outflow::Instant),
        Some(Value::String(s)) if s == "instant" => Ok(Outflow::Instant),
        Some(Value::Object(o)) if o.len() == 1 && o.contains_key("weir") => {
            let w = &o["weir"];
            let Some(fields) = w.as_object() else {
                return Err(err(file, format!("{at}.weir"), format!("{w} is not an object"), fix));
            };
            if let Some(k) = fields.keys().find(|k| *k != "discharge_coefficient") {
                return Err(err(file, format!("{at}.weir.{k}"), "is not a field of weir", fix));
            }
            let cd = match fields.get("discharge_coefficient") {
                None => DEFAULT_DISCHARGE_COEFFICIENT,
                Some(Value::Number(x))
                    if x.as_f64().is_some_and(crate::interaction::weir::takes_discharge_coefficient) =>
                {
                    x.as_f64().unwrap_or(DEFAULT_DISCHARGE_COEFFICIENT)
                }
                Some(other) => {
                    return Err(err(
                        file,
                        format!("{at}.weir.discharge_coefficient"),
                        format!("{other} is not a discharge coefficient"),
                        fix,
                    ));
                }
            };
            Ok(Outflow::Weir { discharge_coefficient: cd })
        }
        Some(other) => Err(err(file, at, format!("{other} is not an outflow"), fix)),
    }
}

/// A vessel's `surface` field.
fn surface_mode(file: &Path, at: &str, v: Option<&Value>) -> Result<crate::swing::SurfaceMode, InputError> {
    use crate::swing::SurfaceMode;
    let fix = "give \"level\", \"quasi-static\", or {\"swinging\": {\"frequency_hz\": \"auto\" or Hz > 0, \"damping\": ζ ≥ 0}}";
    match v {
        None => Ok(SurfaceMode::Level),
        Some(Value::String(s)) if s == "level" => Ok(SurfaceMode::Level),
        Some(Value::String(s)) if s == "quasi-static" => Ok(SurfaceMode::QuasiStatic),
        Some(Value::Object(o)) if o.len() == 1 && o.contains_key("swinging") => {
            let sw = &o["swinging"];
            let frequency_hz = match sw.get("frequency_hz") {
                None => None,
                Some(Value::String(a)) if a == "auto" => None,
                Some(Value::Number(x)) if x.as_f64().is_some_and(|f| f > 0.0 && f.is_finite() && f < 1e6) => x.as_f64(),
                Some(other) => {
                    return Err(err(
                        file,
                        format!("{at}.swinging.frequency_hz"),
                        format!("{other} is not a frequency"),
                        fix,
                    ));
                }
            };
            let damping = match sw.get("damping") {
                Some(Value::Number(x)) if x.as_f64().is_some_and(|z| (0.0..=1e3).contains(&z)) => {
                    x.as_f64().unwrap_or(0.0)
                }
                Some(other) => {
                    return Err(err(
                        file,
                        format!("{at}.swinging.damping"),
                        format!("{other} is not a damping ratio"),
                        fix,
                    ));
                }
                None => return Err(err(file, format!("{at}.swinging.damping"), "is missing", fix)),
            };
            if let Some(k) = sw.as_object().and_then(|m| m.keys().find(|k| *k != "frequency_hz" && *k != "damping")) {
                return Err(err(file, format!("{at}.swinging.{k}"), "is not a field of swinging", fix));
            }
            Ok(SurfaceMode::Swinging { frequency_hz, damping })
        }
        Some(other) => Err(err(file, at, format!("{other} is not a surface"), fix)),
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFaucet {
    id: String,
    position: [f64; 3],
    #[serde(default)]
    velocity: [f64; 3],
    rate_cc_per_s: f64,
    #[serde(default)]
    start: f64,
    #[serde(default = "forever")]
    stop: f64,
}

fn forever() -> f64 {
    f64::INFINITY
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    #[serde(default)]
    t: Option<f64>,
    center: [f64; 3],
    #[serde(default)]
    theta: f64,
    #[serde(default)]
    phi: f64,
    #[serde(default)]
    psi: f64,
}

fn err(file: &Path, at: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> InputError {
    InputError::new(Some(file), at, problem, fix)
}

fn finite(file: &Path, at: &str, x: f64, limit: f64) -> Result<f64, InputError> {
    if x.is_finite() && x.abs() <= limit {
        Ok(x)
    } else {
        Err(err(
            file,
            at,
            format!("{} is not a usable number", num(x)),
            format!("give a finite number within ±{limit:e}"),
        ))
    }
}

fn vec3(file: &Path, at: &str, v: [f64; 3]) -> Result<DVec3, InputError> {
    for (k, x) in v.iter().enumerate() {
        finite(file, &format!("{at}[{k}]"), *x, 1e9)?;
    }
    Ok(DVec3::from_array(v))
}

fn pose_of(file: &Path, at: &str, raw: &RawPose) -> Result<Pose, InputError> {
    let center = vec3(file, &format!("{at}.center"), raw.center)?;
    let angle = |name: &str, x: f64| finite(file, &format!("{at}.{name}"), x, 1e6).map(f64::to_radians);
    let tilt = Tilt { theta: angle("theta", raw.theta)?, phi: angle("phi", raw.phi)? };
    let psi = angle("psi", raw.psi)?;
    Ok(Pose { center, rotation: tilt::rotation(tilt, psi) })
}

/// The fix for a frame count out of range, with what it would cost.
pub fn frames_fix(frames: u64) -> String {
    format!(
        "give 0..={MAX_FRAMES} frames ({frames} frames would record about {} at ~{} per frame)",
        human(frames as f64 * RECORDING_BYTES_PER_FRAME),
        human(RECORDING_BYTES_PER_FRAME)
    )
}

/// Bytes as B, KB, MB, GB, TB.
fn human(bytes: f64) -> String {
    let units = ["B", "KB", "MB", "GB", "TB", "PB"];
    let mut x = bytes;
    let mut k = 0;
    while x >= 1000.0 && k + 1 < units.len() {
        x /= 1000.0;
        k += 1;
    }
    if k + 1 == units.len() && x >= 1000.0 { format!("{bytes:.1e} B") } else { format!("{x:.1} {}", units[k]) }
}

/// How long a particle leaving height `y` (cm) upward at `vy` (cm/s) flies before it falls
/// below `drain` under gravity `g` (cm/s² down); `limit` when it never does.
fn flight_time(y: f64, vy: f64, g: f64, drain: f64, limit: f64) -> f64 {
    if !(g > 0.0) {
        return limit;
    }
    let disc = vy * vy + 2.0 * g * (y - drain).max(0.0);
    ((vy + disc.sqrt()) / g).min(limit)
}

/// Load and validate a session file; vessel shapes and CSVs are read relative to its folder.
pub fn load(path: &Path) -> Result<Session, InputError> {
    let raw = read(path)?;
    let _ = raw.description;
    let dir = path.parent().unwrap_or(Path::new("."));
    let c = constants(path, &raw)?;
    let name = raw.name.unwrap_or_else(|| path.file_stem().and_then(|s| s.to_str()).unwrap_or("session").to_string());
    if raw.vessels.is_empty() && raw.faucets.is_empty() {
        return Err(err(path, "vessels", "the session has no vessels and no faucets", "add at least one vessel"));
    }
    let mut vessels: Vec<SessionVessel> = Vec::new();
    let mut warnings = Vec::new();
    let mut shapes = Vec::new();
    for (i, rv) in raw.vessels.iter().enumerate() {
        let at = format!("vessels[{i}]");
        if rv.id.is_empty() || vessels.iter().any(|v| v.id == rv.id) {
            return Err(err(
                path,
                format!("{at}.id"),
                format!("id `{}` is empty or used twice", rv.id),
                "give every vessel its own id",
            ));
        }
        let (v, shape_warnings) = vessel(path, dir, &at, rv, &mut shapes)?;
        warnings.extend(shape_warnings.iter().map(|w| format!("{}: {w}", rv.id)));
        vessels.push(v);
    }
    let faucets: Vec<Faucet> =
        raw.faucets.iter().enumerate().map(|(i, rf)| faucet(path, i, rf, c.exchange_rate)).collect::<Result<_, _>>()?;
    let frames = raw.frames as u64;
    within_particle_budget(path, &c, frames, &faucets, &vessels)?;
    let ids: Vec<String> = vessels.iter().map(|v| v.id.clone()).collect();
    let expect = super::expect::validate(raw.expect, &ids, path)?;
    Ok(Session {
        name,
        path: path.to_path_buf(),
        expect,
        frame_rate: c.frame_rate,
        frames,
        exchange_rate: c.exchange_rate,
        gravity: c.gravity,
        drain_height: c.drain_height,
        vessels,
        faucets,
        warnings,
    })
}

/// The file read and parsed (its fields typed, not yet validated).
fn read(path: &Path) -> Result<RawSession, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        err(
            path,
            "",
            format!("cannot read the session file: {e}"),
            "give the path of a session .json (see recordings/)",
        )
    })?;
    if text.trim().is_empty() {
        return Err(err(path, "", "the file is empty", "write a session JSON object (see README.md)"));
    }
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        let at = if at == "." { String::new() } else { at };
        err(path, at, e.into_inner().to_string(), "see the session file format in README.md")
    })
}

/// A session's constants, validated.
struct Constants {
    frame_rate: f64,
    exchange_rate: f64,
    gravity: f64,
    drain_height: f64,
}

/// The frame rate, frame count, exchange rate, gravity and drain height, each in its range.
fn constants(path: &Path, raw: &RawSession) -> Result<Constants, InputError> {
    let frame_rate = raw.frame_rate;
    if !(frame_rate > 0.0 && frame_rate <= 1e6) {
        return Err(err(
            path,
            "frame_rate",
            format!("{} is not a frame rate", num(frame_rate)),
            "give frames per second in (0, 1e6]",
        ));
    }
    if raw.frames < 0 || raw.frames as u64 > MAX_FRAMES {
        return Err(err(
            path,
            "frames",
            format!("{} frames is out of range", raw.frames),
            frames_fix(raw.frames.max(0) as u64),
        ));
    }
    let exchange_rate = raw.exchange_rate;
    if !(exchange_rate > 0.0 && exchange_rate <= 1e6) {
        return Err(err(
            path,
            "exchange_rate",
            format!("{} is not a particle count per cc", num(exchange_rate)),
            "give N in (0, 1e6] particles per cc (the paper uses 10)",
        ));
    }
    let gravity = finite(path, "gravity", raw.gravity, 1e7)?;
    let drain_height = finite(path, "drain_height", raw.drain_height, 1e9)?;
    Ok(Constants { frame_rate, exchange_rate, gravity, drain_height })
}

/// Shape files read so far: the vessels loaded from one share its geometry (and its warnings).
type Shapes = Vec<(PathBuf, std::sync::Arc<crate::vessel::Vessel>, Vec<String>)>;

/// Vessel `at` of the file: its shape, pose stream, surface, outflow and initial volume.
fn vessel(
    path: &Path,
    dir: &Path,
    at: &str,
    rv: &RawVessel,
    shapes: &mut Shapes,
) -> Result<(SessionVessel, Vec<String>), InputError> {
    let shape_path = dir.join(&rv.shape);
    let (vessel, shape_warnings) = shape(path, at, &shape_path, shapes)?;
    let mut track = track(path, dir, &format!("{at}.pose"), &rv.pose)?;
    let surface = surface_mode(path, &format!("{at}.surface"), rv.surface.as_ref())?;
    let outflow = outflow(path, &format!("{at}.outflow"), rv.outflow.as_ref())?;
    interpolation(path, at, rv.interpolation.as_deref(), &mut track)?;
    let smoothing_s = smoothing(path, at, rv.smoothing_s)?;
    let volume = initial_volume(path, at, rv.volume.as_ref(), &vessel, &track)?;
    let v =
        SessionVessel { id: rv.id.clone(), shape: shape_path, vessel, volume, track, surface, smoothing_s, outflow };
    Ok((v, shape_warnings))
}

/// The shape at `shape_path`, read once: a compound vessel, or else a convex one.
fn shape(
    path: &Path,
    at: &str,
    shape_path: &Path,
    shapes: &mut Shapes,
) -> Result<(std::sync::Arc<crate::vessel::Vessel>, Vec<String>), InputError> {
    if let Some((_, v, w)) = shapes.iter().find(|(p, ..)| p == shape_path) {
        return Ok((std::sync::Arc::clone(v), w.clone()));
    }
    let l = crate::vessel::file::load_compound(shape_path)
        .map(|c| {
            c.map(|c| crate::vessel::file::LoadedVessel {
                vessel: c.vessel,
                path: shape_path.to_path_buf(),
                warnings: c.warnings,
                mesh: c.mesh,
            })
        })
        .and_then(|c| c.map_or_else(|| crate::vessel::file::load(shape_path), Ok))
        .map_err(|e| InputError {
            location: format!(
                "{at}.shape → {}{}",
                e.file.as_ref().map(|f| f.display().to_string()).unwrap_or_default(),
                if e.location.is_empty() { String::new() } else { format!(": {}", e.location) }
            ),
            file: Some(path.to_path_buf()),
            ..e
        })?;
    let v = std::sync::Arc::new(l.vessel);
    shapes.push((shape_path.to_path_buf(), std::sync::Arc::clone(&v), l.warnings.clone()));
    Ok((v, l.warnings))
}

/// `interpolation`: linear (the default) or, for scripted keyframes, a cubic spline through the centres.
fn interpolation(path: &Path, at: &str, interpolation: Option<&str>, track: &mut PoseTrack) -> Result<(), InputError> {
    match interpolation {
        None | Some("linear") => {}
        Some("cubic") if track.source == PoseSource::Scripted => {
            let centres: Vec<DVec3> = track.poses.iter().map(|p| p.center).collect();
            track.spline = Some(std::sync::Arc::new(crate::pose::spline::Spline::new(&track.times, &centres)));
        }
        Some("cubic") => {
            return Err(err(
                path,
                format!("{at}.interpolation"),
                "cubic interpolation is for scripted keyframes",
                "drop it: a recorded stream is smoothed (smoothing_s), a fixed pose does not move",
            ));
        }
        Some(other) => {
            return Err(err(
                path,
                format!("{at}.interpolation"),
                format!("`{other}` is not an interpolation"),
                "give \"linear\" or \"cubic\"",
            ));
        }
    }
    Ok(())
}

/// `smoothing_s`: the window for a recorded stream's acceleration, s.
fn smoothing(path: &Path, at: &str, smoothing_s: Option<f64>) -> Result<f64, InputError> {
    Ok(match smoothing_s {
        None => crate::swing::DEFAULT_SMOOTHING_S,
        Some(w) if w > 0.0 && w.is_finite() && w <= 60.0 => w,
        Some(w) => {
            return Err(err(
                path,
                format!("{at}.smoothing_s"),
                format!("{} s is not a window", num(w)),
                "give a window in (0, 60] s",
            ));
        }
    })
}

/// `volume`: cc at t = 0 (≥ 0), or "full" for Vm at the first pose.
fn initial_volume(
    path: &Path,
    at: &str,
    value: Option<&Value>,
    vessel: &crate::vessel::Vessel,
    track: &PoseTrack,
) -> Result<f64, InputError> {
    let vat = format!("{at}.volume");
    let volume = match value {
        None => 0.0,
        Some(Value::String(w)) if w == "full" => vessel.max_volume_at(track.at(0.0).rotation),
        Some(Value::Number(x)) => finite(path, &vat, x.as_f64().unwrap_or(f64::NAN), 1e30)?,
        Some(other) => {
            return Err(err(
                path,
                vat,
                format!("{other} is not a volume"),
                "give the initial liquid volume in cc (≥ 0), or \"full\" for Vm at the first pose",
            ));
        }
    };
    if volume < 0.0 {
        return Err(err(
            path,
            format!("{at}.volume"),
            format!("{} cc is negative", num(volume)),
            "give the initial liquid volume ≥ 0 cc",
        ));
    }
    Ok(volume)
}

/// Faucet `i`: its rate (within the particles decant steps), times, position and velocity.
fn faucet(path: &Path, i: usize, rf: &RawFaucet, exchange_rate: f64) -> Result<Faucet, InputError> {
    let at = format!("faucets[{i}]");
    let rate = finite(path, &format!("{at}.rate_cc_per_s"), rf.rate_cc_per_s, 1e12)?;
    if rate < 0.0 {
        return Err(err(
            path,
            format!("{at}.rate_cc_per_s"),
            format!("{} is negative", num(rate)),
            "give a flow ≥ 0 cc/s",
        ));
    }
    if rate * exchange_rate > MAX_PARTICLE_RATE {
        return Err(err(
            path,
            format!("{at}.rate_cc_per_s"),
            format!(
                "{rate} cc/s × {exchange_rate} particles/cc = {:.3e} particles/s is more than decant steps ({MAX_PARTICLE_RATE:e}/s; each particle takes 56 bytes)",
                rate * exchange_rate
            ),
            "lower the rate or the exchange_rate",
        ));
    }
    let start = finite(path, &format!("{at}.start"), rf.start, 1e9)?;
    let stop = if rf.stop.is_infinite() { f64::INFINITY } else { finite(path, &format!("{at}.stop"), rf.stop, 1e9)? };
    if stop < start {
        return Err(err(
            path,
            format!("{at}.stop"),
            format!("stop {stop} s is before start {start} s"),
            "give stop ≥ start",
        ));
    }
    Ok(Faucet {
        id: rf.id.clone(),
        position: vec3(path, &format!("{at}.position"), rf.position)?,
        velocity: vec3(path, &format!("{at}.velocity"), rf.velocity)?,
        rate,
        start,
        stop,
    })
}

/// Refuse up front what could not be held: the particles the faucets keep in flight at once,
/// and an initial volume so far above Vm that spilling it at once would exceed them.
fn within_particle_budget(
    path: &Path,
    c: &Constants,
    frames: u64,
    faucets: &[Faucet],
    vessels: &[SessionVessel],
) -> Result<(), InputError> {
    let Constants { frame_rate, exchange_rate, gravity, drain_height } = *c;
    let duration = frames as f64 / frame_rate;
    let mut peak = 0.0;
    for (i, f) in faucets.iter().enumerate() {
        let emitting = (f.stop.min(duration) - f.start).max(0.0);
        peak += f.rate
            * exchange_rate
            * emitting.min(flight_time(f.position.y, f.velocity.y, gravity, drain_height, duration));
        if peak > MAX_PARTICLES {
            return Err(err(
                path,
                format!("faucets[{i}].rate_cc_per_s"),
                format!(
                    "the faucets would keep about {peak:.2e} particles in flight at once, {} at {PARTICLE_BYTES} bytes each (decant holds at most {MAX_PARTICLES:e})",
                    human(peak * PARTICLE_BYTES)
                ),
                "lower the rate or the exchange_rate, raise the drain_height, or shorten the faucet's start..stop",
            ));
        }
    }
    for (i, v) in vessels.iter().enumerate() {
        let vm = v.vessel.oriented(v.track.at(0.0).rotation).max_volume();
        let burst = (v.volume - vm).max(0.0) * exchange_rate;
        if burst > MAX_PARTICLES {
            return Err(err(
                path,
                format!("vessels[{i}].volume"),
                format!(
                    "{} cc is {:.3e} cc above Vm ({vm:.3} cc at the first pose): spilling it at once makes {burst:.2e} particles, {}",
                    num(v.volume),
                    v.volume - vm,
                    human(burst * PARTICLE_BYTES)
                ),
                format!("give at most Vm + {:.3e} cc, or \"full\"", MAX_PARTICLES / exchange_rate),
            ));
        }
    }
    Ok(())
}

/// A `pose` value: one object (fixed), an array of keyframes (scripted), or a CSV path (recorded).
fn track(file: &Path, dir: &Path, at: &str, value: &Value) -> Result<PoseTrack, InputError> {
    let parse = |v: &Value, at: &str| -> Result<RawPose, InputError> {
        serde_path_to_error::deserialize(v).map_err(|e| {
            let sub = e.path().to_string();
            let loc = if sub == "." { at.to_string() } else { format!("{at}.{sub}") };
            err(file, loc, e.into_inner().to_string(), "a pose is {\"center\": [x, y, z], \"theta\": deg, \"phi\": deg, \"psi\": deg} (keyframes add \"t\": s)")
        })
    };
    match value {
        Value::Object(_) => {
            let raw = parse(value, at)?;
            if raw.t.is_some() {
                return Err(err(
                    file,
                    format!("{at}.t"),
                    "a fixed pose has no time",
                    "drop `t`, or make the pose an array of keyframes",
                ));
            }
            Ok(PoseTrack {
                times: vec![0.0],
                poses: vec![pose_of(file, at, &raw)?],
                source: PoseSource::Fixed,
                spline: None,
            })
        }
        Value::Array(keys) => {
            if keys.is_empty() {
                return Err(err(file, at, "no keyframes", "give at least one keyframe"));
            }
            let (mut times, mut poses) = (Vec::new(), Vec::new());
            for (k, key) in keys.iter().enumerate() {
                let kat = format!("{at}[{k}]");
                let raw = parse(key, &kat)?;
                let t = raw.t.ok_or_else(|| {
                    err(file, format!("{kat}.t"), "is missing", "give every keyframe its time t in s")
                })?;
                let t = finite(file, &format!("{kat}.t"), t, 1e9)?;
                if let Some(&last) = times.last()
                    && t <= last
                {
                    return Err(err(
                        file,
                        format!("{kat}.t"),
                        format!("{t} s is not after the previous key ({last} s)"),
                        "list keyframes in increasing time",
                    ));
                }
                times.push(t);
                poses.push(pose_of(file, &kat, &raw)?);
            }
            Ok(PoseTrack { times, poses, source: PoseSource::Scripted, spline: None })
        }
        Value::String(csv) => recorded(&dir.join(csv)).map_err(|e| {
            let csv = e.file.as_ref().map(|f| f.display().to_string()).unwrap_or_default();
            let loc = if e.location.is_empty() { String::new() } else { format!(": {}", e.location) };
            InputError { file: Some(file.to_path_buf()), location: format!("{at} → {csv}{loc}"), ..e }
        }),
        _ => Err(err(
            file,
            at,
            "is neither a pose object, an array of keyframes, nor a CSV path",
            "see the session file format in README.md",
        )),
    }
}

/// A recorded pose CSV: header `t,x,y,z,theta,phi,psi` (degrees) or `t,x,y,z,qw,qx,qy,qz`.
pub fn recorded(path: &Path) -> Result<PoseTrack, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        err(path, "", format!("cannot read the pose CSV: {e}"), "give a CSV path relative to the session file")
    })?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) =
        lines.next().ok_or_else(|| err(path, "", "the CSV is empty", "start with the header t,x,y,z,theta,phi,psi"))?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let euler = cols == ["t", "x", "y", "z", "theta", "phi", "psi"];
    let quat = cols == ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    if !euler && !quat {
        return Err(err(
            path,
            "line 1",
            format!("unexpected header `{header}`"),
            "use `t,x,y,z,theta,phi,psi` (degrees) or `t,x,y,z,qw,qx,qy,qz`",
        ));
    }
    let (mut times, mut poses): (Vec<f64>, Vec<Pose>) = (Vec::new(), Vec::new());
    for (n, line) in lines {
        let at = format!("line {}", n + 1);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(err(
                path,
                &at,
                format!("{} fields, the header has {}", fields.len(), cols.len()),
                format!("write {} comma-separated numbers", cols.len()),
            ));
        }
        let mut x = Vec::with_capacity(fields.len());
        for (f, name) in fields.iter().zip(&cols) {
            let v: f64 = f
                .parse()
                .map_err(|_| err(path, &at, format!("`{name}` is `{f}`, not a number"), "write decimal numbers"))?;
            if !v.is_finite() || v.abs() > 1e9 {
                return Err(err(path, &at, format!("`{name}` is {v}"), "give finite numbers (within ±1e9)"));
            }
            x.push(v);
        }
        if let Some(&last) = times.last()
            && x[0] <= last
        {
            return Err(err(
                path,
                &at,
                format!("t = {} s is not after the previous sample ({last} s)", x[0]),
                "samples must be in increasing time",
            ));
        }
        let center = DVec3::new(x[1], x[2], x[3]);
        let rotation = if euler {
            tilt::rotation(Tilt::from_degrees(x[4], x[5]), x[6].to_radians())
        } else {
            let q = DQuat::from_xyzw(x[5], x[6], x[7], x[4]);
            if q.length() < 1e-6 {
                return Err(err(path, &at, "the quaternion is zero", "give a unit quaternion qw,qx,qy,qz"));
            }
            q.normalize()
        };
        times.push(x[0]);
        poses.push(Pose { center, rotation });
    }
    if times.is_empty() {
        return Err(err(path, "", "the CSV has a header but no samples", "add at least one sample row"));
    }
    Ok(PoseTrack { times, poses, source: PoseSource::Recorded(PathBuf::from(path)), spline: None })
}
