//! `decant vessel info`, `decant vessel query` and `decant vessel show`.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::Error;
use crate::input::InputError;
use crate::logging::{self, Sink};
use crate::tables::{Method, Steps, TiltRange, VesselTables};
use crate::tilt::Tilt;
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
        "thickness": k.walls.as_ref().map_or(0.0, |w| w.thickness),
        "outer_volume": k.walls.as_ref().map_or(k.volume, |w| w.volume),
        "outer_volume_bound": k.walls.as_ref().map_or(0.0, |w| w.bound),
        "parts": { "count": k.parts.len(), "volumes": k.parts.iter().map(|h| h.volume).collect::<Vec<_>>() },
        "portals": portals,
        "mouth_part": k.mouth_part,
        "mouth": k.mouth.iter().map(|v| rel(*v)).collect::<Vec<_>>(),
        "mouth_normal": arr(k.mouth_normal),
        "upright_max_volume": k.max_volume(glam::DVec3::Y),
        "warnings": c.warnings,
    });
    let value = with_mesh(value, c.mesh.as_deref(), &k.mouth, k.mouth_normal);
    write_line(&mut std::io::stdout().lock(), &value)?;
    Ok(0)
}

/// `vessel info`'s fields for a vessel read from a mesh: the mouth's area, the repairs, the
/// pieces and their roles, the wall thickness measured, and how the mesh was read. Every vessel
/// gets `mouth_area` and `repairs` (empty for JSON shapes).
fn with_mesh(
    mut value: serde_json::Value,
    mesh: Option<&file::MeshInfo>,
    mouth: &[glam::DVec3],
    normal: glam::DVec3,
) -> serde_json::Value {
    let area = crate::vessel::mesh::cut::vector_area(mouth).dot(normal).abs();
    let o = value.as_object_mut().expect("an object");
    o.insert("mouth_area".into(), json!(area));
    o.insert("repairs".into(), json!(mesh.map_or(Vec::new(), |m| m.cavity.repairs.clone())));
    if let Some(m) = mesh {
        let c = &m.cavity;
        o.insert("pieces".into(), json!(c.pieces));
        o.insert("mesh_volume".into(), json!(c.mesh_volume));
        o.insert(
            "handles".into(),
            json!(
                c.handles
                    .iter()
                    .map(|h| json!({ "triangles": h.triangles, "parts": h.parts.len(), "encloses": h.volume,
                                 "parts_volume": h.parts.iter().map(|p| p.volume).sum::<f64>() }))
                    .collect::<Vec<_>>()
            ),
        );
        o.insert(
            "wall_thickness".into(),
            c.wall.map_or(serde_json::Value::Null, |[lo, hi]| json!({ "least": lo, "largest": hi })),
        );
        o.insert(
            "mesh".into(),
            json!({
                "file": m.spec.mesh.display().to_string(),
                "units": m.spec.frame.units.symbol(),
                "up": m.spec.frame.up_name(),
                "object": m.spec.object,
                "cut": m.spec.mouth.cut,
                "triangles_read": c.read.triangles.len(),
                "vertices_read": c.read.positions.len(),
                "cavity": match &c.shape {
                    crate::vessel::mesh::cavity::Shape::Convex { .. } => "convex".to_string(),
                    crate::vessel::mesh::cavity::Shape::Compound { parts, how, .. } => format!("{} convex {how}", parts.len()),
                },
            }),
        );
    }
    value
}

