//! Vessel files: JSON (vertex form or `generate` form) and Wavefront OBJ, validated into a [`Vessel`].

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::Deserialize;

use super::Vessel;
use super::shapes::Generate;
use crate::error::InputError;

/// A vessel as loaded from a file, with the warnings loading produced.
#[derive(Clone, Debug)]
pub struct LoadedVessel {
    /// The validated vessel.
    pub vessel: Vessel,
    /// Where it came from.
    pub path: PathBuf,
    /// Non-fatal findings (e.g. a non-convex mesh replaced by its hull, with the volume difference).
    pub warnings: Vec<String>,
}

/// The JSON vessel file as written (validated into a [`Vessel`] by [`load`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVessel {
    name: Option<String>,
    description: Option<String>,
    vertices: Option<Vec<[f64; 3]>>,
    mouth: Option<Vec<usize>>,
    generate: Option<Generate>,
    #[serde(default)]
    thickness: f64,
}

/// Load and validate a vessel file (`.json` or `.obj`).
pub fn load(path: &Path) -> Result<LoadedVessel, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            Some(path),
            "",
            format!("cannot read the vessel file: {e}"),
            "give the path of a .json or .obj vessel file",
        )
    })?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("vessel").to_string();
    if ext == "json" && is_compound(&text) {
        return Err(InputError::new(
            Some(path),
            "parts",
            "this needs a convex vessel, and this file is a compound one (parts, or a lathe)",
            "sessions, `decant vessel info` and `decant vessel query` take compound vessels; tables and their reports are for convex ones",
        ));
    }
    let (vessel, warnings) = match ext.as_str() {
        "json" => from_json(&text, &stem),
        "obj" => from_obj(&text, &stem),
        _ => Err(InputError::new(
            None,
            "",
            format!("unknown vessel format `.{ext}`"),
            "use a .json vessel file or a Wavefront .obj mesh",
        )),
    }
    .map_err(|mut e| {
        e.file = Some(path.to_path_buf());
        e
    })?;
    Ok(LoadedVessel { vessel, path: path.to_path_buf(), warnings })
}

fn build(name: &str, points: &[DVec3], mouth: &[usize], thickness: f64) -> Result<(Vessel, Vec<String>), InputError> {
    Vessel::build(name, points, mouth, thickness).map_err(|e| InputError::new(None, e.field, e.problem, e.fix))
}

/// A vessel file's JSON read strictly into `T`; an error names the field at fault.
fn strict<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, InputError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let location = if path == "." { String::new() } else { path };
        InputError::new(None, location, e.into_inner().to_string(), "see the vessel file format in README.md")
    })
}

/// Parse a JSON vessel (file name added by the caller).
pub fn from_json(text: &str, default_name: &str) -> Result<(Vessel, Vec<String>), InputError> {
    if text.trim().is_empty() {
        return Err(InputError::new(
            None,
            "",
            "the file is empty",
            "write a JSON object with `vertices` and `mouth`, or `generate`",
        ));
    }
    let raw: RawVessel = strict(text)?;
    let _ = raw.description;
    let name = raw.name.unwrap_or_else(|| default_name.to_string());
    let (points, mouth) = match (raw.vertices, raw.mouth, raw.generate) {
        (Some(v), Some(m), None) => (v.into_iter().map(DVec3::from_array).collect::<Vec<_>>(), m),
        (None, None, Some(g)) => {
            g.validate().map_err(|(field, problem, fix)| InputError::new(None, field, problem, fix))?;
            g.points()
        }
        (Some(_), None, None) => {
            return Err(InputError::new(
                None,
                "mouth",
                "is missing",
                "list the indices of the mouth polygon's vertices",
            ));
        }
        (None, Some(_), None) => {
            return Err(InputError::new(
                None,
                "vertices",
                "is missing",
                "list the vessel's vertices as [x, y, z] in cm",
            ));
        }
        (None, None, None) => {
            return Err(InputError::new(
                None,
                "vertices",
                "is missing",
                "give `vertices` and `mouth`, or a `generate` shape",
            ));
        }
        (_, _, Some(_)) => {
            return Err(InputError::new(
                None,
                "generate",
                "cannot be combined with `vertices`/`mouth`",
                "give either `vertices` and `mouth`, or `generate`",
            ));
        }
    };
    build(&name, &points, &mouth, raw.thickness)
}

