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

mod gltf_file;
mod obj;
mod ply;
mod stl;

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
        "obj" => obj::read(path, &bytes)?,
        "stl" => stl::read(path, &bytes)?,
        "ply" => ply::read(path, &bytes)?,
        _ => gltf_file::read(path, &bytes)?,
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
