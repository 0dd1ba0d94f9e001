//! Mesh files as they come (OBJ, STL, PLY, glTF/GLB), read by their own crates into objects of
//! positions and polygon faces in the file's own coordinates and units.
//!
//! Every format goes through its crate (`tobj`, `stl_io`, `ply-rs-bw`, `gltf`); this module only
//! turns what the crate gives into [`Object`]s, checks it (finite coordinates, indices in range,
//! some faces) and words the crate's errors for the user. What the crates do that is easy to miss:
//!
//! - **OBJ (`tobj`)**: `o` and `g` are the same to tobj: either one closes the model being read
//!   (if it has faces) and names the next one, so `o cup` / `g body` / `f …` / `g handle` / `f …`
//!   gives two models, `body` and `handle` (the `cup` name is lost), and a name statement without
//!   faces after it only renames. Faces before any `o`/`g` belong to `unnamed_object` (here: the
//!   file stem). Each model holds only the vertices its faces use, renumbered in order of first
//!   use. A `v` line with a fourth number `w` has x, y, z *divided* by w; six numbers are a colour.
//!   tobj reads `l` (polyline) lines as faces, so they are blanked before tobj sees the text; faces
//!   of one or two vertices are dropped (`ignore_points`, `ignore_lines`). Materials are never
//!   loaded (tobj's MTL parser can panic on short colour lines; a missing `.mtl` does not matter),
//!   which also keeps `usemtl` from splitting a model. tobj reports no line numbers: the line is
//!   found from how far tobj read, and an index out of range (which tobj only notices when it
//!   closes the model) by a scan that follows tobj's rules. Bytes that are not UTF-8 (old
//!   exporters' names and comments) are replaced before tobj reads the text, rather than failing.
//! - **STL (`stl_io`)**: `read_stl` welds corners by their exact f32 bit pattern, so `-0.0` and
//!   `0.0` would be two vertices; the triangles are therefore read through `create_stl_reader` and
//!   welded here the same way with `-0.0` taken as `0.0`. stl_io takes a file for ASCII exactly
//!   when its first line starts with `solid ` (with the space): a binary STL whose 80-byte header
//!   starts with `solid` (several CAD exporters write that) would be misread as ASCII, and an ASCII
//!   STL whose first line is a bare `solid` as binary. A file whose size is exactly that of a
//!   binary STL of the facet count in its header is read as binary; any other file starting with
//!   `solid` as ASCII. A missing `endsolid` at the end of the file is tolerated.
//! - **PLY (`ply-rs-bw`)**: the header is checked here first (a `vertex` element with scalar `x`,
//!   `y`, `z`; a `face` element with an integer list `vertex_indices` or `vertex_index`); the
//!   payload is read into a small element type that keeps only those properties. The crate counts
//!   binary elements as if they were lines; errors in binary files are located by element index.
//! - **glTF (`gltf`, without its `import` feature)**: `Gltf::from_slice` validates the document
//!   and rejects files whose POSITION accessor lacks `min`/`max`, which many exporters omit; the
//!   document is therefore parsed without validation and validated here with the same rules
//!   except that one. The crate's accessor reader trusts byte ranges, strides, component types and
//!   counts (it panics or reads garbage otherwise), so they are checked here against the loaded
//!   buffers before reading. Node transforms: a `matrix` is used as given; translation, rotation
//!   (normalised) and scale are composed in f64 (the crate's `matrix()` composes them in f32).
//!   Where a node's world transform mirrors (negative determinant) the triangles are turned over so
//!   that their winding stays counter-clockwise seen from outside, as the glTF spec asks. Skins and
//!   morph targets are not applied.

use std::borrow::Cow;
use std::collections::{BTreeSet, HashMap};
use std::io::Cursor;
use std::path::Path;

use crate::input::InputError;

/// One object of a mesh file (an OBJ `o`/`g` object or group, a glTF mesh node, the whole file for
/// STL and PLY), in the file's own coordinates and units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Object {
    /// Its name (the OBJ object/group name, the glTF node's or mesh's name, or the file stem).
    pub name: String,
    /// Vertex positions, file coordinates (f64; for f32 formats converted exactly with `as f64`).
    pub positions: Vec<[f64; 3]>,
    /// Polygon faces as indices into `positions` (n-gons kept as n-gons where the format has them,
    /// in the file's vertex order).
    pub faces: Vec<Vec<u32>>,
}

/// The extensions [`read`] takes (lower case, no dot), for messages.
pub const EXTENSIONS: [&str; 5] = ["obj", "stl", "ply", "gltf", "glb"];

/// Whether `path` has one of the [`EXTENSIONS`] (case-insensitive), i.e. whether [`read`] takes it.
pub fn is_mesh_path(path: &Path) -> bool {
    extension(path).is_some_and(|e| EXTENSIONS.contains(&e.as_str()))
}

/// Read every object of a mesh file, by extension (case-insensitive): `.obj`, `.stl`, `.ply`,
/// `.gltf`, `.glb`.
///
/// Objects without faces are left out; a file with no faces at all, a non-finite coordinate or a
/// face index out of range is an error naming the file and the place in it.
pub fn read(path: &Path) -> Result<Vec<Object>, InputError> {
    let Some(ext) = extension(path).filter(|e| EXTENSIONS.contains(&e.as_str())) else {
        let shown = extension(path).map_or_else(|| "no extension".to_string(), |e| format!("extension .{e}"));
        return Err(fail(
            path,
            "",
            format!("is not a mesh file this reads ({shown})"),
            "give a mesh file ending in .obj, .stl, .ply, .gltf or .glb",
        ));
    };
    let bytes = std::fs::read(path)
        .map_err(|e| fail(path, "", format!("cannot be read: {e}"), "check the path and that the file is readable"))?;
    if bytes.is_empty() {
        return Err(fail(path, "", "is empty", "export the mesh again (the file has 0 bytes)"));
    }
    let objects = match ext.as_str() {
        "obj" => read_obj(path, &bytes)?,
        "stl" => read_stl(path, &bytes)?,
        "ply" => read_ply(path, &bytes)?,
        _ => read_gltf(path, &bytes)?,
    };
    finish(path, objects)
}

/// The lower-case extension of `path`, if it has one.
fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// An error in `path`.
fn fail(path: &Path, location: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> InputError {
    InputError::new(Some(path), location, problem, fix)
}

/// The file stem, for formats whose objects have no name of their own.
fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "mesh".to_string(), |s| s.to_string_lossy().into_owned())
}

/// A coordinate triple as a message shows it.
fn show(p: [f64; 3]) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

const FIX_NON_FINITE: &str = "fix or remove that vertex in the modelling program and export the mesh again";

/// The checks every format gets: objects without faces left out, some faces left, coordinates
/// finite, faces of at least 3 vertices, indices in range.
fn finish(path: &Path, objects: Vec<Object>) -> Result<Vec<Object>, InputError> {
    let objects: Vec<Object> = objects.into_iter().filter(|o| !o.faces.is_empty()).collect();
    if objects.is_empty() {
        return Err(fail(
            path,
            "",
            "has no faces",
            "export the mesh with its faces (not only its vertices, points or lines)",
        ));
    }
    for o in &objects {
        if let Some((i, p)) = o.positions.iter().enumerate().find(|(_, p)| p.iter().any(|c| !c.is_finite())) {
            return Err(fail(
                path,
                format!("object \"{}\": vertex {i}", o.name),
                format!("has a non-finite coordinate {}", show(*p)),
                FIX_NON_FINITE,
            ));
        }
        for (i, f) in o.faces.iter().enumerate() {
            if f.len() < 3 {
                return Err(fail(
                    path,
                    format!("object \"{}\": faces[{i}]", o.name),
                    format!("has {} vertices; a face needs at least 3", f.len()),
                    "remove the degenerate face and export the mesh again",
                ));
            }
            if let Some(&v) = f.iter().find(|&&v| v as usize >= o.positions.len()) {
                return Err(fail(
                    path,
                    format!("object \"{}\": faces[{i}]", o.name),
                    format!("refers to vertex {v}, but the object has {} vertices", o.positions.len()),
                    "export the mesh again; its face indices do not match its vertices",
                ));
            }
        }
    }
    Ok(objects)
}

