//! Vessels from the meshes people have (issue 24): a mesh file (OBJ, STL, PLY, glTF/GLB) in its
//! own units and axes, read ([`formats`]), repaired with a report ([`repair`]), opened at a mouth
//! ([`cut`]) and turned into the cavity decant holds liquid in ([`cavity`]). The maths and the
//! decisions are in `README.md` here.
//!
//! The mesh form of a vessel file wraps a mesh file and says how to read it:
//! `{ "name": "mug", "mesh": "mug.obj", "units": "m", "up": "z", "object": "mug_body",
//! "mouth": { "cut": 0.0995 } }`.

pub mod cavity;
pub mod cut;
pub mod formats;
pub mod repair;
pub mod solids;

use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::input::InputError;

/// Length units of a mesh file.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Metres.
    M,
    /// Centimetres (decant's own; the default).
    #[default]
    Cm,
    /// Millimetres.
    Mm,
}

impl Units {
    /// Centimetres per file unit.
    pub fn to_cm(self) -> f64 {
        match self {
            Units::M => 100.0,
            Units::Cm => 1.0,
            Units::Mm => 0.1,
        }
    }

    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::M => "m",
            Units::Cm => "cm",
            Units::Mm => "mm",
        }
    }
}

/// A mesh file's up axis.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Up {
    /// y up (decant's own; the default).
    #[default]
    Y,
    /// z up (robotics, CAD): (x, y, z) is read as (x, z, −y), as `decant import` does.
    Z,
}

/// How a mesh file's coordinates become decant's (cm, y up), and back for messages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The file's units.
    pub units: Units,
    /// The file's up axis.
    pub up: Up,
}

impl Frame {
    /// A file point in decant's coordinates (cm, y up).
    pub fn to_decant(&self, p: [f64; 3]) -> DVec3 {
        let s = self.units.to_cm();
        match self.up {
            Up::Y => DVec3::new(p[0], p[1], p[2]) * s,
            Up::Z => DVec3::new(p[0], p[2], -p[1]) * s,
        }
    }

    /// A decant point back in the file's coordinates and units.
    pub fn to_file(&self, p: DVec3) -> [f64; 3] {
        let q = p / self.units.to_cm();
        match self.up {
            Up::Y => [q.x, q.y, q.z],
            Up::Z => [q.x, -q.z, q.y],
        }
    }

    /// A height along the file's up axis (file units) as decant's y (cm).
    pub fn height_to_decant(&self, h: f64) -> f64 {
        h * self.units.to_cm()
    }

    /// Decant's y (cm) as a height along the file's up axis (file units).
    pub fn height_to_file(&self, y: f64) -> f64 {
        y / self.units.to_cm()
    }

    /// A decant point as a message shows it: in the file's units and axes.
    pub fn show(&self, p: DVec3) -> String {
        // Rounding residue (below a nanometre of the file's units) shows as 0.
        let [x, y, z] = self.to_file(p).map(|c| if c.abs() < 1e-9 { 0.0 } else { c });
        format!("({}, {}, {}) {}", short(x), short(y), short(z), self.units.symbol())
    }

    /// The name of the file's up axis.
    pub fn up_name(&self) -> &'static str {
        match self.up {
            Up::Y => "y",
            Up::Z => "z",
        }
    }
}

/// A number shown to six significant digits.
pub(crate) fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if !(-6..=9).contains(&e) {
        return format!("{x:.5e}");
    }
    let s = format!("{:.*}", (5 - e).max(0) as usize, x);
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// The mouth of a mesh vessel.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MouthSpec {
    /// Cut the mesh at this height (file units, along its up axis): everything above is cut
    /// away and the cut is the mouth.
    pub cut: Option<f64>,
}

/// How to read a mesh file as a vessel (the mesh form of a vessel file, or a bare mesh path).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSpec {
    /// The mesh file (resolved against the vessel file's folder).
    pub mesh: PathBuf,
    /// The file's units and up axis.
    pub frame: Frame,
    /// The one object or group to read (`None`: all of them).
    pub object: Option<String>,
    /// The mouth (`None`: the mesh's open boundary).
    pub mouth: MouthSpec,
    /// A uniform wall thickness, cm, for a cavity whose mesh has no outer wall (0: thin).
    pub thickness: f64,
    /// The largest hole or slit closed, as a share of the mouth's area.
    pub holes: f64,
}

/// The default share of the mouth's area below which holes and slits are closed.
pub const HOLE_SHARE: f64 = 0.05;

