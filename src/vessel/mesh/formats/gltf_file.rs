//! glTF and GLB, read by `gltf` without its `import` feature (what it does that is easy to miss:
//! the module docs of [`super`]).

use super::*;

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

/// The objects of a glTF or GLB file: one per mesh node, in world coordinates of the scene.
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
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