// ---------------------------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------------------------

/// tobj's name for faces before any `o` or `g`.
const TOBJ_UNNAMED: &str = "unnamed_object";

fn read_obj(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
    let text = String::from_utf8_lossy(bytes);
    let text = without_polylines(&text);
    let options =
        tobj::LoadOptions { triangulate: false, single_index: false, ignore_points: true, ignore_lines: true };
    let mut cursor = Cursor::new(text.as_bytes());
    // Materials are never loaded: see the module documentation.
    let loaded = tobj::load_obj_buf(&mut cursor, &options, |_| Err(tobj::LoadError::OpenFileFailed));
    let models = match loaded {
        Ok((models, _materials)) => models,
        Err(e) => return Err(obj_error(path, &text, cursor.position(), e)),
    };
    let mut objects = Vec::new();
    for model in models {
        let mesh = model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let name = if model.name == TOBJ_UNNAMED { stem(path) } else { model.name };
        let positions: Vec<[f64; 3]> = mesh.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        if let Some(p) = positions.iter().find(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(match obj_non_finite_line(&text) {
                Some((line, vertex)) => fail(
                    path,
                    format!("line {line}"),
                    format!("vertex {vertex} has a non-finite coordinate {}", show(*p)),
                    FIX_NON_FINITE,
                ),
                None => fail(
                    path,
                    format!("object \"{name}\""),
                    format!("has a vertex with a non-finite coordinate {} (after dividing by w)", show(*p)),
                    FIX_NON_FINITE,
                ),
            });
        }
        let arities: Vec<usize> = if mesh.face_arities.is_empty() {
            // tobj leaves `face_arities` empty when every face is a triangle.
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.iter().map(|&a| a as usize).collect()
        };
        if arities.iter().sum::<usize>() != mesh.indices.len() {
            return Err(fail(
                path,
                format!("object \"{name}\""),
                "was read by tobj with face sizes that do not add up to its face indices",
                "export the mesh again (or as STL, PLY or glTF)",
            ));
        }
        let mut faces = Vec::with_capacity(arities.len());
        let mut start = 0;
        for a in arities {
            if a >= 3 {
                faces.push(mesh.indices[start..start + a].to_vec());
            }
            start += a;
        }
        objects.push(Object { name, positions, faces });
    }
    Ok(objects)
}

/// The text with every `l` (polyline) statement turned into a comment, line numbers kept: tobj
/// would read a polyline of three or more points as a face.
fn without_polylines(text: &str) -> Cow<'_, str> {
    let is_polyline = |line: &str| line.split_whitespace().next() == Some("l");
    if !text.lines().any(is_polyline) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 64);
    for line in text.split_inclusive('\n') {
        if is_polyline(line) {
            out.push('#');
        }
        out.push_str(line);
    }
    Cow::Owned(out)
}

/// The 1-based line tobj was reading when it stopped after `consumed` bytes.
fn line_at(text: &str, consumed: u64) -> usize {
    let read = &text.as_bytes()[..(consumed as usize).min(text.len())];
    let newlines = read.iter().filter(|&&b| b == b'\n').count();
    let partial = read.last().is_some_and(|&b| b != b'\n');
    (newlines + usize::from(partial)).max(1)
}

/// Line `n` (1-based) of `text`, shortened for a message.
fn line_text(text: &str, n: usize) -> String {
    let line = text.lines().nth(n.saturating_sub(1)).unwrap_or("").trim();
    if line.chars().count() > 60 {
        format!("{}…", line.chars().take(60).collect::<String>())
    } else {
        line.to_string()
    }
}

fn obj_error(path: &Path, text: &str, consumed: u64, e: tobj::LoadError) -> InputError {
    use tobj::LoadError as E;
    const FIX_INDEX: &str = "make the face refer only to vertices defined before the end of its object \
                             (OBJ indices start at 1; negative ones count back from the last vertex so far)";
    let what = match e {
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds => {
            return match obj_bad_index(text) {
                Some((line, problem)) => fail(path, format!("line {line}"), problem, FIX_INDEX),
                None => fail(path, "", format!("cannot be read: {e}"), FIX_INDEX),
            };
        }
        E::FaceColorOutOfBounds => {
            return fail(
                path,
                "",
                "gives some vertices a colour (`v x y z r g b`) and others none",
                "give every vertex a colour or none",
            );
        }
        E::OpenFileFailed | E::ReadError | E::InvalidLoadOptionConfig | E::GenericFailure => {
            return fail(path, "", format!("cannot be read as OBJ ({e})"), "export the mesh again as OBJ");
        }
        E::PositionParseError => "a `v` line needs three numbers x y z",
        E::ScalingByZeroError => "a `v` line has a fourth number w = 0 (tobj divides x, y, z by w)",
        E::ColorParseError => "a `v` line must have 3 numbers (x y z), 4 (x y z w) or 6 (x y z r g b)",
        E::NormalParseError => "a `vn` line needs three numbers",
        E::TexcoordParseError => "a `vt` line needs two numbers",
        E::FaceParseError => "a face index is not a whole number (`f v`, `f v/vt`, `f v//vn` or `f v/vt/vn`)",
        E::MaterialParseError => "a `usemtl` line has no material name",
        E::InvalidObjectName => "an object or group name is invalid",
        E::InvalidPolygon => "a face is not a valid polygon",
        E::UnrecognizedCharacter => "a line cannot be read",
    };
    let line = line_at(text, consumed);
    fail(
        path,
        format!("line {line}"),
        format!("{what}: `{}`", line_text(text, line)),
        "correct that line (or export the mesh again as OBJ)",
    )
}

/// The first face whose index tobj finds out of range, with tobj's rules: negative indices count
/// back from the elements defined so far, positive ones are checked when the model closes (at the
/// next `o`/`g` or the end of the file) against the elements defined by then, texture-coordinate
/// and normal indices only when the file has any. Faces of fewer than 3 vertices are not read.
fn obj_bad_index(text: &str) -> Option<(usize, String)> {
    const KINDS: [(&str, &str); 3] =
        [("vertex", "vertices"), ("texture coordinate", "texture coordinates"), ("normal", "normals")];
    struct Ref {
        line: usize,
        kind: usize,
        written: isize,
        resolved: isize,
    }
    let close = |pending: &[Ref], counts: &[usize; 3]| -> Option<(usize, String)> {
        pending.iter().find_map(|r| {
            let n = counts[r.kind];
            if r.kind > 0 && n == 0 {
                return None;
            }
            if r.resolved >= 0 && (r.resolved as usize) < n {
                return None;
            }
            let (one, many) = KINDS[r.kind];
            let problem = if r.written == 0 {
                format!("a face refers to {one} 0, but OBJ indices start at 1")
            } else if r.written < 0 {
                format!("a face refers to {one} {}, counting back past the first of the {many} before it", r.written)
            } else {
                format!("a face refers to {one} {}, but its object ends with {n} {many} defined", r.written)
            };
            Some((r.line, problem))
        })
    };
    let mut counts = [0usize; 3];
    let mut pending: Vec<Ref> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                let corners: Vec<&str> = words.collect();
                if corners.len() < 3 {
                    continue;
                }
                for corner in corners {
                    for (kind, part) in corner.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            if kind == 0 {
                                pending.push(Ref { line: i + 1, kind, written: 0, resolved: -1 });
                            }
                            continue;
                        }
                        let Ok(x) = part.parse::<isize>() else { continue };
                        let resolved = if x < 0 { (counts[kind] as isize).saturating_add(x) } else { x - 1 };
                        pending.push(Ref { line: i + 1, kind, written: x, resolved });
                    }
                }
            }
            Some("o") | Some("g") => {
                if let Some(found) = close(&pending, &counts) {
                    return Some(found);
                }
                pending.clear();
            }
            _ => {}
        }
    }
    close(&pending, &counts)
}

