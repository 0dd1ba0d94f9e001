//! Mesh repair with a report: weld, drop degenerate and duplicate triangles, remove internal
//! membranes, orient every connected piece consistently (see `README.md` here).

use crate::vessel::hull::IndexMap;

use glam::DVec3;
use serde::Serialize;

use super::{Frame, Mesh};
use crate::input::InputError;

/// Vertices closer than this share of the mesh's bounds diagonal are welded.
pub const WELD: f64 = 1e-6;

/// One repair made to a mesh, for `vessel info`'s `repairs`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Repair {
    /// What was done (`weld`, `degenerate`, `duplicate`, `t_junction`, `membrane`, `fin`, `orient`,
    /// `cut`, `warped` (said, not changed), `figure_eight`, `hole`, `rim`).
    pub kind: String,
    /// How many vertices, triangles, loops or points it concerned.
    pub count: usize,
    /// What it did, in words (positions in the file's units and axes).
    pub detail: String,
    /// The most it can have changed the cavity's volume, cc (0: it changed no enclosed volume).
    pub volume_change: f64,
}

impl Repair {
    /// A repair record.
    pub fn new(kind: &str, count: usize, detail: impl Into<String>, volume_change: f64) -> Repair {
        Repair { kind: kind.into(), count, detail: detail.into(), volume_change }
    }
}

/// The edges of a triangle mesh: each undirected edge with the triangles using it.
pub struct Edges {
    /// (smaller, larger) vertex pair → triangles.
    faces: IndexMap<(u32, u32), Faces>,
}

/// The triangles on one edge: two kept inline (an edge of a closed surface), more beside.
#[derive(Clone, Debug, Default)]
pub struct Faces {
    two: [u32; 2],
    n: u32,
    more: Vec<u32>,
}

impl Faces {
    fn push(&mut self, t: u32) {
        if (self.n as usize) < 2 {
            self.two[self.n as usize] = t;
        } else {
            self.more.push(t);
        }
        self.n += 1;
    }

    /// How many triangles use the edge.
    pub fn len(&self) -> usize {
        self.n as usize
    }

    /// Whether no triangle uses it (never, for an edge of the map).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The triangles, in the order they were added.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.two[..(self.n as usize).min(2)].iter().chain(&self.more).copied()
    }

    /// The `k`-th triangle.
    pub fn get(&self, k: usize) -> u32 {
        if k < 2 { self.two[k] } else { self.more[k - 2] }
    }
}

impl Edges {
    /// The edge map of `triangles`.
    pub fn of(triangles: &[[u32; 3]]) -> Edges {
        let mut faces: IndexMap<(u32, u32), Faces> = IndexMap::default();
        faces.reserve(triangles.len() * 3 / 2 + 16);
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                faces.entry(key(tri[k], tri[(k + 1) % 3])).or_default().push(t as u32);
            }
        }
        Edges { faces }
    }

    /// How many triangles use the edge (a, b).
    pub fn valence(&self, a: u32, b: u32) -> usize {
        self.faces.get(&key(a, b)).map_or(0, Faces::len)
    }

    /// The triangles on the edge (a, b) (an edge of the mesh).
    pub fn on(&self, a: u32, b: u32) -> &Faces {
        &self.faces[&key(a, b)]
    }

    /// Every edge with its triangles.
    pub fn iter(&self) -> impl Iterator<Item = (&(u32, u32), &Faces)> {
        self.faces.iter()
    }
}

