//! `decant vessel info` and `decant vessel query`.

use std::io::{BufRead, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::{Error, InputError};
use crate::pose::Tilt;
use crate::tables::{Method, Steps, TiltRange, VesselTables};
use crate::vessel::file::{self, LoadedVessel};

fn load(path: &Path) -> Result<LoadedVessel, Error> {
    let loaded = file::load(path)?;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(loaded)
}

fn write_line(out: &mut impl Write, value: &serde_json::Value) -> Result<bool, Error> {
    match writeln!(out, "{value}").and_then(|_| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(Error::Other(format!("cannot write to stdout: {e}"))),
    }
}

/// `decant vessel info FILE` of a compound vessel: its parts and portals besides the common
/// fields (heights and points relative to C).
fn compound_info(path: &Path, c: &file::LoadedCompound) -> Result<i32, Error> {
    let arr = |v: glam::DVec3| [v.x, v.y, v.z];
    let rel = |v: glam::DVec3| arr(v - c.center);
    let k = &c.compound;
    let portals: Vec<serde_json::Value> = k
        .portals
        .iter()
        .map(|p| {
            json!({ "parts": p.parts, "area": p.area, "normal": arr(p.normal),
                         "polygon": p.polygon.iter().map(|v| rel(*v)).collect::<Vec<_>>() })
        })
        .collect();
    let value = json!({
        "name": c.name,
        "file": path.display().to_string(),
        "center": arr(c.center),
        "radius": c.radius,
        "volume": k.volume,
        "thickness": 0.0,
        "parts": { "count": k.parts.len(), "volumes": k.parts.iter().map(|h| h.volume).collect::<Vec<_>>() },
        "portals": portals,
        "mouth_part": k.mouth_part,
        "mouth": k.mouth.iter().map(|v| rel(*v)).collect::<Vec<_>>(),
        "mouth_normal": arr(k.mouth_normal),
        "upright_max_volume": k.max_volume(glam::DVec3::Y),
        "warnings": c.warnings,
    });
    write_line(&mut std::io::stdout().lock(), &value)?;
    Ok(0)
}

/// One answer of `vessel query` on a compound vessel (levels relative to C).
fn compound_answer(c: &file::LoadedCompound, line: &str) -> Result<serde_json::Value, QueryError> {
    let q = Query::parse(line)?;
    let up = Tilt::from_degrees(q.theta, q.phi).up_in_vessel();
    let k = &c.compound;
    let base = up.dot(c.center);
    let max_volume = k.max_volume(up);
    let head = json!({ "theta": q.theta, "phi": q.phi, "psi": q.psi, "max_volume": max_volume });
    let mut out = match q.asks()? {
        Asks::Height(h) => json!({ "height": h, "volume": k.fill_volume(up, base + h), "clamped": false }),
        Asks::Volume(v) => {
            let s = k.settle(up, v);
            let bodies: Vec<serde_json::Value> = s
                .bodies
                .iter()
                .map(|b| json!({ "volume": b.volume, "height": b.level - base, "parts": b.parts }))
                .collect();
            let height = s.bodies.first().map_or(f64::NAN, |b| b.level - base);
            json!({ "height": height, "volume": s.held(), "bodies": bodies, "spilled": s.spilled, "clamped": s.spilled > 0.0 })
        }
    };
    for (key, v) in head.as_object().into_iter().flatten() {
        out[key] = v.clone();
    }
    Ok(out)
}

/// `decant vessel info FILE`: one JSON object on stdout.
pub fn info(path: &Path) -> Result<i32, Error> {
    if let Some(c) = file::load_compound(path)? {
        return compound_info(path, &c);
    }
    let LoadedVessel { vessel, warnings, .. } = load(path)?;
    let arr = |v: glam::DVec3| [v.x, v.y, v.z];
    let value = json!({
        "name": vessel.name,
        "file": path.display().to_string(),
        "center": arr(vessel.center),
        "radius": vessel.radius,
        "volume": vessel.cavity.volume,
        "outer_volume": vessel.outer.volume,
        "thickness": vessel.thickness,
        "faces": vessel.faces,
        "triangles": vessel.cavity.triangles.len(),
        "vertices": vessel.cavity.vertices.iter().map(|v| arr(*v)).collect::<Vec<_>>(),
        "mouth": vessel.mouth_points().into_iter().map(arr).collect::<Vec<_>>(),
        "mouth_normal": arr(vessel.mouth_normal),
        "upright_max_volume": vessel.at(Tilt::from_degrees(0.0, 0.0)).max_volume(),
        "warnings": warnings,
    });
    write_line(&mut std::io::stdout().lock(), &value)?;
    Ok(0)
}

/// One query line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    theta: f64,
    phi: f64,
    #[serde(default)]
    psi: f64,
    height: Option<f64>,
    volume: Option<f64>,
}

/// What a query asks for: the volume at a level, or the level of a volume.
enum Asks {
    /// `height`, cm relative to C.
    Height(f64),
    /// `volume`, cc.
    Volume(f64),
}

impl Query {
    /// The one of `height` and `volume` given, within range.
    fn asks(&self) -> Result<Asks, QueryError> {
        let field = |s: String| Err(QueryError::Field(s));
        match (self.height, self.volume) {
            (Some(h), None) if h.abs() <= 1e9 => Ok(Asks::Height(h)),
            (None, Some(v)) if (0.0..=1e30).contains(&v) => Ok(Asks::Volume(v)),
            (Some(h), None) => {
                field(format!("`height` is {}: give a height within ±1e9 cm of C", crate::error::num(h)))
            }
            (None, Some(v)) => field(format!("`volume` is {}: give a volume in 0..=1e30 cc", crate::error::num(v))),
            (Some(_), Some(_)) => field("give either `height` or `volume`, not both".into()),
            (None, None) => field("missing `height` or `volume`: give one of them".into()),
        }
    }