/// The first `v` line with a non-finite x, y or z: (1-based line, 1-based vertex number).
fn obj_non_finite_line(text: &str) -> Option<(usize, usize)> {
    let mut vertex = 0;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        vertex += 1;
        if words.take(3).any(|w| w.parse::<f64>().is_ok_and(|x| !x.is_finite())) {
            return Some((i + 1, vertex));
        }
    }
    None
}

// ---------------------------------------------------------------------------------------------
// STL
// ---------------------------------------------------------------------------------------------

fn read_stl(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
    let announced = bytes.get(80..84).map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let binary_sized = bytes.len() >= 84 && 84 + 50 * u64::from(announced) == bytes.len() as u64;
    let mut data = Cow::Borrowed(bytes);
    if bytes.starts_with(b"solid") {
        if binary_sized {
            // A binary header that happens to start with "solid": keep stl_io from taking it for ASCII.
            data.to_mut()[0] = 0;
        } else {
            // ASCII: stl_io wants the first line to start with "solid " and be UTF-8; the name is unused.
            let rest = bytes.iter().position(|&b| b == b'\n').map_or(&[][..], |i| &bytes[i + 1..]);
            let mut fixed = b"solid decant\n".to_vec();
            fixed.extend_from_slice(rest);
            data = Cow::Owned(fixed);
        }
    }
    let ascii = data.starts_with(b"solid ");
    let mut cursor = Cursor::new(&data[..]);
    let triangles = stl_io::create_stl_reader(&mut cursor).map_err(|e| {
        if ascii {
            fail(path, "", format!("cannot be read as ASCII STL: {e}"), "export the mesh again as STL")
        } else {
            fail(
                path,
                "",
                format!(
                    "is not an STL file: it does not start with `solid ` (ASCII) and is too short for a binary \
                     STL ({} bytes, less than the 84-byte header)",
                    bytes.len()
                ),
                "export the mesh again as STL",
            )
        }
    })?;
    let looks_binary = bytes[..bytes.len().min(512)].contains(&0);
    let mut welded: HashMap<[u32; 3], u32> = HashMap::new();
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for (i, triangle) in triangles.enumerate() {
        let triangle = match triangle {
            Ok(t) => t,
            Err(e)
                if ascii
                    && e.kind() == std::io::ErrorKind::UnexpectedEof
                    && e.to_string().contains("facet or endsolid") =>
            {
                break; // no `endsolid`: the facets read so far are the mesh
            }
            Err(e) if !ascii => {
                return Err(fail(
                    path,
                    format!("faces[{i}]"),
                    format!(
                        "the file ends inside this facet: its header announces {announced} facets, the file holds {} ({e})",
                        (bytes.len() - 84) / 50
                    ),
                    "the file is truncated or not an STL file: export the mesh again",
                ));
            }
            Err(e) => {
                let fix = if looks_binary {
                    "the file starts with `solid` but looks binary, and its size does not match a binary STL of the \
                     facet count in its header: it is probably truncated; export the mesh again"
                } else {
                    "correct the facet (`facet normal nx ny nz` / `outer loop` / three `vertex x y z` / `endloop` / \
                     `endfacet`) or export the mesh again as STL"
                };
                return Err(fail(path, format!("faces[{i}]"), format!("is not valid ASCII STL: {e}"), fix));
            }
        };
        let mut face = Vec::with_capacity(3);
        for (j, corner) in triangle.vertices.iter().enumerate() {
            let p = corner.0.map(|c| c as f64);
            if p.iter().any(|c| !c.is_finite()) {
                return Err(fail(
                    path,
                    format!("faces[{i}], vertex {j}"),
                    format!("has a non-finite coordinate {}", show(p)),
                    FIX_NON_FINITE,
                ));
            }
            let key = corner.0.map(|c| (c + 0.0).to_bits()); // -0.0 + 0.0 is 0.0
            let next = u32::try_from(positions.len()).map_err(|_| {
                fail(path, "", "has more than 4294967295 distinct vertices", "split the mesh into smaller files")
            })?;
            let index = *welded.entry(key).or_insert_with(|| {
                positions.push(p);
                next
            });
            face.push(index);
        }
        faces.push(face);
    }
    Ok(vec![Object { name: stem(path), positions, faces }])
}

// ---------------------------------------------------------------------------------------------
// PLY
// ---------------------------------------------------------------------------------------------

/// The face list properties PLY writers use.
const PLY_FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];

/// One PLY element as read here: only `x`, `y`, `z` and the face index list are kept.
#[derive(Debug, Default)]
struct PlyItem {
    xyz: [f64; 3],
    indices: Vec<i64>,
}

impl PlyItem {
    fn scalar(&mut self, name: &str, value: f64) -> ply_rs_bw::ply::PropertyAccessResult {
        let axis = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return ply_rs_bw::ply::PropertyAccessResult::Ignored,
        };
        self.xyz[axis] = value;
        ply_rs_bw::ply::PropertyAccessResult::Set
    }

    fn list(&mut self, name: &str, values: impl Iterator<Item = i64>) -> ply_rs_bw::ply::PropertyAccessResult {
        if PLY_FACE_LISTS.contains(&name) {
            self.indices = values.collect();
            ply_rs_bw::ply::PropertyAccessResult::Set
        } else {
            ply_rs_bw::ply::PropertyAccessResult::Ignored
        }
    }
}