impl MeshSpec {
    /// A bare mesh path read as decant's own units and axes (cm, y up), its open boundary the mouth.
    pub fn bare(path: &Path) -> MeshSpec {
        MeshSpec {
            mesh: path.to_path_buf(),
            frame: Frame { units: Units::Cm, up: Up::Y },
            object: None,
            mouth: MouthSpec::default(),
            thickness: 0.0,
            holes: HOLE_SHARE,
        }
    }
}

/// The mesh form of a vessel file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMeshForm {
    pub name: Option<String>,
    pub description: Option<String>,
    pub mesh: String,
    #[serde(default)]
    pub units: Units,
    #[serde(default)]
    pub up: Up,
    pub object: Option<String>,
    #[serde(default)]
    pub mouth: MouthSpec,
    #[serde(default)]
    pub thickness: f64,
    pub holes: Option<f64>,
}

impl RawMeshForm {
    /// The spec, with the mesh path resolved against `dir` (the vessel file's folder).
    pub fn spec(&self, dir: &Path) -> Result<MeshSpec, InputError> {
        let holes = self.holes.unwrap_or(HOLE_SHARE);
        if !(0.0..=1.0).contains(&holes) {
            return Err(InputError::new(
                None,
                "holes",
                format!("{} is not a share of the mouth's area", crate::input::num(holes)),
                "give a number from 0 (close no holes) to 1",
            ));
        }
        if !self.thickness.is_finite() || self.thickness < 0.0 {
            return Err(InputError::new(
                None,
                "thickness",
                format!("{} is not a wall thickness", crate::input::num(self.thickness)),
                "give a finite thickness ≥ 0 cm (0 for a thin wall)",
            ));
        }
        if let Some(c) = self.mouth.cut
            && !c.is_finite()
        {
            return Err(InputError::new(
                None,
                "mouth.cut",
                "is not a finite height",
                "give a height in the mesh's units",
            ));
        }
        Ok(MeshSpec {
            mesh: dir.join(&self.mesh),
            frame: Frame { units: self.units, up: self.up },
            object: self.object.clone(),
            mouth: self.mouth.clone(),
            thickness: self.thickness,
            holes,
        })
    }
}

/// A triangle mesh in decant's coordinates (cm, y up).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, cm.
    pub positions: Vec<DVec3>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Each triangle's object (index into `objects`).
    pub object_of: Vec<u32>,
    /// Each triangle's share of how much the volume of the polygon it was fanned from depends
    /// on how the polygon is cut into triangles (0 for a planar polygon or a triangle), cc.
    pub warp: Vec<f64>,
    /// The objects' names.
    pub objects: Vec<String>,
}

impl Mesh {
    /// The axis-aligned bounds (min, max), cm.
    pub fn bounds(&self) -> [DVec3; 2] {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        [lo, hi]
    }

    /// The length of the bounds' diagonal, cm.
    pub fn diagonal(&self) -> f64 {
        let [lo, hi] = self.bounds();
        (hi - lo).length()
    }

    /// A triangle's corners.
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        self.triangles[t].map(|i| self.positions[i as usize])
    }
}

/// The objects of a mesh file (the one `object` names, or all) as one triangle mesh in decant's
/// coordinates; n-gons are fanned from their first corner.
pub fn read_mesh(spec: &MeshSpec) -> Result<Mesh, InputError> {
    let objects = formats::read(&spec.mesh)?;
    let chosen: Vec<&formats::Object> = match &spec.object {
        None => objects.iter().collect(),
        Some(name) => {
            let found: Vec<&formats::Object> = objects.iter().filter(|o| &o.name == name).collect();
            if found.is_empty() {
                let names: Vec<String> = objects.iter().map(|o| format!("`{}`", o.name)).collect();
                return Err(InputError::new(
                    Some(&spec.mesh),
                    "object",
                    format!("the file has no object `{name}`"),
                    format!("name one of its objects: {}", names.join(", ")),
                ));
            }
            found
        }
    };
    let mut mesh = Mesh::default();
    for o in chosen {
        let base = mesh.positions.len() as u32;
        let k = mesh.objects.len() as u32;
        mesh.objects.push(o.name.clone());
        mesh.positions.extend(o.positions.iter().map(|p| spec.frame.to_decant(*p)));
        for f in &o.faces {
            let pts: Vec<DVec3> = f.iter().map(|&i| mesh.positions[(base + i) as usize]).collect();
            let share = warp(&pts) / f.len().saturating_sub(2).max(1) as f64;
            for j in 1..f.len().saturating_sub(1) {
                mesh.triangles.push([base + f[0], base + f[j], base + f[j + 1]]);
                mesh.object_of.push(k);
                mesh.warp.push(share);
            }
        }
    }
    if mesh.triangles.is_empty() {
        return Err(InputError::new(
            Some(&spec.mesh),
            "",
            "the mesh has no faces",
            "export the vessel's surface with its faces",
        ));
    }
    Ok(mesh)
}