/// One answer of `vessel query` on a compound vessel (levels relative to C).
fn compound_answer(
    c: &file::LoadedCompound,
    tables: Option<&VesselTables>,
    line: &str,
) -> Result<serde_json::Value, QueryError> {
    let q = Query::parse(line)?;
    let up = Tilt::from_degrees(q.theta, q.phi).up_in_vessel();
    let lut = tables.and_then(|t| t.parts.as_deref()).map(|l| l as &dyn crate::vessel::pockets::PartTable);
    // Exact: in file coordinates; the part tables: in the vessel frame centred on C, as built.
    let (k, base) = match lut {
        Some(_) => (c.centred(), 0.0),
        None => (&c.compound, up.dot(c.center)),
    };
    let max_volume = k.max_volume_by(up, lut);
    let head = json!({ "theta": q.theta, "phi": q.phi, "psi": q.psi, "max_volume": max_volume });
    let mut out = match q.asks()? {
        Asks::Height(h) => {
            let volume = crate::vessel::pockets::fill_below(k, up, base + h, lut).0;
            json!({ "height": h, "volume": volume, "clamped": false })
        }
        Asks::Volume(v) => {
            let s = k.settle_by(up, v, lut);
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
        for w in &c.warnings {
            eprintln!("warning: {}: {w}", path.display());
        }
        return compound_info(path, &c);
    }
    let LoadedVessel { vessel, warnings, mesh, .. } = load(path)?;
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
    let mouth: Vec<glam::DVec3> = vessel.mouth_points().iter().map(|p| *p + vessel.center).collect();
    let value = with_mesh(value, mesh.as_deref(), &mouth, vessel.mouth_normal);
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
                field(format!("`height` is {}: give a height within ±1e9 cm of C", crate::input::num(h)))
            }
            (None, Some(v)) => field(format!("`volume` is {}: give a volume in 0..=1e30 cc", crate::input::num(v))),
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
                    crate::input::num(x)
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
        // A compound vessel's tables: the hull table per part, over every tilt.
        let building = (method != Method::Exact).then(|| {
            crate::run::Progress::spinner(format!(
                "building the {method} part tables of {} over every tilt ({}°×{}°×{}r/100)",
                c.vessel.name, steps.dtheta, steps.dphi, steps.dh
            ))
        });
        let tables = match method {
            Method::Exact => None,
            table => Some(
                VesselTables::build(&c.vessel, table, steps, TiltRange::ALL, false, QUERY_TOLERANCE).map_err(|e| {
                    let fix = match e {
                        crate::tables::TableError::CompoundNeedsHullLut { .. } => "use --method hull-lut or exact",
                        _ => "use steps that divide 180°, 360° and 200, e.g. 2.5 2.5 1",
                    };
                    InputError::new(Some(path), "--method/--dtheta/--dphi/--dh", e.to_string(), fix)
                })?,
            ),
        };
        drop(building);
        if let Some(t) = &tables {
            let exact = t.cavity.exact_fraction();
            if exact > 0.5 {
                eprintln!(
                    "note: {}: {:.0}% of its cells answer exactly (a face level within the cell, or an error \
                     that could pass {} cc: finer steps, e.g. --dtheta 1 --dphi 1 --dh 1, help with the latter)",
                    t.cavity.name(),
                    100.0 * exact,
                    QUERY_TOLERANCE
                );
            }
        }
        return answer_lines(|line| compound_answer(&c, tables.as_ref(), line));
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

/// Options of `decant vessel show`.
#[derive(Debug, clap::Args)]
pub struct ShowArgs {
    /// Vessel file (.json or .obj; a compound vessel too).
    file: PathBuf,
    /// Save the recording to this .rrd file (default: recordings/out/vessel_{name}.rrd).
    #[arg(long, value_name = "FILE.rrd", conflicts_with = "spawn")]
    save: Option<PathBuf>,
    /// Stream to a Rerun viewer started from PATH (falls back to saving the file if there is none).
    #[arg(long)]
    spawn: bool,
    /// φ of the tilt sweep, degrees: the `tilt` timeline tips the vessel from θ = 0° to 180° at it.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    phi: f64,
    /// Pixel size of the Vm map over (θ, φ), degrees (divides 180; e.g. 1, 2.5, 5).
    #[arg(long, default_value_t = 2.5)]
    step: f64,
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// A vessel as the inspector sees it: convex (with its tables) or compound.
enum Shown<'a> {
    Convex(&'a crate::Vessel),
    Compound(&'a file::LoadedCompound),
}

/// Tilt (θ, φ) in degrees within the maps' domain: θ in [−90°, 90°], φ in [−180°, 180°).
fn on_map(tilt: Tilt) -> [f64; 2] {
    let t = Tilt::from_up_in_vessel(tilt.up_in_vessel());
    let phi = (t.phi.to_degrees() + 180.0).rem_euclid(360.0) - 180.0;
    [t.theta.to_degrees(), phi]
}

/// Vm over every tilt: row i at θ = 90° − i·step (both poles), column j at φ = −180° + j·step;
/// each pixel as `vessel query` answers `max_volume` at that tilt.
fn vm_map(shown: &Shown, step: f64) -> logging::inspector::TiltMap {
    use rayon::prelude::*;
    let rows = (180.0 / step).round() as usize + 1;
    let cols = (360.0 / step).round() as usize;
    let theta: Vec<f64> = (0..rows).map(|i| 90.0 - 180.0 * i as f64 / (rows - 1) as f64).collect();
    let phi: Vec<f64> = (0..cols).map(|j| -180.0 + 360.0 * j as f64 / cols as f64).collect();
    let values: Vec<f32> = (0..rows * cols)
        .into_par_iter()
        .map(|k| {
            let tilt = Tilt::from_degrees(theta[k / cols], phi[k % cols]);
            (match shown {
                Shown::Convex(v) => v.at(tilt).max_volume(),
                Shown::Compound(c) => c.compound.max_volume(tilt.up_in_vessel()),
            }) as f32
        })
        .collect();
    let note = match shown {
        Shown::Convex(_) => "Vm(θ, φ) = v(F_y), the most the vessel holds at each tilt, from the exact geometry",
        Shown::Compound(_) => {
            "Vm(θ, φ), the most the compound vessel holds at each tilt filled from its lowest point (every body it forms), from the exact geometry"
        }
    };
    logging::inspector::TiltMap {
        name: "vm".into(),
        title: "Vm (cc) at every tilt".into(),
        theta,
        phi,
        values,
        palette: logging::inspector::Palette::Quantity,
        note: note.into(),
    }
}

/// Levels a table's error is measured at, at one tilt: 32 evenly between the bottom and F_y
/// (mid-steps, off the table's nodes) and F_y itself.
const ERROR_LEVELS: usize = 32;

/// A table's worst |ΔV| over H against exact, at the centre of each of its tilt cells (where its
/// interpolation over tilt errs most): row i at θ = 90° − (i + ½)Δθ, column j at φ = −180° + (j + ½)Δφ.
fn error_map(vessel: &crate::Vessel, method: Method, steps: Steps) -> Result<logging::inspector::TiltMap, Error> {
    use rayon::prelude::*;
    let building = crate::run::Progress::spinner(format!(
        "building the {method} table of {} over every tilt ({}°×{}°×{}r/100) for its error map",
        vessel.name, steps.dtheta, steps.dphi, steps.dh
    ));
    let tables = VesselTables::build(vessel, method, steps, TiltRange::ALL, false, QUERY_TOLERANCE)
        .map_err(|e| Error::Other(format!("{method} table of {}: {e}", vessel.name)))?;
    drop(building);
    let table = tables.cavity.as_ref();
    let rows = (180.0 / steps.dtheta).round() as usize;
    let cols = (360.0 / steps.dphi).round() as usize;
    let theta: Vec<f64> = (0..rows).map(|i| 90.0 - (i as f64 + 0.5) * steps.dtheta).collect();
    let phi: Vec<f64> = (0..cols).map(|j| -180.0 + (j as f64 + 0.5) * steps.dphi).collect();
    let values: Vec<f32> = (0..rows * cols)
        .into_par_iter()
        .map(|k| {
            let tilt = Tilt::from_degrees(theta[k / cols], phi[k % cols]);
            let (exact, at) = (vessel.at(tilt), table.locate(tilt));
            let up = tilt.up_in_vessel();
            // A compound vessel: the liquid filling from the lowest point, over all its parts'
            // heights (its per-part tables sum what every body holds).
            let (lo, hi) = match vessel.compound() {
                Some(c) => c.extent(up),
                None => (exact.bottom(), exact.overflow_height()),
            };
            let exact_volume = |h: f64| match vessel.compound() {
                Some(c) => c.fill_volume(up, h),
                None => exact.volume(h),
            };
            (0..=ERROR_LEVELS)
                .map(|m| {
                    let h =
                        if m == ERROR_LEVELS { hi } else { lo + (hi - lo) * (m as f64 + 0.5) / ERROR_LEVELS as f64 };
                    (table.volume_at(&at, h) - exact_volume(h)).abs()
                })
                .fold(0.0f64, f64::max) as f32
        })
        .collect();
    let name = table.name();
    Ok(logging::inspector::TiltMap {
        name: method.name().into(),
        title: format!("{name}: worst |ΔV| cc"),
        theta,
        phi,
        values,
        palette: logging::inspector::Palette::Error,
        note: format!(
            "the table `vessel query --method {method}` uses ({name}, built over every tilt), its largest |v_table(H) − v_exact(H)| \
             over {} levels H from the bottom to F_y, at the centre of each of its {rows} × {cols} tilt cells{}",
            ERROR_LEVELS + 1,
            match (method, vessel.is_compound()) {
                (Method::HullLut, false) => "; cells it answers exactly (stiff) are 0",
                (_, true) =>
                    "; for a compound vessel from its lowest point over all its parts' heights, stiff cells (a face level) 0",
                _ => "",
            }
        ),
    })
}

/// Levels the functions are drawn at: 121 from −r to r, F_y, and just above F_y (where a convex
/// vessel's A drops to 0).
fn levels(radius: f64, overflow_height: f64) -> Vec<f64> {
    let mut h: Vec<f64> = (0..=120).map(|k| radius * (k as f64 / 60.0 - 1.0)).collect();
    h.extend([overflow_height, overflow_height + 1e-9 * radius]);
    h.sort_by(f64::total_cmp);
    h
}

/// The vessel at tilt θ (whole degrees) of the sweep at φ: pose, fullest surface, F, v(H), A(H).
fn sample(shown: &Shown, radius: f64, theta: i64, phi: f64) -> logging::inspector::TiltSample {
    let tilt = Tilt::from_degrees(theta as f64, phi);
    let up = tilt.up_in_vessel();
    let mut liquid = crate::surface::Body::default();
    let (surface, overflow, max_volume, heights, functions) = match shown {
        Shown::Convex(v) => {
            let at = v.at(tilt);
            let fy = at.overflow_height();
            let heights = levels(radius, fy);
            let f: Vec<(f64, f64)> = heights.iter().map(|&h| at.volume_and_area(h)).collect();
            liquid.add_below(&v.cavity, up, fy, |p| p, false);
            (vec![at.section(fy)], at.overflow_local(), at.max_volume(), heights, f)
        }
        Shown::Compound(c) => {
            let k = c.centred();
            let settled = k.settle(up, f64::MAX);
            for b in &settled.bodies {
                for &p in &b.parts {
                    liquid.add_below(&k.parts[p], up, b.level, |x| x, false);
                }
            }
            let surface = settled
                .bodies
                .iter()
                .flat_map(|b| b.parts.iter().map(|&p| crate::vessel::functions::hull_section(&k.parts[p], up, b.level)))
                .collect();
            let f = k.overflow_point(up);
            let heights = levels(radius, up.dot(f));
            let functions = heights.iter().map(|&h| crate::vessel::pockets::fill_below(k, up, h, None)).collect();
            (surface, f, settled.held(), heights, functions)
        }
    };
    logging::inspector::TiltSample {
        theta,
        phi,
        on_map: on_map(tilt),
        rotation: crate::tilt::rotation(tilt, 0.0),
        surface,
        liquid,
        overflow,
        max_volume,
        overflow_height: up.dot(overflow),
        heights,
        volume: functions.iter().map(|f| f.0).collect(),
        area: functions.iter().map(|f| f.1).collect(),
    }
}

/// A hull as the inspector draws it.
fn mesh(h: &crate::vessel::Hull) -> logging::inspector::Mesh {
    logging::inspector::Mesh {
        vertices: h.vertices.clone(),
        triangles: h.triangles.clone(),
        edges: h.feature_edges().into_iter().map(|[a, b]| [h.vertices[a], h.vertices[b]]).collect(),
    }
}

/// `decant vessel show FILE`: record the vessel's geometry and functions for the viewer.
pub fn show(args: &ShowArgs) -> Result<i32, Error> {
    let path = &args.file;
    if !crate::tables::grid::divides(args.step, 180.0) || !(args.step >= 0.25) {
        return Err(InputError::new(
            None,
            "--step",
            format!("{} does not divide 180° into whole steps (of at least 0.25°)", crate::input::num(args.step)),
            "give a step that divides 180, e.g. 1, 2.5 or 5",
        )
        .into());
    }
    if !args.phi.is_finite() || args.phi.abs() > 1e6 {
        return Err(InputError::new(
            None,
            "--phi",
            format!("{} is not an angle", crate::input::num(args.phi)),
            "give φ in degrees, e.g. 0 or 45",
        )
        .into());
    }
    if let Some(p) = &args.save {
        super::run::check_writable(p, "--save")?;
    }
    let compound = file::load_compound(path)?;
    let convex = match &compound {
        Some(c) => {
            for w in &c.warnings {
                eprintln!("warning: {}: {w}", path.display());
            }
            None
        }
        None => Some(load(path)?),
    };
    let (shown, vessel) = match (&compound, &convex) {
        (Some(c), _) => (Shown::Compound(c), &c.vessel),
        (None, Some(l)) => (Shown::Convex(&l.vessel), &l.vessel),
        (None, None) => unreachable!("one of the two loads"),
    };
    let mut maps = vec![vm_map(&shown, args.step)];
    let no_tables = match shown {
        Shown::Convex(v) => {
            for (method, steps) in [
                (Method::PaperLut, Steps { dtheta: 2.5, dphi: 2.5, dh: 1.0 }),
                (Method::HullLut, Steps { dtheta: 5.0, dphi: 5.0, dh: 2.0 }),
            ] {
                maps.push(error_map(v, method, steps)?);
            }
            None
        }
        Shown::Compound(c) => {
            // Finer than a convex vessel's: at 5° no cell of a bottle's parts meets one particle.
            maps.push(error_map(&c.vessel, Method::HullLut, Steps { dtheta: 2.5, dphi: 2.5, dh: 1.0 })?);
            Some(
                "The paper's table is of a convex cavity's clamped function and does not cover compound vessels; \
                 the hull table does, one table per part on one grid (`vessel query --method hull-lut --dtheta 2.5 \
                 --dphi 2.5 --dh 1`): its map shows the error of the liquid filling from the lowest point."
                    .to_string(),
            )
        }
    };
    let (meshes, portals) = match vessel.compound() {
        Some(k) => (k.parts.iter().map(mesh).collect(), k.portals.iter().map(|p| p.polygon.clone()).collect()),
        None => (vec![mesh(&vessel.outer)], Vec::new()),
    };
    let samples = (0..=180).map(|t| sample(&shown, vessel.radius, t, args.phi)).collect();
    // A mesh vessel: the file as read, in the vessel frame (about C).
    let read = compound.as_ref().and_then(|c| c.mesh.clone()).or_else(|| convex.as_ref().and_then(|l| l.mesh.clone()));
    let source = read.map(|m| {
        let r = &m.cavity.read;
        logging::inspector::Mesh {
            vertices: r.positions.iter().map(|p| *p - vessel.center).collect(),
            triangles: r.triangles.clone(),
            edges: Vec::new(),
        }
    });
    let ins = logging::inspector::Inspection {
        name: vessel.name.clone(),
        file: path.display().to_string(),
        radius: vessel.radius,
        meshes,
        portals,
        source,
        mouth: vessel.mouth_points(),
        capacity: vessel.capacity(),
        maps,
        samples,
        no_tables,
        compound: compound.is_some(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let safe: String =
        vessel.name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    let default_file = || PathBuf::from("recordings/out").join(format!("vessel_{safe}.rrd"));
    let sink = match &args.save {
        Some(p) => Sink::File(p.clone()),
        None if args.spawn && on_path("rerun") => Sink::Spawn,
        None if args.spawn => {
            eprintln!(
                "the Rerun viewer is not on PATH: install it with `pip install rerun-sdk==0.36.3`; saving to {} instead",
                default_file().display()
            );
            Sink::File(default_file())
        }
        None => Sink::File(default_file()),
    };
    if let Some(p) = logging::inspector::record(&sink, &ins)? {
        eprintln!("recording: {}", p.display());
    }
    Ok(0)
}