impl ply_rs_bw::ply::PropertyAccess for PlyItem {
    fn new() -> Self {
        Self::default()
    }
    fn set_char(&mut self, name: &str, v: i8) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_uchar(&mut self, name: &str, v: u8) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_short(&mut self, name: &str, v: i16) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_ushort(&mut self, name: &str, v: u16) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_int(&mut self, name: &str, v: i32) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_uint(&mut self, name: &str, v: u32) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_float(&mut self, name: &str, v: f32) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, f64::from(v))
    }
    fn set_double(&mut self, name: &str, v: f64) -> ply_rs_bw::ply::PropertyAccessResult {
        self.scalar(name, v)
    }
    fn set_list_char(&mut self, name: &str, v: Vec<i8>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
    fn set_list_uchar(&mut self, name: &str, v: Vec<u8>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
    fn set_list_short(&mut self, name: &str, v: Vec<i16>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
    fn set_list_ushort(&mut self, name: &str, v: Vec<u16>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
    fn set_list_int(&mut self, name: &str, v: Vec<i32>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
    fn set_list_uint(&mut self, name: &str, v: Vec<u32>) -> ply_rs_bw::ply::PropertyAccessResult {
        self.list(name, v.into_iter().map(i64::from))
    }
}

/// A ply-rs-bw error as one line, without its own `Line N:` prefix.
fn ply_message(e: &ply_rs_bw::parser::ParseError) -> String {
    let text = e.to_string();
    let text = match e.line() {
        Some(l) => text.strip_prefix(&format!("Line {l}: ")).map(str::to_string).unwrap_or(text),
        None => text,
    };
    text.split(['\n', '\t']).map(str::trim).filter(|s| !s.is_empty()).collect::<Vec<_>>().join("; ")
}

fn read_ply(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
    use ply_rs_bw::ply::{Encoding, PropertyType, ScalarType};
    const FIX_HEADER: &str = "export the mesh again as PLY with a `vertex` element (x, y, z) and a `face` element \
                              (a `vertex_indices` list)";
    let parser = ply_rs_bw::parser::Parser::<PlyItem>::new();
    let mut reader = ply_rs_bw::parser::Reader::new(Cursor::new(bytes));
    let header = parser.read_header(&mut reader).map_err(|e| {
        let location = e.line().map_or_else(|| "header".to_string(), |l| format!("line {l}"));
        if !bytes.starts_with(b"ply") {
            fail(
                path,
                "",
                "is not a PLY file (it does not start with `ply`)",
                "give a PLY file, or rename the file to its real format",
            )
        } else {
            fail(path, location, format!("has a bad PLY header: {}", ply_message(&e)), "export the mesh again as PLY")
        }
    })?;
    let Some(vertex_def) = header.elements.get("vertex") else {
        return Err(fail(path, "header", "has no `vertex` element", FIX_HEADER));
    };
    for axis in ["x", "y", "z"] {
        match vertex_def.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => {
                return Err(fail(
                    path,
                    "header",
                    format!("the `vertex` property `{axis}` is a list, not a number"),
                    FIX_HEADER,
                ));
            }
            None => {
                return Err(fail(path, "header", format!("the `vertex` element has no property `{axis}`"), FIX_HEADER));
            }
        }
    }
    let Some(face_def) = header.elements.get("face") else {
        return Err(fail(path, "header", "has no faces (no `face` element)", "export the mesh with its faces"));
    };
    let Some(list) = PLY_FACE_LISTS.iter().find_map(|n| face_def.properties.get(*n)) else {
        return Err(fail(
            path,
            "header",
            "the `face` element has no `vertex_indices` (or `vertex_index`) list",
            FIX_HEADER,
        ));
    };
    match &list.data_type {
        PropertyType::List(_, ScalarType::Float | ScalarType::Double) => {
            return Err(fail(
                path,
                "header",
                format!("the face list `{}` holds floating-point numbers, not vertex indices", list.name),
                FIX_HEADER,
            ));
        }
        PropertyType::List(..) => {}
        PropertyType::Scalar(_) => {
            return Err(fail(
                path,
                "header",
                format!("the face property `{}` is a number, not a list", list.name),
                FIX_HEADER,
            ));
        }
    }
    let ascii = header.encoding == Encoding::Ascii;
    // Where element `k` of `name` is: its line in an ASCII file, its index in a binary one.
    let at = |name: &str, first_line: usize, k: usize| {
        if ascii { format!("line {}", first_line + k) } else { format!("{name}[{k}]") }
    };
    let mut vertices = (Vec::new(), 0);
    let mut face_items = (Vec::new(), 0);
    for (name, def) in &header.elements {
        let first_line = reader.line().max(1);
        let items = parser.read_payload_for_element(&mut reader, def, &header).map_err(|e| {
            let location = match e.line() {
                Some(l) if l >= first_line => at(name, first_line, l - first_line),
                _ => format!("element `{name}`"),
            };
            fail(
                path,
                location,
                format!("cannot read element `{name}`: {}", ply_message(&e)),
                "the file is truncated or does not match its header: export the mesh again as PLY",
            )
        })?;
        match name.as_str() {
            "vertex" => vertices = (items, first_line),
            "face" => face_items = (items, first_line),
            _ => {}
        }
    }
    let (vertices, vertex_line) = vertices;
    let (face_items, face_line) = face_items;
    let mut positions = Vec::with_capacity(vertices.len());
    for (k, v) in vertices.iter().enumerate() {
        if v.xyz.iter().any(|c| !c.is_finite()) {
            return Err(fail(
                path,
                at("vertex", vertex_line, k),
                format!("vertex {k} has a non-finite coordinate {}", show(v.xyz)),
                FIX_NON_FINITE,
            ));
        }
        positions.push(v.xyz);
    }
    let mut faces = Vec::with_capacity(face_items.len());
    for (k, f) in face_items.iter().enumerate() {
        if f.indices.len() < 3 {
            continue;
        }
        let mut face = Vec::with_capacity(f.indices.len());
        for &i in &f.indices {
            match u32::try_from(i) {
                Ok(v) if (v as usize) < positions.len() => face.push(v),
                _ => {
                    return Err(fail(
                        path,
                        at("face", face_line, k),
                        format!(
                            "face {k} refers to vertex {i}, but the file has {} vertices (numbered from 0)",
                            positions.len()
                        ),
                        "export the mesh again; its face indices do not match its vertices",
                    ));
                }
            }
        }
        faces.push(face);
    }
    Ok(vec![Object { name: stem(path), positions, faces }])
}

// ---------------------------------------------------------------------------------------------
// glTF / GLB
// ---------------------------------------------------------------------------------------------

type Matrix = [[f64; 4]; 4];

const IDENTITY: Matrix = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

const FIX_GLTF: &str = "export the model again as glTF 2.0 (.glb or .gltf)";

/// `a * b`, column-major (`m[column][row]`).
fn mul(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 4]; 4];
    for (c, column) in m.iter_mut().enumerate() {
        for (r, x) in column.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

/// `m * (p, 1)`.
fn apply(m: &Matrix, p: [f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (r, x) in out.iter_mut().enumerate() {
        *x = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    }
    out
}

/// The determinant of the linear part of `m`.
fn determinant(m: &Matrix) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2]) - m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2])
        + m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2])
}

/// How messages name a node.
fn node_label(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) if !n.is_empty() => format!("node \"{n}\""),
        _ => format!("node {}", node.index()),
    }
}

/// How messages name a buffer.
fn buffer_label(buffer: &gltf::Buffer) -> String {
    match buffer.name() {
        Some(n) if !n.is_empty() => format!("buffer {} (\"{n}\")", buffer.index()),
        _ => format!("buffer {}", buffer.index()),
    }
}

/// A node's local transform in f64: its `matrix` as given, or translation * rotation * scale.
fn local_matrix(path: &Path, node: &gltf::Node) -> Result<Matrix, InputError> {
    let m = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => matrix.map(|c| c.map(f64::from)),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let n = (x * x + y * y + z * z + w * w).sqrt();
            if !(n.is_finite() && n > 0.0) {
                return Err(fail(
                    path,
                    node_label(node),
                    format!("has the rotation {rotation:?}, which is not a unit quaternion"),
                    "give the node a valid rotation (x, y, z, w of length 1) and export again",
                ));
            }
            let (x, y, z, w) = (x / n, y / n, z / n, w / n);
            let [sx, sy, sz] = scale.map(f64::from);
            let [tx, ty, tz] = translation.map(f64::from);
            [
                [(1.0 - 2.0 * (y * y + z * z)) * sx, 2.0 * (x * y + z * w) * sx, 2.0 * (x * z - y * w) * sx, 0.0],
                [2.0 * (x * y - z * w) * sy, (1.0 - 2.0 * (x * x + z * z)) * sy, 2.0 * (y * z + x * w) * sy, 0.0],
                [2.0 * (x * z + y * w) * sz, 2.0 * (y * z - x * w) * sz, (1.0 - 2.0 * (x * x + y * y)) * sz, 0.0],
                [tx, ty, tz, 1.0],
            ]
        }
    };
    if m.iter().flatten().any(|c| !c.is_finite()) {
        return Err(fail(
            path,
            node_label(node),
            "has a non-finite transform",
            "fix the node's transform and export again",
        ));
    }
    Ok(m)
}