/// Parse a Wavefront OBJ mesh: its convex hull is the cavity and its one open boundary loop the mouth.
pub fn from_obj(text: &str, name: &str) -> Result<(Vessel, Vec<String>), InputError> {
    let (points, faces) = parse_obj(text)?;
    let mouth = boundary_loop(&faces)?;
    let (vessel, mut warnings) = build(name, &points, &mouth, 0.0)?;
    let mesh_volume = closed_volume(&points, &faces, &mouth);
    let diff = vessel.cavity.volume - mesh_volume;
    if diff.abs() > 1e-6 * vessel.cavity.volume {
        let why = match super::slabs::slabs(&points, &faces, &mouth, mesh_volume) {
            Ok(_) => "a session or `vessel info` cuts it into exact slabs; this command takes its hull".to_string(),
            Err(e) => format!("it cannot be cut into exact convex slabs: {e}"),
        };
        warnings.push(format!(
            "the mesh is not convex: its hull holds {:.6} cc, the mesh {:.6} cc (difference {:.6} cc); decant uses the hull ({why})",
            vessel.cavity.volume, mesh_volume, diff
        ));
    }
    Ok((vessel, warnings))
}

/// A concave OBJ mesh cut into exact slabs ([`super::slabs`]): `Ok(None)` for a convex mesh, or
/// one that cannot be cut exactly (then the convex path takes its hull, with a warning).
fn compound_from_obj(text: &str, name: &str) -> Result<Option<LoadedCompound>, InputError> {
    let (points, faces) = parse_obj(text)?;
    let mouth = boundary_loop(&faces)?;
    let Ok((hull, _)) = super::hull::convex_hull(&points) else { return Ok(None) };
    let mesh_volume = closed_volume(&points, &faces, &mouth);
    if (hull.volume - mesh_volume).abs() <= 1e-6 * hull.volume {
        return Ok(None);
    }
    let Ok((parts, mouth)) = super::slabs::slabs(&points, &faces, &mouth, mesh_volume) else { return Ok(None) };
    let shape = |e: super::ShapeError| InputError::new(None, e.field, e.problem, e.fix);
    let last = parts.len() - 1;
    let compound = super::compound::Compound::build(&parts, last, &mouth).map_err(shape)?;
    let vessel = Vessel::from_compound(name, &parts, last, &mouth, &compound).map_err(shape)?;
    let warning = format!(
        "the mesh is not convex: cut into {} exact convex slabs along its mouth's axis (they hold {:.6} cc, the mesh {:.6} cc; its hull would hold {:.6} cc)",
        parts.len(),
        compound.volume,
        mesh_volume,
        hull.volume
    );
    Ok(Some(LoadedCompound {
        name: name.to_string(),
        compound,
        center: vessel.center,
        radius: vessel.radius,
        vessel,
        warnings: vec![warning],
    }))
}

/// The vertices and polygon faces of a Wavefront OBJ (other statements are ignored).
fn parse_obj(text: &str) -> Result<(Vec<DVec3>, Vec<Vec<usize>>), InputError> {
    let mut points: Vec<DVec3> = Vec::new();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let at = format!("line {}", n + 1);
        let line = line.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let mut xyz = [0.0; 3];
                for c in &mut xyz {
                    let w = words.next().ok_or_else(|| {
                        InputError::new(
                            None,
                            &at,
                            format!("`{line}` has fewer than 3 coordinates"),
                            "write `v x y z` in cm",
                        )
                    })?;
                    *c = w.parse::<f64>().map_err(|_| {
                        InputError::new(
                            None,
                            &at,
                            format!("`{w}` is not a number"),
                            "write `v x y z` with decimal numbers",
                        )
                    })?;
                    if !c.is_finite() {
                        return Err(InputError::new(
                            None,
                            &at,
                            format!("`{w}` is not a finite number"),
                            "give finite coordinates in cm",
                        ));
                    }
                }
                points.push(DVec3::from_array(xyz));
            }
            Some("f") => {
                let mut face = Vec::new();
                for w in words {
                    let first = w.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|_| {
                        InputError::new(
                            None,
                            &at,
                            format!("`{w}` is not a vertex index"),
                            "write `f i j k` with 1-based vertex indices",
                        )
                    })?;
                    let nv = points.len() as i64;
                    let idx = if i > 0 { i - 1 } else { nv + i };
                    if i == 0 || idx < 0 || idx >= nv {
                        return Err(InputError::new(
                            None,
                            &at,
                            format!("vertex index {i} is out of range: {nv} vertices are defined so far"),
                            "use 1..=N, or -N..=-1 counting back",
                        ));
                    }
                    face.push(idx as usize);
                }
                if face.len() < 3 {
                    return Err(InputError::new(None, &at, "a face needs at least 3 vertices", "write `f i j k ...`"));
                }
                faces.push(face);
            }
            _ => {} // comments, vt, vn, o, g, s, usemtl, mtllib: not needed for a hull
        }
    }
    if points.is_empty() || faces.is_empty() {
        return Err(InputError::new(
            None,
            "",
            "the mesh has no vertices or no faces",
            "export an open mesh (the vessel without its mouth face) as OBJ",
        ));
    }
    Ok((points, faces))
}

