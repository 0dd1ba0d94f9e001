//! STL, read by `stl_io` (what it does that is easy to miss: the module docs of [`super`]).

use super::*;

/// The one object of an STL file, binary or ASCII, its corners welded (`-0.0` as `0.0`).
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<Vec<Object>, InputError> {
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