    /// Parse a query line, refusing angles that are not finite or beyond ±1e6°.
    fn parse(line: &str) -> Result<Query, QueryError> {
        let q: Query = serde_json::from_str(line)?;
        for (name, x) in [("theta", q.theta), ("phi", q.phi), ("psi", q.psi)] {
            if !x.is_finite() || x.abs() > 1e6 {
                return Err(QueryError::Field(format!(
                    "`{name}` is {}: give an angle in degrees within ±1e6",
                    crate::error::num(x)
                )));
            }
        }
        Ok(q)
    }
}

/// One answer line (vessel frame heights relative to C; `overflow` on world-aligned axes).
#[derive(Debug, Serialize)]
struct Answer {
    theta: f64,
    phi: f64,
    psi: f64,
    height: f64,
    volume: f64,
    area: f64,
    max_volume: f64,
    overflow: [f64; 3],
    outer_volume: f64,
    bottom: f64,
    clamped: bool,
}

/// What a query line asks, or why it cannot be answered.
#[derive(Debug, thiserror::Error)]
enum QueryError {
    /// Not a query object.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// A field out of range, or a wrong combination.
    #[error("{0}")]
    Field(String),
}

fn answer(vessel: &crate::Vessel, tables: Option<&VesselTables>, line: &str) -> Result<Answer, QueryError> {
    let q = Query::parse(line)?;
    let tilt = Tilt::from_degrees(q.theta, q.phi);
    let at = vessel.at(tilt);
    // The functions: exact, or the table (F by the sequential search over the mouth, as the paper).
    let max_volume = tables.map_or_else(|| at.max_volume(), |t| t.cavity.max_volume(tilt));
    let height_of = |v: f64| tables.map_or_else(|| at.height(v), |t| t.cavity.height(tilt, v));
    let (height, clamped) = match q.asks()? {
        Asks::Height(h) => (h, h < at.bottom() || h > at.overflow_height()),
        Asks::Volume(v) => (height_of(v), v > max_volume),
    };
    let (volume, area, outer_volume) = match tables {
        None => {
            let (v, a) = at.volume_and_area(height);
            (v, a, at.outer_volume(height))
        }
        Some(t) => {
            let v = t.cavity.volume(tilt, height);
            (v, t.cavity.area(tilt, height), t.outer.as_ref().map_or(v, |o| o.volume(tilt, height)))
        }
    };
    let f = vessel.overflow_point(tilt, q.psi.to_radians());
    Ok(Answer {
        theta: q.theta,
        phi: q.phi,
        psi: q.psi,
        height,
        volume,
        area,
        max_volume,
        overflow: [f.x, f.y, f.z],
        outer_volume,
        bottom: at.bottom(),
        clamped,
    })
}

/// The hull table's limit for stiff cells in `vessel query --method hull-lut`, cc: one particle
/// at the default exchange rate (10 per cc).
pub const QUERY_TOLERANCE: f64 = 0.1;

/// `decant vessel query FILE`: JSON lines in, JSON lines out; exit code 2 if any line was bad.
/// A table (`paper-lut` or `hull-lut`) covers every tilt; F is the sequential search over the
/// mouth, as in the paper.
pub fn query(path: &Path, method: Method, steps: Steps) -> Result<i32, Error> {
    if let Some(c) = file::load_compound(path)? {
        if method != Method::Exact {
            return Err(InputError::new(
                None,
                "--method",
                "tables do not cover compound vessels yet",
                "query a compound vessel with --method exact",
            )
            .into());
        }
        return answer_lines(|line| compound_answer(&c, line));
    }
    let LoadedVessel { vessel, .. } = load(path)?;
    let tables = match method {
        Method::Exact => None,
        table => {
            Some(VesselTables::build(&vessel, table, steps, TiltRange::ALL, true, QUERY_TOLERANCE).map_err(|e| {
                InputError::new(
                    None,
                    "--dtheta/--dphi/--dh",
                    e.to_string(),
                    "use steps that divide 180°, 360° and 200, e.g. 2.5 2.5 1",
                )
            })?)
        }
    };
    answer_lines(|line| {
        answer(&vessel, tables.as_ref(), line).map(|a| serde_json::to_value(a).expect("answers serialise"))
    })
}

/// Answer each JSON line on stdin with `answer`, one line out per line in, in order; a bad line
/// gets `{"error": "line N: ..."}` and the exit code 2.
fn answer_lines(answer: impl Fn(&str) -> Result<serde_json::Value, QueryError>) -> Result<i32, Error> {
    let stdin = std::io::stdin().lock();
    let mut out = std::io::stdout().lock();
    let mut bad = 0;
    for (n, line) in stdin.lines().enumerate() {
        let line = line.map_err(|e| Error::Other(format!("cannot read stdin: {e}")))?;
        if line.trim().is_empty() {
            continue;
        }
        let value = match answer(&line) {
            Ok(a) => a,
            Err(e) => {
                bad += 1;
                json!({ "error": format!("line {}: {e}", n + 1) })
            }
        };
        if !write_line(&mut out, &value)? {
            break;
        }
    }
    Ok(if bad > 0 { 2 } else { 0 })
}