/// An undirected edge's key.
pub fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Repair `mesh` in place and say what was done. Errors: a surface that cannot be oriented.
pub fn repair(mesh: &mut Mesh, frame: &Frame, file: &std::path::Path) -> Result<Vec<Repair>, InputError> {
    let mut repairs = Vec::new();
    let tol = WELD * mesh.diagonal();
    let area: f64 = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum();
    let merged = weld(mesh, tol);
    if merged > 0 {
        repairs.push(Repair::new(
            "weld",
            merged,
            format!(
                "{merged} vertices welded to another within {} {} ({WELD:e} of the mesh's size)",
                super::short(frame.height_to_file(tol)),
                frame.units.symbol()
            ),
            tol * area,
        ));
    }
    let degenerate = drop_degenerate(mesh, tol);
    if degenerate > 0 {
        repairs.push(Repair::new("degenerate", degenerate, format!("{degenerate} triangles of no area dropped"), 0.0));
    }
    let duplicates = drop_duplicates(mesh);
    if duplicates > 0 {
        repairs.push(Repair::new(
            "duplicate",
            duplicates,
            format!("{duplicates} triangles repeating another's corners dropped"),
            0.0,
        ));
    }
    let split = split_t_junctions(mesh, tol);
    if split > 0 {
        repairs.push(Repair::new(
            "t_junction",
            split,
            format!("{split} open edges split at a vertex lying on them (a seam whose two sides were cut at different points)"),
            0.0,
        ));
    }
    if let Some(r) = remove_membranes(mesh, frame, file)? {
        repairs.push(r);
    }
    if let Some(r) = remove_fins(mesh, frame) {
        repairs.push(r);
    }
    let flipped = orient(mesh, frame, file)?;
    if flipped > 0 {
        repairs.push(Repair::new(
            "orient",
            flipped,
            format!("{flipped} triangles turned to face the way their neighbours do"),
            0.0,
        ));
    }
    drop_unused(mesh);
    Ok(repairs)
}

/// Weld vertices within `tol` of an earlier one (grid hashing, in file order); returns how many
/// were merged.
pub fn weld(mesh: &mut Mesh, tol: f64) -> usize {
    if tol <= 0.0 {
        return 0;
    }
    let cell = |p: DVec3| ((p.x / tol).floor() as i64, (p.y / tol).floor() as i64, (p.z / tol).floor() as i64);
    let mut grid: IndexMap<(i64, i64, i64), Vec<u32>> =
        IndexMap::with_capacity_and_hasher(mesh.positions.len(), Default::default());
    let mut to: Vec<u32> = Vec::with_capacity(mesh.positions.len());
    let mut kept: Vec<DVec3> = Vec::with_capacity(mesh.positions.len());
    let mut merged = 0;
    for p in &mesh.positions {
        let (cx, cy, cz) = cell(*p);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &k in list {
                            if (kept[k as usize] - *p).length() <= tol {
                                found = Some(k);
                                break 'search;
                            }
                        }
                    }
                }
            }
        }
        match found {
            Some(k) => {
                to.push(k);
                merged += 1;
            }
            None => {
                let k = kept.len() as u32;
                kept.push(*p);
                grid.entry((cx, cy, cz)).or_default().push(k);
                to.push(k);
            }
        }
    }
    for t in &mut mesh.triangles {
        *t = t.map(|i| to[i as usize]);
    }
    mesh.positions = kept;
    merged
}

/// Drop triangles with a repeated corner or of no area (height below `tol`² / edge); returns how many.
fn drop_degenerate(mesh: &mut Mesh, tol: f64) -> usize {
    let before = mesh.triangles.len();
    let keep: Vec<bool> = (0..before)
        .map(|t| {
            let [i, j, k] = mesh.triangles[t];
            if i == j || j == k || i == k {
                return false;
            }
            let [a, b, c] = mesh.corners(t);
            (b - a).cross(c - a).length() > tol * tol
        })
        .collect();
    retain(mesh, &keep);
    before - mesh.triangles.len()
}

/// Drop triangles whose corners repeat an earlier triangle's (either orientation); returns how many.
fn drop_duplicates(mesh: &mut Mesh) -> usize {
    let before = mesh.triangles.len();
    let mut seen = std::collections::HashSet::with_capacity(before);
    let keep: Vec<bool> = mesh
        .triangles
        .iter()
        .map(|t| {
            let mut s = *t;
            s.sort_unstable();
            seen.insert(s)
        })
        .collect();
    retain(mesh, &keep);
    before - mesh.triangles.len()
}

