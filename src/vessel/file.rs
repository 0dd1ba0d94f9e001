//! Vessel files: JSON (vertex form, `generate` form, or the mesh form wrapping a mesh file) and
//! bare mesh files (`super::mesh`), validated into a [`Vessel`].

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::DVec3;
use serde::Deserialize;

use super::Vessel;
use super::mesh::cavity::{MeshCavity, Shape};
use super::mesh::{MeshSpec, RawMeshForm, formats};
use super::shapes::Generate;
use crate::input::InputError;

/// A vessel as loaded from a file, with the warnings loading produced.
#[derive(Clone, Debug)]
pub struct LoadedVessel {
    /// The validated vessel.
    pub vessel: Vessel,
    /// Where it came from.
    pub path: PathBuf,
    /// Non-fatal findings (e.g. a non-convex mesh replaced by its hull, with the volume difference).
    pub warnings: Vec<String>,
    /// What was read from a mesh file (the mesh form, or a bare mesh path): `None` for JSON shapes.
    pub mesh: Option<Arc<MeshInfo>>,
}

/// What decant read from a mesh file, for `vessel info` and `vessel show`.
#[derive(Clone, Debug)]
pub struct MeshInfo {
    /// How the mesh was read.
    pub spec: MeshSpec,
    /// The cavity, the repairs and the pieces.
    pub cavity: Arc<MeshCavity>,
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

/// Load and validate a vessel file: JSON (vertex, `generate` or mesh form) or a mesh file
/// (`.obj`, `.stl`, `.ply`, `.gltf`, `.glb`). A compound cavity (a concave mesh) is taken as its
/// hull here, with a warning: sessions and `vessel info` read it with [`load_compound`].
pub fn load(path: &Path) -> Result<LoadedVessel, InputError> {
    let text = match source(path)? {
        Source::Mesh(form) => return convex_from_mesh(path, &form),
        Source::Text(text) => text,
    };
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
        _ => Err(InputError::new(
            None,
            "",
            format!("unknown vessel format `.{ext}`"),
            "use a .json vessel file or a mesh: .obj, .stl, .ply, .gltf or .glb",
        )),
    }
    .map_err(|mut e| {
        e.file = Some(path.to_path_buf());
        e
    })?;
    Ok(LoadedVessel { vessel, path: path.to_path_buf(), warnings, mesh: None })
}

/// The files a vessel file reads: itself, a mesh form's mesh, and a glTF's buffer files (data
/// URIs aside), for a recording to embed. Files that cannot be read are left to the loader to
/// report.
pub fn files_of(path: &Path) -> Vec<PathBuf> {
    let mut out = vec![path.to_path_buf()];
    let mesh = match source(path) {
        Ok(Source::Mesh(form)) if form.wrapped => Some(form.spec.mesh),
        _ => None,
    };
    if let Some(m) = &mesh {
        out.push(m.clone());
    }
    let gltf = mesh.as_deref().unwrap_or(path);
    if gltf.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf"))
        && let Ok(text) = std::fs::read_to_string(gltf)
        && let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
    {
        let dir = gltf.parent().unwrap_or(Path::new("."));
        for b in v["buffers"].as_array().into_iter().flatten() {
            if let Some(uri) = b["uri"].as_str()
                && !uri.starts_with("data:")
            {
                out.push(dir.join(uri));
            }
        }
    }
    out
}

/// A vessel file that is a mesh: its spec, its name, and whether it is the mesh form (a JSON
/// wrapper) rather than a bare mesh path.
struct MeshForm {
    spec: MeshSpec,
    name: String,
    wrapped: bool,
}

/// What a vessel file holds, read once: a mesh (a bare mesh path, or JSON with `mesh`), or the
/// text of any other vessel file.
enum Source {
    Mesh(MeshForm),
    Text(String),
}