/// `%XX` escapes decoded, or `None` if there are none or they are malformed.
fn percent_decoded(s: &str) -> Option<String> {
    if !s.contains('%') {
        return None;
    }
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            out.push(u8::from_str_radix(s.get(i + 1..i + 3)?, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The bytes of one buffer: the GLB binary chunk, a base64 `data:` URI, or a file next to the glTF.
fn load_buffer<'g>(path: &Path, gltf: &'g gltf::Gltf, buffer: &gltf::Buffer) -> Result<Cow<'g, [u8]>, InputError> {
    let label = buffer_label(buffer);
    let data: Cow<'g, [u8]> = match buffer.source() {
        gltf::buffer::Source::Bin => match gltf.blob.as_deref() {
            Some(blob) => Cow::Borrowed(blob),
            None => {
                return Err(fail(
                    path,
                    label,
                    "refers to the binary chunk of a GLB file, but the file has none",
                    "export the model again as .glb (or as .gltf with its .bin file)",
                ));
            }
        },
        gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
            let Some((head, payload)) = uri.split_once(',') else {
                return Err(fail(path, label, "has a `data:` URI without a `,`", FIX_GLTF));
            };
            if !head.ends_with(";base64") {
                return Err(fail(path, label, "has a `data:` URI that is not base64", FIX_GLTF));
            }
            use base64::Engine as _;
            match base64::engine::general_purpose::STANDARD.decode(payload) {
                Ok(d) => Cow::Owned(d),
                Err(e) => {
                    return Err(fail(path, label, format!("has base64 data that does not decode: {e}"), FIX_GLTF));
                }
            }
        }
        gltf::buffer::Source::Uri(uri) if uri.contains("://") => {
            return Err(fail(
                path,
                label,
                format!("refers to `{uri}`, which is not a file on this computer"),
                "download the buffer next to the .gltf file and refer to it by its file name, or export a .glb",
            ));
        }
        gltf::buffer::Source::Uri(uri) => {
            let folder = path.parent().unwrap_or(Path::new(""));
            let file = folder.join(uri);
            let read = std::fs::read(&file).or_else(|e| match percent_decoded(uri) {
                Some(decoded) => std::fs::read(folder.join(decoded)).map_err(|_| e),
                None => Err(e),
            });
            match read {
                Ok(d) => Cow::Owned(d),
                Err(e) => {
                    return Err(fail(
                        path,
                        label,
                        format!("refers to the file {}, which cannot be read: {e}", file.display()),
                        "put the buffer file (.bin) next to the .gltf file under that name, or export a single .glb",
                    ));
                }
            }
        }
    };
    if data.len() < buffer.length() {
        return Err(fail(
            path,
            buffer_label(buffer),
            format!("holds {} bytes, but the file declares {} (byteLength)", data.len(), buffer.length()),
            "the buffer is truncated: export the model again",
        ));
    }
    Ok(data)
}

/// What an accessor read here must hold.
#[derive(Clone, Copy, PartialEq)]
enum Want {
    Positions,
    Indices,
}

/// The buffers an accessor's data lie in.
fn accessor_buffers(accessor: &gltf::Accessor, out: &mut BTreeSet<usize>) {
    if let Some(view) = accessor.view() {
        out.insert(view.buffer().index());
    }
    if let Some(sparse) = accessor.sparse() {
        out.insert(sparse.indices().view().buffer().index());
        out.insert(sparse.values().view().buffer().index());
    }
}

/// Check that `count` elements of `size` bytes, `stride` apart from `offset`, lie in the buffer view
/// and the view in its loaded buffer: the gltf reader slices without checking.
fn check_range(
    path: &Path,
    location: &str,
    view: &gltf::buffer::View,
    buffers: &[Option<Cow<[u8]>>],
    (offset, stride, count, size): (usize, usize, usize, usize),
) -> Result<(), InputError> {
    let loaded = buffers.get(view.buffer().index()).and_then(|b| b.as_ref()).map_or(0, |b| b.len());
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > loaded) {
        return Err(fail(
            path,
            location,
            format!(
                "uses buffer view {} (bytes {}..+{}), which reaches past the end of {} ({loaded} bytes)",
                view.index(),
                view.offset(),
                view.length(),
                buffer_label(&view.buffer())
            ),
            "the buffer is truncated or the file is damaged: export the model again",
        ));
    }
    if stride < size {
        return Err(fail(
            path,
            location,
            format!("has elements of {size} bytes but a byte stride of {stride}"),
            "export the model again",
        ));
    }
    let end = stride.checked_mul(count - 1).and_then(|x| x.checked_add(size)).and_then(|x| x.checked_add(offset));
    if end.is_none_or(|end| end > view.length()) {
        return Err(fail(
            path,
            location,
            format!(
                "has {count} elements of {size} bytes from byte {offset}, more than buffer view {} holds ({} bytes)",
                view.index(),
                view.length()
            ),
            "the file is damaged: export the model again",
        ));
    }
    Ok(())
}

/// Check an accessor before the gltf reader reads it (types, counts, byte ranges). `Ok(false)`: it
/// has no elements.
fn check_accessor(
    path: &Path,
    accessor: &gltf::Accessor,
    buffers: &[Option<Cow<[u8]>>],
    want: Want,
) -> Result<bool, InputError> {
    use gltf::accessor::{DataType, Dimensions};
    let location = format!("accessor {}", accessor.index());
    let (data_type, dimensions) = (accessor.data_type(), accessor.dimensions());
    let size = match want {
        Want::Positions if data_type == DataType::F32 && dimensions == Dimensions::Vec3 => 12,
        Want::Positions => {
            return Err(fail(
                path,
                location,
                format!("holds POSITION as {dimensions:?} of {data_type:?}; only VEC3 of 32-bit floats is read"),
                "export the model without mesh quantization or compression",
            ));
        }
        Want::Indices if dimensions == Dimensions::Scalar => match data_type {
            DataType::U8 => 1,
            DataType::U16 => 2,
            DataType::U32 => 4,
            _ => {
                return Err(fail(
                    path,
                    location,
                    format!("holds indices as {data_type:?}; glTF indices are unsigned integers"),
                    FIX_GLTF,
                ));
            }
        },
        Want::Indices => {
            return Err(fail(
                path,
                location,
                format!("holds indices as {dimensions:?}; glTF indices are SCALAR"),
                FIX_GLTF,
            ));
        }
    };
    let count = accessor.count();
    if count == 0 {
        return Ok(false);
    }
    match accessor.sparse() {
        None => {
            let Some(view) = accessor.view() else {
                return Err(fail(
                    path,
                    location,
                    "has no buffer view (its data is compressed by an extension, or all zeros)",
                    "export the model without mesh compression (Draco, meshopt)",
                ));
            };
            let stride = view.stride().unwrap_or(size);
            check_range(path, &location, &view, buffers, (accessor.offset(), stride, count, size))?;
        }
        Some(sparse) => {
            if let Some(view) = accessor.view() {
                let stride = view.stride().unwrap_or(size);
                check_range(path, &location, &view, buffers, (accessor.offset(), stride, count, size))?;
            } else if count > 1 << 26 {
                // Without a buffer view the reader makes up `count` zeros: no file data bounds it.
                return Err(fail(
                    path,
                    location,
                    format!("is sparse without a buffer view and declares {count} elements"),
                    FIX_GLTF,
                ));
            }
            let n = sparse.count();
            if n == 0 {
                return Err(fail(path, location, "is sparse with a count of 0", FIX_GLTF));
            }
            let indices = sparse.indices();
            let view = indices.view();
            let index_size = indices.index_type().size();
            let stride = view.stride().unwrap_or(index_size);
            check_range(
                path,
                &format!("{location} (sparse indices)"),
                &view,
                buffers,
                (indices.offset(), stride, n, index_size),
            )?;
            let values = sparse.values();
            let view = values.view();
            let stride = view.stride().unwrap_or(size);
            check_range(
                path,
                &format!("{location} (sparse values)"),
                &view,
                buffers,
                (values.offset(), stride, n, size),
            )?;
        }
    }
    Ok(true)
}