/// Close seams whose two sides were cut at different points (T-junctions): an open edge with
/// another open edge's vertex lying on it, within `tol`, is split there, so the two sides share
/// their edges. Returns how many splits were made.
pub fn split_t_junctions(mesh: &mut Mesh, tol: f64) -> usize {
    let mut splits = 0;
    for _pass in 0..32 {
        let edges = Edges::of(&mesh.triangles);
        let open: Vec<(u32, u32, u32)> =
            edges.iter().filter(|(_, l)| l.len() == 1).map(|(&(a, b), l)| (a, b, l.get(0))).collect();
        if open.is_empty() {
            break;
        }
        let mut on_boundary: Vec<u32> = open.iter().flat_map(|&(a, b, _)| [a, b]).collect();
        on_boundary.sort_unstable();
        on_boundary.dedup();
        // A grid of the open edges' vertices, cells about as long as a typical open edge.
        let mut lengths: Vec<f64> =
            open.iter().map(|&(a, b, _)| (mesh.positions[a as usize] - mesh.positions[b as usize]).length()).collect();
        lengths.sort_by(f64::total_cmp);
        let cell = lengths[lengths.len() / 2].max(tol * 4.0).max(f64::MIN_POSITIVE);
        let cell_of =
            |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
        let mut grid: IndexMap<(i64, i64, i64), Vec<u32>> = IndexMap::default();
        for &v in &on_boundary {
            grid.entry(cell_of(mesh.positions[v as usize])).or_default().push(v);
        }
        // For each open edge, the vertex nearest its start that lies on it.
        let mut cuts: Vec<(u32, u32, u32, u32)> = Vec::new(); // (triangle, a, b, v)
        let mut cut_tri = std::collections::HashSet::new();
        let mut sorted = open.clone();
        sorted.sort_unstable();
        for (a, b, t) in sorted {
            if cut_tri.contains(&t) {
                continue;
            }
            let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            let ab = pb - pa;
            let len2 = ab.length_squared();
            let (lo, hi) = (cell_of(pa.min(pb) - DVec3::splat(tol)), cell_of(pa.max(pb) + DVec3::splat(tol)));
            let mut best: Option<(f64, u32)> = None;
            for x in lo.0..=hi.0 {
                for y in lo.1..=hi.1 {
                    for z in lo.2..=hi.2 {
                        for &v in grid.get(&(x, y, z)).map_or(&[][..], |l| &l[..]) {
                            if v == a || v == b {
                                continue;
                            }
                            let p = mesh.positions[v as usize];
                            let s = (p - pa).dot(ab) / len2;
                            if s <= 0.0 || s >= 1.0 || (pa + ab * s - p).length() > tol {
                                continue;
                            }
                            if best.is_none_or(|(bs, _)| s < bs) {
                                best = Some((s, v));
                            }
                        }
                    }
                }
            }
            if let Some((_, v)) = best {
                cuts.push((t, a, b, v));
                cut_tri.insert(t);
            }
        }
        if cuts.is_empty() {
            break;
        }
        for (t, a, b, v) in cuts {
            let tri = mesh.triangles[t as usize];
            // The triangle as (p, q, c) with p → q the edge in its own direction.
            let k = (0..3).find(|&k| key(tri[k], tri[(k + 1) % 3]) == key(a, b)).expect("the edge is the triangle's");
            let (p, q, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            mesh.triangles[t as usize] = [p, v, c];
            mesh.triangles.push([v, q, c]);
            mesh.object_of.push(mesh.object_of[t as usize]);
            // The two halves share the polygon's warp.
            let w = mesh.warp[t as usize] / 2.0;
            mesh.warp[t as usize] = w;
            mesh.warp.push(w);
            splits += 1;
        }
    }
    splits
}

/// Keep the triangles marked `keep`.
pub fn retain(mesh: &mut Mesh, keep: &[bool]) {
    let mut k = 0;
    mesh.triangles.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    let mut k = 0;
    mesh.object_of.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    let mut k = 0;
    mesh.warp.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// Drop vertices no triangle uses (renumbering the rest in order).
pub fn drop_unused(mesh: &mut Mesh) {
    let mut used = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    for t in &mut mesh.triangles {
        for i in t.iter_mut() {
            if used[*i as usize] == u32::MAX {
                used[*i as usize] = positions.len() as u32;
                positions.push(mesh.positions[*i as usize]);
            }
            *i = used[*i as usize];
        }
    }
    mesh.positions = positions;
}

/// The connected sets of triangles joined through the edges `through` accepts (given how many
/// triangles share the edge): each triangle's set and the number of sets.
pub fn components(triangles: &[[u32; 3]], edges: &Edges, through: impl Fn(usize) -> bool) -> (Vec<u32>, usize) {
    let mut set = vec![u32::MAX; triangles.len()];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for s in 0..triangles.len() {
        if set[s] != u32::MAX {
            continue;
        }
        set[s] = count;
        stack.push(s as u32);
        while let Some(t) = stack.pop() {
            let tri = triangles[t as usize];
            for k in 0..3 {
                let list = edges.on(tri[k], tri[(k + 1) % 3]);
                if through(list.len()) {
                    for u in list.iter() {
                        if set[u as usize] == u32::MAX {
                            set[u as usize] = count;
                            stack.push(u);
                        }
                    }
                }
            }
        }
        count += 1;
    }
    (set, count as usize)
}

/// Sheets: the triangles joined through edges that exactly two triangles use (a sheet stops at
/// open edges and at edges three or more triangles share).
pub fn sheets(triangles: &[[u32; 3]], edges: &Edges) -> (Vec<u32>, usize) {
    components(triangles, edges, |n| n == 2)
}

/// Remove internal membranes: sheets bounded only by edges that three or more triangles share,
/// with the solid the rest of the mesh bounds on both sides (parry3d-f64's point containment
/// with pseudo-normals). Other sheets so bounded (a body and a neck meeting at the membrane)
/// stay.
fn remove_membranes(mesh: &mut Mesh, frame: &Frame, file: &std::path::Path) -> Result<Option<Repair>, InputError> {
    let edges = Edges::of(&mesh.triangles);
    if edges.iter().all(|(_, l)| l.len() <= 2) {
        return Ok(None);
    }
    let (sheet, n) = sheets(&mesh.triangles, &edges);
    // A sheet whose every edge that is not inside it is shared by three or more triangles.
    let mut closed_by_junction = vec![true; n];
    let mut touches_junction = vec![false; n];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let v = edges.valence(tri[k], tri[(k + 1) % 3]);
            if v == 1 {
                closed_by_junction[sheet[t] as usize] = false;
            } else if v >= 3 {
                touches_junction[sheet[t] as usize] = true;
            }
        }
    }
    let candidates: Vec<usize> = (0..n).filter(|&s| closed_by_junction[s] && touches_junction[s]).collect();
    if candidates.is_empty() {
        return Ok(None);
    }
    let mut removed = 0;
    let mut keep = vec![true; mesh.triangles.len()];
    for &s in &candidates {
        let own: Vec<usize> = (0..mesh.triangles.len()).filter(|&t| sheet[t] as usize == s).collect();
        let mut rest = Mesh {
            positions: mesh.positions.clone(),
            triangles: (0..mesh.triangles.len())
                .filter(|&t| keep[t] && sheet[t] as usize != s)
                .map(|t| mesh.triangles[t])
                .collect(),
            ..Mesh::default()
        };
        rest.object_of = vec![0; rest.triangles.len()];
        // The rest must be a closed, oriented solid for the containment test.
        if orient(&mut rest, frame, file).is_err() || !is_closed(&rest.triangles) {
            continue;
        }
        // A probe on either side of the sheet's largest triangle: a membrane has the solid on
        // both sides.
        let [a, b, c] = own
            .iter()
            .map(|&t| mesh.corners(t))
            .max_by(|x, y| area(x).total_cmp(&area(y)))
            .expect("a sheet has triangles");
        let (centre, normal) = ((a + b + c) / 3.0, (b - a).cross(c - a).normalize_or_zero());
        let step = 1e-4 * mesh.diagonal();
        if contains(&rest, centre + normal * step) && contains(&rest, centre - normal * step) {
            for &t in &own {
                keep[t] = false;
            }
            removed += own.len();
        }
    }
    retain(mesh, &keep);
    if removed == 0 {
        return Ok(None);
    }
    Ok(Some(Repair::new(
        "membrane",
        removed,
        format!("{removed} triangles inside the solid (a membrane closing one part off from another) removed"),
        0.0,
    )))
}