/// Read a vessel file: a bare mesh path is not read here (its crate reads it); other files are
/// read once, and JSON with `mesh` is the mesh form.
fn source(path: &Path) -> Result<Source, InputError> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("vessel").to_string();
    if formats::is_mesh_path(path) {
        return Ok(Source::Mesh(MeshForm { spec: MeshSpec::bare(path), name: stem, wrapped: false }));
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            Some(path),
            "",
            format!("cannot read the vessel file: {e}"),
            "give the path of a .json vessel file or a mesh (.obj, .stl, .ply, .gltf, .glb)",
        )
    })?;
    let json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !json || !serde_json::from_str::<serde_json::Value>(&text).is_ok_and(|v| v.get("mesh").is_some()) {
        return Ok(Source::Text(text));
    }
    let with_file = |mut e: InputError| {
        e.file = Some(path.to_path_buf());
        e
    };
    let raw: RawMeshForm = strict(&text).map_err(with_file)?;
    let _ = &raw.description;
    let dir = path.parent().unwrap_or(Path::new("."));
    let spec = raw.spec(dir).map_err(with_file)?;
    if !formats::is_mesh_path(&spec.mesh) {
        return Err(InputError::new(
            Some(path),
            "mesh",
            format!("`{}` is not a mesh file decant reads", raw.mesh),
            "name a .obj, .stl, .ply, .gltf or .glb file (relative to this file's folder)",
        ));
    }
    Ok(Source::Mesh(MeshForm { spec, name: raw.name.unwrap_or(stem), wrapped: true }))
}

/// A mesh read: its spec, the file's modification time, and what it gave.
type MeshRead = (MeshSpec, Option<std::time::SystemTime>, Arc<MeshCavity>);

/// The last mesh read, kept so that `load_compound` then `load` of one file read it once.
static LAST_MESH: Mutex<Option<MeshRead>> = Mutex::new(None);

/// The cavity of a mesh form (read once per file and spec); errors of a mesh form name the
/// JSON file, and the mesh file in the location.
fn mesh_cavity(path: &Path, form: &MeshForm) -> Result<Arc<MeshCavity>, InputError> {
    let stamp = std::fs::metadata(&form.spec.mesh).and_then(|m| m.modified()).ok();
    if let Ok(last) = LAST_MESH.lock()
        && let Some((spec, t, c)) = last.as_ref()
        && *spec == form.spec
        && *t == stamp
        && stamp.is_some()
    {
        return Ok(Arc::clone(c));
    }
    let cavity = super::mesh::cavity::from_spec(&form.spec).map_err(|e| {
        if !form.wrapped {
            return e;
        }
        let mesh = form.spec.mesh.display().to_string();
        let location = if e.location.is_empty() || e.location == "mesh" {
            format!("mesh ({mesh})")
        } else if e.file.as_deref() == Some(form.spec.mesh.as_path())
            && e.location.starts_with(char::is_alphabetic)
            && !matches!(e.location.as_str(), "mouth.cut" | "object" | "holes")
        {
            format!("mesh ({mesh}): {}", e.location)
        } else {
            format!("{} (mesh {mesh})", e.location)
        };
        InputError { file: Some(path.to_path_buf()), location, ..e }
    })?;
    let cavity = Arc::new(cavity);
    if let Ok(mut last) = LAST_MESH.lock() {
        *last = Some((form.spec.clone(), stamp, Arc::clone(&cavity)));
    }
    Ok(cavity)
}