/// Parse and validate, as `Gltf::from_slice` does but letting POSITION accessors go without the
/// `min`/`max` the spec asks for and many exporters leave out.
fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<gltf::Gltf, InputError> {
    use gltf::json::validation::Validate;
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if bytes.starts_with(b"glTF") {
        // The crate subtracts 12 from the declared length without checking it.
        let declared = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        if declared.is_none_or(|n| n < 12) {
            return Err(fail(path, "GLB header", "is truncated or declares a length shorter than itself", FIX_GLTF));
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) => fail(
            path,
            format!("JSON line {}, column {}", e.line(), e.column()),
            format!("is not valid glTF JSON: {e}"),
            FIX_GLTF,
        ),
        gltf::Error::Binary(e) => fail(path, "", format!("is not a valid GLB file: {e}"), FIX_GLTF),
        e => fail(path, "", format!("cannot be read as glTF: {e}"), FIX_GLTF),
    })?;
    let root = gltf.document.as_json();
    // gltf-json's own check of POSITION's min/max indexes the accessors before bounds are checked
    // (and panics): check the POSITION references first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= root.accessors.len()
            {
                return Err(fail(
                    path,
                    format!("meshes[{m}].primitives[{p}].attributes[\"POSITION\"]"),
                    format!(
                        "refers to accessor {}, but the file has {} accessors",
                        index.value(),
                        root.accessors.len()
                    ),
                    FIX_GLTF,
                ));
            }
        }
    }
    let mut problems: Vec<(String, gltf::json::validation::Error)> = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |at: &dyn Fn() -> gltf::json::Path, error| {
        let at = at().to_string();
        if !(at.ends_with("[\"POSITION\"].min") || at.ends_with("[\"POSITION\"].max")) {
            problems.push((at, error));
        }
    });
    if let Some((at, error)) = problems.first() {
        let more =
            if problems.len() > 1 { format!(" (and {} more problems)", problems.len() - 1) } else { String::new() };
        let fix = if at.starts_with("extensionsRequired") {
            "export the model without that extension (e.g. without Draco or meshopt compression or mesh quantization)"
        } else {
            FIX_GLTF
        };
        return Err(fail(path, at.clone(), format!("is not valid glTF: {error}{more}"), fix));
    }
    Ok(gltf)
}