/// Remove fins: a sheet with open edges hanging off edges that three or more triangles share,
/// whose removal leaves each of those edges shared by exactly two (a flap glued along a seam, a
/// stray face).
/// The smallest such sheets go first; the surface the fin hung off keeps its shape.
fn remove_fins(mesh: &mut Mesh, frame: &Frame) -> Option<Repair> {
    let mut removed = 0;
    let mut first: Option<DVec3> = None;
    for _pass in 0..64 {
        let edges = Edges::of(&mesh.triangles);
        if edges.iter().all(|(_, l)| l.len() <= 2) {
            break;
        }
        let (sheet, n) = sheets(&mesh.triangles, &edges);
        let mut junctions: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
        let mut open = vec![false; n];
        let mut sheet_area = vec![0.0; n];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            sheet_area[sheet[t] as usize] += area(&mesh.corners(t));
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                match edges.valence(a, b) {
                    1 => open[sheet[t] as usize] = true,
                    2 => {}
                    _ => junctions[sheet[t] as usize].push(key(a, b)),
                }
            }
        }
        // Dangling (it has open edges: a closed solid glued along an edge is no fin), and
        // without it every junction edge it uses is left with exactly two triangles.
        let fin = (0..n)
            .filter(|&s| {
                open[s]
                    && !junctions[s].is_empty()
                    && junctions[s].iter().all(|&(a, b)| {
                        let own = junctions[s].iter().filter(|&&e| e == (a, b)).count();
                        edges.valence(a, b) - own == 2
                    })
            })
            .min_by(|&a, &b| sheet_area[a].total_cmp(&sheet_area[b]));
        let Some(f) = fin else { break };
        let (a, b) = junctions[f][0];
        first.get_or_insert((mesh.positions[a as usize] + mesh.positions[b as usize]) / 2.0);
        let keep: Vec<bool> = (0..mesh.triangles.len()).map(|t| sheet[t] as usize != f).collect();
        removed += keep.iter().filter(|k| !**k).count();
        retain(mesh, &keep);
    }
    (removed > 0).then(|| {
        Repair::new(
            "fin",
            removed,
            format!(
                "{removed} triangles hanging off edges that three triangles shared (a fin, the first near {}) removed",
                frame.show(first.unwrap_or_default())
            ),
            0.0,
        )
    })
}