/// A mesh's cavity as a convex vessel: the cavity itself, or a compound one's hull (warned).
fn convex_from_mesh(path: &Path, form: &MeshForm) -> Result<LoadedVessel, InputError> {
    let mc = mesh_cavity(path, form)?;
    let shape_err = |e: super::ShapeError| InputError::new(Some(path), e.field, e.problem, e.fix);
    let mut warnings = mc.warnings.clone();
    let thickness = mc.wall.map_or(form.spec.thickness, |w| w[0]);
    let (vessel, more) = match &mc.shape {
        Shape::Convex { points, mouth, hull } => Vessel::build_on(
            &form.name,
            points,
            mouth,
            thickness,
            mc.outer.as_ref(),
            hull.as_ref().map(|h| (**h).clone()),
        )
        .map_err(shape_err)?,
        Shape::Compound { parts, .. } => {
            let all: Vec<DVec3> = parts.iter().flatten().copied().collect();
            let (hull, _) = super::hull::convex_hull(&all)
                .map_err(|p| InputError::new(Some(path), "mesh", p.to_string(), p.fix()))?;
            // The hull's corners, the mouth those of them on the mouth's plane.
            let n = super::mesh::cut::vector_area(&mc.mouth).normalize_or_zero();
            let d = mc.mouth.first().map_or(0.0, |p| n.dot(*p));
            let extent = hull.vertices.iter().map(|v| (*v - hull.vertices[0]).length()).fold(0.0, f64::max);
            let points = hull.vertices.clone();
            let mouth: Vec<usize> =
                (0..points.len()).filter(|&i| (n.dot(points[i]) - d).abs() <= 1e-9 * extent).collect();
            warnings.push(format!(
                "the mesh is not convex: its hull holds {:.6} cc, the mesh {:.6} cc (difference {:.6} cc); decant uses the hull (a session or `vessel info` cuts it into exact convex parts; this command takes its hull)",
                hull.volume,
                mc.mesh_volume,
                hull.volume - mc.mesh_volume
            ));
            Vessel::build_on(&form.name, &points, &mouth, thickness, mc.outer.as_ref(), None).map_err(shape_err)?
        }
    };
    warnings.extend(more);
    if !mc.handles.is_empty() {
        warnings.push(format!(
            "{} {} no cavity (a handle): this command takes one convex vessel, whose v⁺ is the outer wall's hull without {} (a session counts {})",
            mc.handles.len(),
            if mc.handles.len() == 1 { "piece bounds" } else { "pieces bound" },
            if mc.handles.len() == 1 { "it" } else { "them" },
            if mc.handles.len() == 1 { "it" } else { "them" },
        ));
    }
    Ok(LoadedVessel {
        vessel,
        path: path.to_path_buf(),
        warnings,
        mesh: Some(Arc::new(MeshInfo { spec: form.spec.clone(), cavity: mc })),
    })
}