/// The mesh's single open boundary loop, walked along its faces' edge direction.
fn boundary_loop(faces: &[Vec<usize>]) -> Result<Vec<usize>, InputError> {
    let mut count: HashMap<(usize, usize), i32> = HashMap::new();
    for f in faces {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut next: HashMap<usize, usize> = HashMap::new();
    for f in faces {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            if count[&(a.min(b), a.max(b))] == 1 && next.insert(a, b).is_some() {
                return Err(InputError::new(
                    None,
                    "faces",
                    format!("the open boundary touches vertex {} twice", a + 1),
                    "the mesh's open edges must form one simple loop (the mouth)",
                ));
            }
        }
    }
    if next.is_empty() {
        return Err(InputError::new(
            None,
            "faces",
            "the mesh is closed: it has no open edge loop for a mouth",
            "leave the mouth face out of the mesh",
        ));
    }
    let mut loops: Vec<Vec<usize>> = Vec::new();
    let mut seen: Vec<usize> = Vec::new();
    let mut starts: Vec<usize> = next.keys().copied().collect();
    starts.sort_unstable();
    for s in starts {
        if seen.contains(&s) {
            continue;
        }
        let mut l = vec![s];
        seen.push(s);
        let mut v = s;
        loop {
            v = *next.get(&v).ok_or_else(|| {
                InputError::new(
                    None,
                    "faces",
                    format!("the open boundary ends at vertex {}", v + 1),
                    "the mesh's open edges must form one closed loop",
                )
            })?;
            if v == s {
                break;
            }
            if seen.contains(&v) {
                return Err(InputError::new(
                    None,
                    "faces",
                    "the open boundary is not a simple loop",
                    "fix the mesh so its open edges form one loop",
                ));
            }
            seen.push(v);
            l.push(v);
        }
        loops.push(l);
    }
    if loops.len() > 1 {
        let sizes: Vec<String> = loops.iter().map(|l| l.len().to_string()).collect();
        return Err(InputError::new(
            None,
            "faces",
            format!("the mesh has {} open boundary loops (of {} edges)", loops.len(), sizes.join(", ")),
            "a vessel has one mouth: close every hole but the mouth",
        ));
    }
    Ok(loops.pop().unwrap())
}

/// Volume enclosed by the mesh with its mouth capped (|signed volume|), cc.
fn closed_volume(points: &[DVec3], faces: &[Vec<usize>], mouth: &[usize]) -> f64 {
    let o = points[0];
    let mut six = 0.0;
    let mut fan = |poly: &mut dyn Iterator<Item = usize>| {
        let idx: Vec<usize> = poly.collect();
        for k in 1..idx.len() - 1 {
            let (a, b, c) = (points[idx[0]] - o, points[idx[k]] - o, points[idx[k + 1]] - o);
            six += a.dot(b.cross(c));
        }
    };
    for f in faces {
        fan(&mut f.iter().copied());
    }
    fan(&mut mouth.iter().rev().copied());
    (six / 6.0).abs()
}