fn area([a, b, c]: &[DVec3; 3]) -> f64 {
    (*b - *a).cross(*c - *a).length()
}

/// Whether every edge of `triangles` is used by exactly two of them.
pub fn is_closed(triangles: &[[u32; 3]]) -> bool {
    Edges::of(triangles).iter().all(|(_, l)| l.len() == 2)
}

/// Whether `p` is inside the closed, outward-oriented mesh (parry3d-f64, pseudo-normals).
pub fn contains(mesh: &Mesh, p: DVec3) -> bool {
    to_parry(mesh).is_some_and(|t| crate::vessel::parry::contains(&t, p))
}

/// The mesh as parry's oriented triangle mesh (`None` when parry refuses it).
pub fn to_parry(mesh: &Mesh) -> Option<parry3d_f64::shape::TriMesh> {
    crate::vessel::parry::trimesh(&mesh.positions, &mesh.triangles, true)
}

/// Orient every connected piece consistently (through edges two triangles share), then each
/// piece so that it encloses positive volume (closed pieces) or positive volume with its open
/// loops capped. Returns how many triangles were turned; a piece that cannot be oriented (a
/// Möbius band) is an error naming where.
pub fn orient(mesh: &mut Mesh, frame: &Frame, file: &std::path::Path) -> Result<usize, InputError> {
    let edges = Edges::of(&mesh.triangles);
    let n = mesh.triangles.len();
    let mut piece = vec![u32::MAX; n];
    let mut flip = vec![false; n];
    let mut pieces = 0u32;
    let mut stack = Vec::new();
    // The directed edge (a → b) as the triangle, flipped or not, runs it.
    let runs = |tri: [u32; 3], flipped: bool, a: u32, b: u32| {
        let t = if flipped { [tri[0], tri[2], tri[1]] } else { tri };
        (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
    };
    for s in 0..n {
        if piece[s] != u32::MAX {
            continue;
        }
        piece[s] = pieces;
        stack.push(s);
        while let Some(t) = stack.pop() {
            let tri = mesh.triangles[t];
            let ft = if flip[t] { [tri[0], tri[2], tri[1]] } else { tri };
            for k in 0..3 {
                let (a, b) = (ft[k], ft[(k + 1) % 3]);
                let list = edges.on(a, b);
                if list.len() != 2 {
                    continue;
                }
                let u = if list.get(0) as usize == t { list.get(1) } else { list.get(0) } as usize;
                // Consistent: the neighbour runs the edge the other way (b → a).
                let want_flip = runs(mesh.triangles[u], false, a, b);
                if piece[u] == u32::MAX {
                    piece[u] = pieces;
                    flip[u] = want_flip;
                    stack.push(u);
                } else if flip[u] != want_flip {
                    let [p, q, r] = mesh.corners(t);
                    return Err(InputError::new(
                        Some(file),
                        "mesh",
                        format!(
                            "the surface near {} cannot be oriented (its faces twist like a Möbius band)",
                            frame.show((p + q + r) / 3.0)
                        ),
                        "export a surface whose two sides can be told apart",
                    ));
                }
            }
        }
        pieces += 1;
    }
    // Each piece's sign: the volume it encloses with its open loops capped (fans about each
    // loop's centroid) must be positive.
    let mut six = vec![0.0; pieces as usize];
    let centre = {
        let [lo, hi] = mesh.bounds();
        (lo + hi) / 2.0
    };
    for t in 0..n {
        let tri = mesh.triangles[t];
        let ft = if flip[t] { [tri[0], tri[2], tri[1]] } else { tri };
        let [a, b, c] = ft.map(|i| mesh.positions[i as usize] - centre);
        six[piece[t] as usize] += a.dot(b.cross(c));
    }
    // Open loops: directed boundary edges of the oriented pieces, capped about their loop's mean.
    let oriented: Vec<[u32; 3]> = (0..n)
        .map(|t| {
            if flip[t] { [mesh.triangles[t][0], mesh.triangles[t][2], mesh.triangles[t][1]] } else { mesh.triangles[t] }
        })
        .collect();
    for (l, p) in super::cut::boundary_loops(&oriented, &edges, &piece).0 {
        let pts: Vec<DVec3> = l.iter().map(|&i| mesh.positions[i as usize] - centre).collect();
        let m = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
        for k in 0..pts.len() {
            // The cap runs the loop backwards.
            let (a, b) = (pts[(k + 1) % pts.len()], pts[k]);
            six[piece[p as usize] as usize] += m.dot(a.cross(b));
        }
    }
    let mut turned = 0;
    for t in 0..n {
        let f = flip[t] != (six[piece[t] as usize] < 0.0);
        if f {
            let tri = &mut mesh.triangles[t];
            tri.swap(1, 2);
            turned += 1;
        }
    }
    Ok(turned)
}