/// A mesh's compound cavity (`None`: the cavity is convex), with the mesh's own outer wall as
/// its walls when it has one.
fn compound_from_mesh(path: &Path, form: &MeshForm) -> Result<Option<LoadedCompound>, InputError> {
    let mc = mesh_cavity(path, form)?;
    // A convex cavity is a compound vessel of one part when a handle counts for its v⁺ (the
    // convex vessel's outer solid is one hull).
    let one;
    let (parts, mouth_part, mouth, how) = match &mc.shape {
        Shape::Compound { parts, mouth_part, mouth, how } => (parts, mouth_part, mouth, how.as_str()),
        Shape::Convex { points, mouth, .. } if !mc.handles.is_empty() => {
            one = vec![points.clone()];
            (&one, &0, mouth, "one")
        }
        Shape::Convex { .. } => return Ok(None),
    };
    let shape = |e: super::ShapeError| InputError::new(Some(path), e.field, e.problem, e.fix);
    let compound = super::compound::Compound::build(parts, *mouth_part, mouth).map_err(shape)?;
    let mut warnings = mc.warnings.clone();
    let compound = match &mc.outer {
        Some(outer) => {
            let thickness = mc.wall.map_or_else(|| least_wall(outer, parts), |w| w[0]);
            let mut grown = vec![outer.clone()];
            grown.extend(mc.handles.iter().flat_map(|h| h.parts.iter().cloned()));
            let walls = super::compound::Walls::union(thickness, grown);
            if !mc.handles.is_empty() {
                // What the parts add beyond the wall's hull, against what the handles enclose
                // closed at their ends: how far the decomposition is from the mesh.
                let enclosed: f64 = mc.handles.iter().map(|h| h.volume).sum();
                warnings.push(format!(
                    "{} {} no cavity (a handle): {} convex parts from parry's (approximate) decomposition count for v⁺ beside the outer wall's hull, adding {:.6} cc where {} {:.6} cc closed at {} ends",
                    mc.handles.len(),
                    if mc.handles.len() == 1 { "piece bounds" } else { "pieces bound" },
                    mc.handles.iter().map(|h| h.parts.len()).sum::<usize>(),
                    walls.volume - outer.volume,
                    if mc.handles.len() == 1 { "it encloses" } else { "they enclose" },
                    enclosed,
                    if mc.handles.len() == 1 { "its" } else { "their" },
                ));
            }
            super::compound::Compound { walls: Some(walls), ..compound }
        }
        None => compound.with_walls(form.spec.thickness).map_err(shape)?,
    };
    let vessel = Vessel::from_compound(&form.name, parts, *mouth_part, mouth, &compound).map_err(shape)?;
    let hull_volume =
        super::hull::convex_hull(&parts.iter().flatten().copied().collect::<Vec<_>>()).map_or(0.0, |(h, _)| h.volume);
    warnings.extend(match how {
        "one" => None,
        "slabs" => Some(format!(
            "the mesh is not convex: cut into {} exact convex slabs along its mouth's axis (they hold {:.6} cc, the mesh {:.6} cc; its hull would hold {:.6} cc)",
            parts.len(),
            compound.volume,
            mc.mesh_volume,
            hull_volume
        )),
        "cut" => Some(format!(
            "the mesh is not convex: cut exactly into {} convex parts by its own faces' planes (they hold {:.6} cc, the mesh {:.6} cc; its hull would hold {:.6} cc)",
            parts.len(),
            compound.volume,
            mc.mesh_volume,
            hull_volume
        )),
        _ => Some(format!(
            "the cavity the solids enclose is not convex: {} exact convex parts (they hold {:.6} cc; its hull would hold {:.6} cc)",
            parts.len(),
            compound.volume,
            hull_volume
        )),
    });
    Ok(Some(LoadedCompound {
        name: form.name.clone(),
        compound,
        center: vessel.center,
        radius: vessel.radius,
        vessel,
        warnings,
        mesh: Some(Arc::new(MeshInfo { spec: form.spec.clone(), cavity: mc })),
    }))
}

/// The least distance from a cavity's corners below its top to the outer hull's faces, cm.
fn least_wall(outer: &super::Hull, parts: &[Vec<DVec3>]) -> f64 {
    let planes = outer.planes();
    let top = parts.iter().flatten().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    parts
        .iter()
        .flatten()
        .filter(|p| p.y < top)
        .map(|p| planes.iter().map(|pl| pl.offset - pl.normal.dot(*p)).fold(f64::INFINITY, f64::min))
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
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
    /// What was read from a mesh file: `None` for JSON shapes.
    pub mesh: Option<Arc<MeshInfo>>,
}

impl LoadedCompound {
    /// The cavity in the vessel frame (centred on C), as the session's vessel holds it.
    pub fn centred(&self) -> &super::compound::Compound {
        match &self.vessel.kind {
            super::Kind::Compound(c) => c,
            // Both loaders build `vessel` with `Vessel::from_compound`, whose kind is compound.
            super::Kind::Convex => unreachable!("a loaded compound's vessel is compound"),
        }
    }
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
    let text = match source(path)? {
        Source::Mesh(form) => return compound_from_mesh(path, &form),
        Source::Text(text) => text,
    };
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("vessel").to_string();
    let with_file = |mut e: InputError| {
        e.file = Some(path.to_path_buf());
        e
    };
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
    Ok(LoadedCompound {
        name,
        compound,
        center: vessel.center,
        radius: vessel.radius,
        vessel,
        warnings: Vec::new(),
        mesh: None,
    })
}
