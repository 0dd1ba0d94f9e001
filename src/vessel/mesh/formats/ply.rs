//! PLY, read by `ply-rs-bw` (what it does that is easy to miss: the module docs of [`super`]).

use super::*;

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

/// The one object of a PLY file: its `vertex` x, y, z and its `face` index lists.
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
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