fn read_gltf(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
    use gltf::mesh::Mode;
    let gltf = parse_gltf(path, bytes)?;
    let document = &gltf.document;

    // The nodes to walk from: the default scene's, else the first scene's, else every root node.
    let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut child = vec![false; document.nodes().len()];
            for node in document.nodes() {
                for c in node.children() {
                    child[c.index()] = true;
                }
            }
            document.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    // Depth first, parents before children, in file order; world = parent * local.
    let mut placed: Vec<(gltf::Node, Matrix)> = Vec::new();
    let mut seen = vec![false; document.nodes().len()];
    let mut stack: Vec<(gltf::Node, Matrix)> = roots.into_iter().rev().map(|n| (n, IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(fail(
                path,
                node_label(&node),
                "is reached twice in the node hierarchy (a cycle, or a node with two parents)",
                "make the node hierarchy a tree (each node under at most one parent) and export again",
            ));
        }
        let world = mul(&parent, &local_matrix(path, &node)?);
        if node.mesh().is_some() {
            placed.push((node.clone(), world));
        }
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }

    let triangles = |mode: Mode| matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan);
    // Load only the buffers the placed triangle primitives use.
    let mut needed = BTreeSet::new();
    for (node, _) in &placed {
        let Some(mesh) = node.mesh() else { continue };
        for primitive in mesh.primitives().filter(|p| triangles(p.mode())) {
            if let Some(a) = primitive.get(&gltf::Semantic::Positions) {
                accessor_buffers(&a, &mut needed);
            }
            if let Some(a) = primitive.indices() {
                accessor_buffers(&a, &mut needed);
            }
        }
    }
    let mut buffers: Vec<Option<Cow<[u8]>>> = vec![None; document.buffers().len()];
    for buffer in document.buffers().filter(|b| needed.contains(&b.index())) {
        buffers[buffer.index()] = Some(load_buffer(path, &gltf, &buffer)?);
    }

    let mut objects = Vec::new();
    for (node, world) in &placed {
        let Some(mesh) = node.mesh() else { continue };
        let name = match (node.name(), mesh.name()) {
            (Some(n), _) if !n.is_empty() => n.to_string(),
            (_, Some(n)) if !n.is_empty() => n.to_string(),
            _ => format!("node {}", node.index()),
        };
        let flip = determinant(world) < 0.0;
        let mut object = Object { name, ..Object::default() };
        for primitive in mesh.primitives() {
            if !triangles(primitive.mode()) {
                continue;
            }
            let here = format!("{}, mesh {} primitive {}", node_label(node), mesh.index(), primitive.index());
            let Some(accessor) = primitive.get(&gltf::Semantic::Positions) else {
                return Err(fail(path, here, "has no POSITION attribute", FIX_GLTF));
            };
            if !check_accessor(path, &accessor, &buffers, Want::Positions)? {
                continue;
            }
            let index_accessor = primitive.indices();
            if let Some(a) = &index_accessor
                && !check_accessor(path, a, &buffers, Want::Indices)?
            {
                continue;
            }
            let reader = primitive.reader(|b| buffers.get(b.index()).and_then(|d| d.as_deref()));
            let raw: Vec<[f32; 3]> = reader.read_positions().map(Iterator::collect).unwrap_or_default();
            if raw.len() != accessor.count() {
                return Err(fail(
                    path,
                    format!("accessor {}", accessor.index()),
                    format!("gives {} positions of the {} it declares", raw.len(), accessor.count()),
                    "the file is damaged: export the model again",
                ));
            }
            let n = raw.len();
            let indices: Vec<u32> = match (&index_accessor, reader.read_indices()) {
                (None, _) => (0..n as u32).collect(),
                (Some(_), Some(r)) => r.into_u32().collect(),
                (Some(a), None) => {
                    return Err(fail(
                        path,
                        format!("accessor {}", a.index()),
                        "cannot be read",
                        "export the model again",
                    ));
                }
            };
            let location = |k: usize| match &index_accessor {
                Some(a) => format!("{here}: accessor {} index {k}", a.index()),
                None => format!("{here}: vertex {k}"),
            };
            if let Some((k, &v)) = indices.iter().enumerate().find(|(_, v)| **v as usize >= n) {
                return Err(fail(
                    path,
                    location(k),
                    format!("refers to vertex {v}, but accessor {} has {n} positions", accessor.index()),
                    "the file is damaged: export the model again",
                ));
            }
            let base = object.positions.len();
            for (k, p) in raw.iter().enumerate() {
                let p = p.map(|c| c as f64);
                if p.iter().any(|c| !c.is_finite()) {
                    return Err(fail(
                        path,
                        format!("accessor {}: vertex {k}", accessor.index()),
                        format!("has a non-finite coordinate {}", show(p)),
                        FIX_NON_FINITE,
                    ));
                }
                let q = apply(world, p);
                if q.iter().any(|c| !c.is_finite()) {
                    return Err(fail(
                        path,
                        format!("{here}: vertex {k}"),
                        format!("is moved to a non-finite position {} by the node transforms", show(q)),
                        "fix the node transforms and export again",
                    ));
                }
                object.positions.push(q);
            }
            let base = u32::try_from(base)
                .ok()
                .filter(|b| b.checked_add(n as u32).is_some())
                .ok_or_else(|| fail(path, here.clone(), "has more than 4294967295 vertices", "split the model"))?;
            let corner = |i: usize| base + indices[i];
            let mut push = |a: usize, b: usize, c: usize| {
                let (b, c) = if flip { (c, b) } else { (b, c) };
                object.faces.push(vec![corner(a), corner(b), corner(c)]);
            };
            match primitive.mode() {
                Mode::TriangleStrip => {
                    for i in 0..indices.len().saturating_sub(2) {
                        if i % 2 == 0 { push(i, i + 1, i + 2) } else { push(i, i + 2, i + 1) }
                    }
                }
                Mode::TriangleFan => {
                    for i in 1..indices.len().saturating_sub(1) {
                        push(0, i, i + 1);
                    }
                }
                _ => {
                    for i in (0..indices.len() / 3).map(|t| 3 * t) {
                        push(i, i + 1, i + 2);
                    }
                }
            }
        }
        objects.push(object);
    }
    Ok(objects)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A private folder for one test, removed when the test ends (also when it fails).
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(test: &str) -> Self {
            let dir = std::env::temp_dir().join(format!("decant-mesh-formats-{}-{test}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }

        fn file(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
            let path = self.0.join(name);
            std::fs::write(&path, bytes).unwrap();
            path
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn err(path: &Path) -> String {
        let e = read(path).expect_err("the file should be refused");
        let text = e.to_string();
        assert!(text.contains(&path.display().to_string()), "the message names the file: {text}");
        assert!(!e.fix.is_empty(), "the message has a fix: {text}");
        text
    }

    fn face_sizes(o: &Object) -> Vec<usize> {
        o.faces.iter().map(Vec::len).collect()
    }

    /// The corners of face `f` of `o`.
    fn corners(o: &Object, f: usize) -> Vec<[f64; 3]> {
        o.faces[f].iter().map(|&i| o.positions[i as usize]).collect()
    }

    #[test]
    fn extensions() {
        assert!(is_mesh_path(Path::new("a/cup.OBJ")));
        assert!(is_mesh_path(Path::new("cup.glb")));
        assert!(!is_mesh_path(Path::new("cup.json")));
        assert!(!is_mesh_path(Path::new("cup")));
        assert_eq!(EXTENSIONS, ["obj", "stl", "ply", "gltf", "glb"]);
    }

    #[test]
    fn obj_two_objects_quad_negative_indices() {
        let s = Scratch::new("obj_two");
        let path = s.file(
            "two.obj",
            "# two objects\nmtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1\n\
             o a\nusemtl nothing\nf 1 2 3 4\n# comment\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\nl 1 2 3\n",
        );
        let objects = read(&path).unwrap();
        assert_eq!(objects.len(), 2);
        assert_eq!(objects[0].name, "a");
        assert_eq!(face_sizes(&objects[0]), [4]);
        assert_eq!(corners(&objects[0], 0), [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(objects[1].name, "b");
        // The polyline `l 1 2 3` is not a face.
        assert_eq!(face_sizes(&objects[1]), [3]);
        assert_eq!(corners(&objects[1], 0), [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]);
        assert_eq!(objects[1].positions.len(), 3, "a tobj model keeps only the vertices its faces use");
    }

    #[test]
    fn obj_groups_names_and_w() {
        let s = Scratch::new("obj_groups");
        // `g` splits like `o`, the `o` name is lost; w divides; faces before any name take the stem;
        // a pentagon stays a pentagon; v/vt/vn corners.
        let path = s.file(
            "vase.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n\
             o cup\ng body\nv 2 4 6 2\nv 2 0 0\nv 2 2 0\nv 1 3 0\nf 1 5 6 7 4\ng handle\nf 2 3 4\n",
        );
        let objects = read(&path).unwrap();
        let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["vase", "body", "handle"]);
        assert_eq!(face_sizes(&objects[1]), [5]);
        assert_eq!(corners(&objects[2], 0)[2], [1.0, 2.0, 3.0], "v 2 4 6 2 is read as (1, 2, 3)");
    }

    #[test]
    fn obj_errors() {
        let s = Scratch::new("obj_errors");
        let text = err(&s.file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"));
        assert!(text.contains("line 4") && text.contains("vertex 4"), "{text}");
        let text = err(&s.file("back.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\no x\nv 1 1 1\n"));
        assert!(text.contains("line 4"), "{text}");
        let text = err(&s.file("word.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"));
        assert!(text.contains("line 4"), "{text}");
        let text = err(&s.file("short.obj", "# c\nv 0 0\nv 1 0 0\n"));
        assert!(text.contains("line 2"), "{text}");
        let text = err(&s.file("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"));
        assert!(text.contains("line 2") && text.contains("non-finite"), "{text}");
        let text = err(&s.file("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\nf 1 2\n"));
        assert!(text.contains("has no faces"), "{text}");
        let text = err(&s.file("empty.obj", ""));
        assert!(text.contains("is empty"), "{text}");
    }

    fn tetrahedron() -> Vec<stl_io::Triangle> {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let t = |a: usize, b: usize, c: usize| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0, 0.0, 0.0]),
            vertices: [stl_io::Vertex::new(v[a]), stl_io::Vertex::new(v[b]), stl_io::Vertex::new(v[c])],
        };
        vec![t(0, 2, 1), t(0, 1, 3), t(0, 3, 2), t(1, 2, 3)]
    }

    fn check_tetrahedron(objects: &[Object], name: &str) {
        assert_eq!(objects.len(), 1);
        let o = &objects[0];
        assert_eq!(o.name, name);
        assert_eq!(face_sizes(o), [3, 3, 3, 3]);
        assert_eq!(o.positions.len(), 4, "corners are welded by position");
        for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
            assert!(o.positions.contains(&p), "{p:?} in {:?}", o.positions);
        }
        assert_eq!(corners(o, 3), [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    }

    #[test]
    fn stl_binary_and_ascii() {
        let s = Scratch::new("stl");
        let mut binary = Vec::new();
        stl_io::write_stl(&mut binary, tetrahedron().iter()).unwrap();
        check_tetrahedron(&read(&s.file("tet.stl", &binary)).unwrap(), "tet");
        // A binary header that starts with "solid" (as some CAD programs write it).
        let mut solid = binary.clone();
        solid[..11].copy_from_slice(b"solid parts");
        check_tetrahedron(&read(&s.file("solid.STL", &solid)).unwrap(), "solid");

        let facet = |a: [f32; 3], b: [f32; 3], c: [f32; 3]| {
            format!(
                "  facet normal 0 0 0\n    outer loop\n      vertex {} {} {}\n      vertex {} {} {}\n      vertex {} {} {}\n    endloop\n  endfacet\n",
                a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]
            )
        };
        let body: String =
            tetrahedron().iter().map(|t| facet(t.vertices[0].0, t.vertices[1].0, t.vertices[2].0)).collect();
        check_tetrahedron(&read(&s.file("ascii.stl", format!("solid tet\n{body}endsolid tet\n"))).unwrap(), "ascii");
        // A bare `solid` line, CRLF line ends, -0 for 0 and no `endsolid`.
        let crlf = format!("solid\r\n{}", body.replace("vertex 0 0 0", "vertex -0 0 -0").replace('\n', "\r\n"));
        check_tetrahedron(&read(&s.file("bare.stl", crlf)).unwrap(), "bare");

        let text = err(&s.file("cut.stl", &binary[..binary.len() - 20]));
        assert!(text.contains("faces[3]"), "{text}");
        let text = err(&s.file(
            "bad.stl",
            format!("solid x\n{}", facet([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]).replace("outer loop", "outer")),
        ));
        assert!(text.contains("faces[0]"), "{text}");
        let mut nan = binary.clone();
        nan[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
        let text = err(&s.file("nan.stl", &nan));
        assert!(text.contains("faces[0], vertex 0") && text.contains("non-finite"), "{text}");
        let text = err(&s.file("none.stl", [0u8; 84]));
        assert!(text.contains("has no faces"), "{text}");
        err(&s.file("tiny.stl", "abc"));
    }

    #[test]
    fn ply_ascii_cube() {
        let s = Scratch::new("ply_ascii");
        let path = s.file(
            "cube.ply",
            "ply\nformat ascii 1.0\ncomment a cube\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
             property uchar red\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n\
             0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0 0 1 1\n1 0 1 1\n1 1 1 1\n0 1 1 1\n\
             4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n",
        );
        let objects = read(&path).unwrap();
        assert_eq!(objects.len(), 1);
        let o = &objects[0];
        assert_eq!(o.name, "cube");
        assert_eq!(o.positions.len(), 8);
        assert_eq!(o.positions[6], [1.0, 1.0, 1.0]);
        assert_eq!(face_sizes(o), [4; 6]);
        assert_eq!(o.faces[1], [4, 5, 6, 7]);

        let bad = std::fs::read_to_string(&path).unwrap().replace("4 3 0 4 7", "4 3 0 4 8");
        let text = err(&s.file("bad.ply", bad));
        assert!(text.contains("line 25") && text.contains("vertex 8"), "{text}");
        let cut = std::fs::read_to_string(&path).unwrap().replace("4 3 0 4 7\n", "");
        let text = err(&s.file("cut.ply", cut));
        assert!(text.contains("face"), "{text}");
        let points = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
        let text = err(&s.file("points.ply", points));
        assert!(text.contains("has no faces"), "{text}");
        err(&s.file("not.ply", "solid x\n"));
    }

    /// A tetrahedron as a binary PLY: `float` x y z in little endian or `double` in big endian.
    fn binary_ply(big_endian: bool) -> Vec<u8> {
        let (format, scalar) =
            if big_endian { ("binary_big_endian", "double") } else { ("binary_little_endian", "float") };
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty {scalar} x\nproperty {scalar} y\nproperty {scalar} z\n\
             element face 4\nproperty list uchar uint vertex_indices\nend_header\n"
        )
        .into_bytes();
        for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5f32]] {
            for c in p {
                if big_endian {
                    bytes.extend_from_slice(&f64::from(c).to_be_bytes());
                } else {
                    bytes.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        for f in [[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] {
            bytes.push(3);
            for i in f {
                bytes.extend_from_slice(&if big_endian { i.to_be_bytes() } else { i.to_le_bytes() });
            }
        }
        bytes
    }

    #[test]
    fn ply_binary() {
        let s = Scratch::new("ply_binary");
        for big_endian in [false, true] {
            let o = &read(&s.file("tet.ply", binary_ply(big_endian))).unwrap()[0];
            assert_eq!(o.positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]]);
            assert_eq!(o.faces, [vec![0, 2, 1], vec![0, 1, 3], vec![0, 3, 2], vec![1, 2, 3]]);
        }
        let bytes = binary_ply(false);
        let text = err(&s.file("cut.ply", &bytes[..bytes.len() - 6]));
        assert!(text.contains("face[3]"), "{text}");
        let mut nan = bytes.clone();
        let start = bytes.len() - 4 * 13 - 4 * 12 + 12;
        nan[start..start + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
        let text = err(&s.file("inf.ply", nan));
        assert!(text.contains("vertex[1]") && text.contains("non-finite"), "{text}");
    }

    /// A glTF document with one mesh of one triangle (u16 indices) in buffer 0 (42 bytes: positions
    /// then indices) and the nodes given, plus the buffer bytes.
    fn gltf_json(buffer: &str, nodes: &str, scene_nodes: &str) -> String {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":{scene_nodes}}}],"nodes":{nodes},
            "meshes":[{{"name":"tri","primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "buffers":[{buffer}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}},
                         {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}]}}"#
        )
    }

    fn triangle_bytes() -> Vec<u8> {
        let mut bin = Vec::new();
        for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
        for i in [0u16, 1, 2] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        bin
    }

    fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
        let mut json = json.as_bytes().to_vec();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = bin.to_vec();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend_from_slice(&0x4654_6C67u32.to_le_bytes());
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&bin);
        out
    }

    #[test]
    fn glb_translated_scaled() {
        let s = Scratch::new("glb");
        let nodes = r#"[{"name":"cup","mesh":0,"translation":[1,2,3],"scale":[2,2,2]}]"#;
        let json = gltf_json(r#"{"byteLength":42}"#, nodes, "[0]");
        let path = s.file("cup.glb", glb(&json, &triangle_bytes()));
        let objects = read(&path).unwrap();
        assert_eq!(objects.len(), 1);
        assert_eq!(objects[0].name, "cup");
        assert_eq!(objects[0].positions, [[1.0, 2.0, 3.0], [3.0, 2.0, 3.0], [1.0, 4.0, 3.0]]);
        assert_eq!(objects[0].faces, [vec![0, 1, 2]]);

        // Mirrored: the triangle is turned over.
        let nodes = r#"[{"mesh":0,"scale":[-1,1,1]}]"#;
        let path = s.file("mirror.glb", glb(&gltf_json(r#"{"byteLength":42}"#, nodes, "[0]"), &triangle_bytes()));
        let o = &read(&path).unwrap()[0];
        assert_eq!(o.name, "tri");
        assert_eq!(o.faces, [vec![0, 2, 1]]);

        let text = err(&s.file("cut.glb", &glb(&json, &triangle_bytes())[..60]));
        assert!(text.contains("GLB"), "{text}");
        let text = err(&s.file("short.glb", glb(&json, &triangle_bytes()[..30])));
        assert!(text.contains("buffer 0"), "{text}");
        let bad_index = triangle_bytes().iter().take(36).copied().chain([0, 0, 1, 0, 7, 0]).collect::<Vec<u8>>();
        let text = err(&s.file("index.glb", glb(&json, &bad_index)));
        assert!(text.contains("index 2") && text.contains("vertex 7"), "{text}");
    }

    #[test]
    fn gltf_data_uri_and_bin_file() {
        use base64::Engine as _;
        let s = Scratch::new("gltf");
        // A parent moves, a child scales and holds the mesh: world = parent * child.
        let nodes = r#"[{"name":"parent","translation":[10,0,0],"children":[1]},{"mesh":0,"scale":[1,1,3]}]"#;
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(triangle_bytes())
        );
        let path = s.file("data.gltf", gltf_json(&format!(r#"{{"byteLength":42,"uri":"{uri}"}}"#), nodes, "[0]"));
        let objects = read(&path).unwrap();
        assert_eq!(objects.len(), 1);
        assert_eq!(objects[0].name, "tri");
        assert_eq!(objects[0].positions, [[10.0, 0.0, 0.0], [11.0, 0.0, 0.0], [10.0, 1.0, 0.0]]);

        s.file("tri angle.bin", triangle_bytes());
        let nodes = r#"[{"name":"t","mesh":0}]"#;
        let path = s.file("file.gltf", gltf_json(r#"{"byteLength":42,"uri":"tri%20angle.bin"}"#, nodes, "[0]"));
        let o = &read(&path).unwrap()[0];
        assert_eq!(o.name, "t");
        assert_eq!(o.positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);

        let path = s.file("gone.gltf", gltf_json(r#"{"byteLength":42,"uri":"gone.bin"}"#, nodes, "[0]"));
        let text = err(&path);
        assert!(text.contains("buffer 0") && text.contains("gone.bin"), "{text}");
        let cycle = r#"[{"mesh":0,"children":[1]},{"children":[0]}]"#;
        let text =
            err(&s.file("cycle.gltf", gltf_json(&format!(r#"{{"byteLength":42,"uri":"{uri}"}}"#), cycle, "[0]")));
        assert!(text.contains("node 0"), "{text}");
        let text = err(&s.file("json.gltf", "{\"asset\":"));
        assert!(text.contains("JSON line 1"), "{text}");
    }

    #[test]
    fn unknown_extension() {
        let s = Scratch::new("unknown");
        let text = err(&s.file("cup.txt", "v 0 0 0\n"));
        assert!(text.contains(".txt"), "{text}");
        err(&s.0.join("missing.obj"));
    }
}