/// A compound vessel as loaded from a file (`parts` or `generate.lathe`), in the frame of its
/// minimal enclosing sphere's centre C (heights relative to C, as for convex vessels).
#[derive(Clone, Debug)]
pub struct LoadedCompound {
    /// Name from the file (or the file stem).
    pub name: String,
    /// The cavity, in file coordinates.
    pub compound: super::compound::Compound,
    /// C, the centre of the minimal enclosing sphere of every part's vertices (file coordinates).
    pub center: DVec3,
    /// r, its radius, cm.
    pub radius: f64,
    /// The vessel a session holds (vessel frame centred on C, with its parts).
    pub vessel: Vessel,
    /// Non-fatal findings (an OBJ mesh cut into slabs, with the volumes).
    pub warnings: Vec<String>,
}

/// The `mouth` of a compound vessel: a whole face of one part.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMouth {
    part: usize,
    vertices: Vec<usize>,
}

/// One part: the convex hull of its vertices.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPart {
    vertices: Vec<[f64; 3]>,
}

/// A lathe: radii from the bottom up, turned about y.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLathe {
    profile: Vec<[f64; 2]>,
    segments: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum RawCompoundShape {
    Lathe(RawLathe),
}

/// The JSON of a compound vessel.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompound {
    name: Option<String>,
    description: Option<String>,
    parts: Option<Vec<RawPart>>,
    mouth: Option<RawMouth>,
    generate: Option<RawCompoundShape>,
    #[serde(default)]
    thickness: f64,
}

/// Whether a vessel file's JSON describes a compound vessel (`parts`, or a `lathe`).
fn is_compound(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text)
        .is_ok_and(|v| v.get("parts").is_some() || v.get("generate").is_some_and(|g| g.get("lathe").is_some()))
}

/// Load a compound vessel file; `Ok(None)` for a file that is not one (a convex vessel).
pub fn load_compound(path: &Path) -> Result<Option<LoadedCompound>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(Some(path), "", format!("cannot read the vessel file: {e}"), "give the path of a vessel file")
    })?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("vessel").to_string();
    let with_file = |mut e: InputError| {
        e.file = Some(path.to_path_buf());
        e
    };
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
        return compound_from_obj(&text, &stem).map_err(with_file);
    }
    if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) || !is_compound(&text) {
        return Ok(None);
    }
    compound_from_json(&text, &stem).map(Some).map_err(with_file)
}

fn compound_from_json(text: &str, default_name: &str) -> Result<LoadedCompound, InputError> {
    let raw: RawCompound = strict(text)?;
    let _ = raw.description;
    let shape = |e: super::ShapeError| InputError::new(None, e.field, e.problem, e.fix);
    let (parts, mouth_part, mouth) = match (raw.parts, raw.mouth, raw.generate) {
        (Some(parts), Some(m), None) => {
            let parts: Vec<Vec<DVec3>> =
                parts.into_iter().map(|p| p.vertices.into_iter().map(DVec3::from_array).collect()).collect();
            (parts, m.part, m.vertices)
        }
        (None, None, Some(RawCompoundShape::Lathe(l))) => {
            let (parts, mouth) = super::compound::lathe(&l.profile, l.segments).map_err(shape)?;
            let last = parts.len() - 1;
            (parts, last, mouth)
        }
        (Some(_), None, None) => {
            return Err(InputError::new(
                None,
                "mouth",
                "is missing",
                "give {\"part\": k, \"vertices\": [...]}: a face of part k that no other part touches",
            ));
        }
        _ => {
            return Err(InputError::new(
                None,
                "parts",
                "a compound vessel needs `parts` with a `mouth`, or `generate` with a `lathe`",
                "give either, not both",
            ));
        }
    };
    for (k, p) in parts.iter().flatten().enumerate() {
        if !p.is_finite() || p.abs().max_element() > 1e12 {
            return Err(InputError::new(
                None,
                "parts",
                format!("vertex {k} ({p:?}) is not a coordinate"),
                "give finite coordinates within ±1e12 cm",
            ));
        }
    }
    let compound = super::compound::Compound::build(&parts, mouth_part, &mouth)
        .and_then(|c| c.with_walls(raw.thickness))
        .map_err(shape)?;
    let name = raw.name.unwrap_or_else(|| default_name.to_string());
    let vessel = Vessel::from_compound(&name, &parts, mouth_part, &mouth, &compound).map_err(shape)?;
    Ok(LoadedCompound { name, compound, center: vessel.center, radius: vessel.radius, vessel, warnings: Vec::new() })
}