/// How much the volume a polygon bounds can depend on how it is cut into triangles, cc: for a
/// quad exactly the tetrahedron of its corners (the two diagonals differ by it), for more
/// corners twice the tetrahedra between the fan from its first corner and the fan from its
/// centroid; 0 for a triangle or a planar polygon.
pub fn warp(pts: &[DVec3]) -> f64 {
    let tet = |a: DVec3, b: DVec3, c: DVec3, d: DVec3| ((b - a).dot((c - a).cross(d - a)) / 6.0).abs();
    match pts.len() {
        0..=3 => 0.0,
        4 => tet(pts[0], pts[1], pts[2], pts[3]),
        n => {
            let m = pts.iter().copied().sum::<DVec3>() / n as f64;
            2.0 * (1..n - 1).map(|k| tet(pts[0], pts[k], pts[k + 1], m)).sum::<f64>()
        }
    }
}

/// The largest angle (degrees) between the two triangles of a quad cut along its diagonal that
/// [`quad_warp`] takes for one: a quad bent more than that is no quad a modeller drew.
pub const QUAD_BEND_DEG: f64 = 10.0;

/// Each triangle's share of the warp of the quad it was most likely cut from, for triangles the
/// file gave as triangles (their [`Mesh::warp`] is 0: an exporter that triangulates, as STL
/// always does, drops the quads). Two triangles sharing an edge whose ends are at two heights
/// along `axis`, with their other corners one at each of those heights (a quad of a strip
/// between two rings, cut along that edge), each the other's most nearly coplanar such
/// neighbour and bent by at most [`QUAD_BEND_DEG`], are taken for one quad: each gets half its
/// [`warp`], the tetrahedron of its corners. Heights match within `tol` (cm); `edges` is the
/// mesh's edge map. A strip's other height-spanning edges (between neighbouring quads) pair
/// triangles bent by the rings' own angle, so each triangle's partner is its quad's.
pub fn quad_warp(mesh: &Mesh, edges: &repair::Edges, axis: DVec3, tol: f64) -> Vec<f64> {
    let n = mesh.triangles.len();
    let h = |i: u32| axis.dot(mesh.positions[i as usize]);
    let normal = |t: u32| {
        let [a, b, c] = mesh.corners(t as usize);
        (b - a).cross(c - a).normalize_or_zero()
    };
    let opposite = |t: u32, a: u32, b: u32| mesh.triangles[t as usize].into_iter().find(|&v| v != a && v != b);
    // Candidate pairs: (1 − cos of the bend, t1, t2, the quad's corners).
    let mut pairs: Vec<(f64, u32, u32, [u32; 4])> = Vec::new();
    for (&(a, b), faces) in edges.iter() {
        if faces.len() != 2 || (h(a) - h(b)).abs() <= tol {
            continue;
        }
        let (t1, t2) = (faces.get(0), faces.get(1));
        if mesh.warp[t1 as usize] != 0.0 || mesh.warp[t2 as usize] != 0.0 {
            continue;
        }
        let (Some(c), Some(d)) = (opposite(t1, a, b), opposite(t2, a, b)) else { continue };
        let at = |x: u32, y: u32| (h(x) - h(y)).abs() <= tol;
        if !((at(c, a) && at(d, b)) || (at(c, b) && at(d, a))) {
            continue;
        }
        pairs.push((1.0 - normal(t1).dot(normal(t2)), t1, t2, [a, c, b, d]));
    }
    let mut best = vec![(f64::INFINITY, u32::MAX); n];
    for &(bend, t1, t2, _) in &pairs {
        for (t, other) in [(t1, t2), (t2, t1)] {
            if bend < best[t as usize].0 {
                best[t as usize] = (bend, other);
            }
        }
    }
    let most = 1.0 - QUAD_BEND_DEG.to_radians().cos();
    let mut share = vec![0.0; n];
    for (bend, t1, t2, q) in pairs {
        if bend <= most && best[t1 as usize].1 == t2 && best[t2 as usize].1 == t1 {
            let w = warp(&q.map(|i| mesh.positions[i as usize])) / 2.0;
            share[t1 as usize] = w;
            share[t2 as usize] = w;
        }
    }
    share
}

/// Signed volume of a closed triangle soup about `o`, cc (positive for outward faces).
pub fn signed_volume(positions: &[DVec3], triangles: &[[u32; 3]], o: DVec3) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize] - o);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}
