//! OBJ, read by `tobj` (what it does that is easy to miss: the module docs of [`super`]).

use super::*;

/// tobj's name for faces before any `o` or `g`.
const TOBJ_UNNAMED: &str = "unnamed_object";

/// The objects of an OBJ file: one per `o` or `g` model with faces (the file stem for faces before any).
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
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
