//! Convex hulls in f64: an incremental hull with a tolerance relative to the point set's extent.
//!
//! Why decant keeps its own hull rather than parry's:
//! - parry3d 0.31's hull is f32 and drops convex corners of fine meshes (a 1024-gon rim of
//!   radius 4 cm, 1.9e-5 cm of sagitta, lost vertex 22).
//! - parry3d-f64 0.31.1 passes: on the 1024-gon and on every shipped vessel it keeps the same
//!   vertices bit for bit and the same volume to 1e-12 (worst 2.3e-13 on a 4096-gon); the test
//!   `hull` in `tests/suite` holds that. But it is slower where vessels are fine: 186–209 ms
//!   against 7.5–14 ms here for the 1024-gon cylinder, 4.1–5.9 s against 0.19–0.27 s for a
//!   4096-gon (the 4097-point hemisphere: 6.4 against 8.3 ms), measured in one release run. It
//!   also splits coplanar faces into other triangles, which reorders every volume sum and so
//!   would change every pinned state hash for no gain in accuracy. parry stays a dev-dependency,
//!   for that test, until its decomposition is needed.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A fast, fixed (unseeded) hasher for the hull's integer keys (vertex indices and edges): the
/// standard SipHash was a fifth of loading the 4097-point hemisphere.
#[derive(Default)]
pub(crate) struct IndexHasher(u64);

impl Hasher for IndexHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
}

/// A map keyed by vertex indices or edges, hashed with [`IndexHasher`].
pub(crate) type IndexMap<K, V> = HashMap<K, V, BuildHasherDefault<IndexHasher>>;

use glam::DVec3;

/// A closed convex polyhedron in one frame (cm): its vertices and outward-facing triangles.
#[derive(Clone, Debug)]
pub struct Hull {
    /// Hull vertices, cm.
    pub vertices: Vec<DVec3>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, `(b − a) × (c − a)`: outward, twice its area, cm².
    pub areas: Vec<DVec3>,
    /// Every edge once, as vertex index pairs (smaller first).
    pub edges: Vec<[u32; 2]>,
    /// Spatially coherent runs of triangles with their bounding spheres and sums, so that a plane
    /// can skip (or sum at once) whole runs lying on one side of it.
    pub clusters: Vec<Cluster>,
    /// Enclosed volume, cc.
    pub volume: f64,
}

/// A run of triangles `range` within a sphere (`center`, `radius`, cm), with `moment = Σ xₜ·Nₜ`
/// (cm³, xₜ a corner) and `area = Σ Nₜ` (cm²) over its triangles' area vectors Nₜ.
#[derive(Clone, Debug, PartialEq)]
pub struct Cluster {
    /// Triangles of the run.
    pub range: std::ops::Range<usize>,
    /// Centre of its bounding sphere.
    pub center: DVec3,
    /// Radius of its bounding sphere.
    pub radius: f64,
    /// Σ xₜ·Nₜ.
    pub moment: f64,
    /// Σ Nₜ.
    pub area: DVec3,
    /// The run's vertices (indices, each once): their heights bound the run's for any tilt.
    pub vertices: Vec<u32>,
}

/// Triangles at or below which a hull is one cluster.
const CLUSTER_SIZE: usize = 32;

/// Reorder triangles into clusters by the direction of their centroid from the hull's vertex mean,
/// on an octahedral grid; returns the triangles and the clusters' ranges.
fn cluster(vertices: &[DVec3], triangles: Vec<[u32; 3]>) -> (Vec<[u32; 3]>, Vec<std::ops::Range<usize>>) {
    let n = triangles.len();
    if n <= 2 * CLUSTER_SIZE {
        #[allow(clippy::single_range_in_vec_init)] // one cluster holding every triangle
        return (triangles, vec![0..n]);
    }
    let g = ((n as f64 / CLUSTER_SIZE as f64).sqrt().ceil() as usize).max(2);
    let mean = vertices.iter().copied().sum::<DVec3>() / vertices.len() as f64;
    let cell = |t: &[u32; 3]| {
        let c = t.map(|i| vertices[i as usize]).iter().copied().sum::<DVec3>() / 3.0 - mean;
        let d = c / (c.x.abs() + c.y.abs() + c.z.abs()).max(f64::MIN_POSITIVE);
        let (mut u, mut v) = (d.x, d.z);
        if d.y < 0.0 {
            (u, v) = ((1.0 - v.abs()) * u.signum(), (1.0 - u.abs()) * v.signum());
        }
        let q = |x: f64| (((x + 1.0) / 2.0 * g as f64) as usize).min(g - 1);
        q(u) * g + q(v)
    };
    let mut keyed: Vec<(usize, usize, [u32; 3])> =
        triangles.into_iter().enumerate().map(|(k, t)| (cell(&t), k, t)).collect();
    keyed.sort_unstable_by_key(|e| (e.0, e.1));
    let mut ranges = Vec::new();
    let mut start = 0;
    for k in 1..=keyed.len() {
        if k == keyed.len() || keyed[k].0 != keyed[start].0 {
            ranges.push(start..k);
            start = k;
        }
    }
    (keyed.into_iter().map(|e| e.2).collect(), ranges)
}

/// Why a point set has no usable hull.
#[derive(Clone, Debug, PartialEq)]
pub enum HullProblem {
    /// Fewer than four distinct points.
    TooFewPoints(usize),
    /// All points on one line (max distance from it, cm).
    Collinear(f64),
    /// All points in one plane (max distance from it, cm).
    Coplanar(f64),
    /// The hull encloses (almost) no volume, cc.
    ZeroVolume(f64),
    /// The hull could not be built consistently (numerical trouble).
    Failed(String),
}

impl HullProblem {
    /// What would make the points usable.
    pub fn fix(&self) -> &'static str {
        match self {
            HullProblem::TooFewPoints(_) | HullProblem::Collinear(_) | HullProblem::Coplanar(_) => {
                "give at least 4 vertices that span a solid (not all in one plane)"
            }
            HullProblem::ZeroVolume(_) => "give vertices that enclose a real volume",
            HullProblem::Failed(_) => "remove near-duplicate vertices, or round coordinates less finely",
        }
    }
}

impl std::fmt::Display for HullProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HullProblem::TooFewPoints(n) => {
                write!(f, "only {n} distinct point(s); a vessel needs at least 4 that are not coplanar")
            }
            HullProblem::Collinear(d) => write!(
                f,
                "all points lie on one line (farthest is {d:.3e} cm from it); a vessel needs at least 4 points that are not coplanar"
            ),
            HullProblem::Coplanar(d) => write!(
                f,
                "all points lie in one plane (farthest is {d:.3e} cm from it); a vessel needs depth: add a point off that plane"
            ),
            HullProblem::ZeroVolume(v) => {
                write!(f, "the hull encloses almost no volume ({v:.3e} cc); spread the points out")
            }
            HullProblem::Failed(m) => write!(f, "the convex hull could not be computed ({m})"),
        }
    }
}

/// Relative tolerance (of the point set's extent) below which points count as flat.
const FLAT: f64 = 1e-9;

/// Relative tolerance (of the extent) for a point to count as outside a face.
const OUTSIDE: f64 = 1e-11;

#[derive(Clone, Copy)]
struct Face {
    v: [usize; 3],
    normal: DVec3,
    offset: f64,
    alive: bool,
}

impl Face {
    fn new(v: [usize; 3], pts: &[DVec3]) -> Face {
        let n = (pts[v[1]] - pts[v[0]]).cross(pts[v[2]] - pts[v[0]]);
        let normal = n / n.length();
        Face { v, normal, offset: normal.dot(pts[v[0]]), alive: true }
    }
    fn distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p) - self.offset
    }
}

/// Convex hull of `points` (all finite), with f64 vertices taken from the input.
///
/// Returns the hull and, for each hull vertex, the index of the input point it came from.
pub fn convex_hull(points: &[DVec3]) -> Result<(Hull, Vec<usize>), HullProblem> {
    let seed = check_spread(points)?;
    let centre = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let extent = points.iter().map(|p| (*p - centre).length()).fold(0.0, f64::max);
    let eps = OUTSIDE * extent;
    let mut faces: Vec<Face> = Vec::new();
    let mut edges: IndexMap<(usize, usize), usize> = IndexMap::default();
    let add = |faces: &mut Vec<Face>, edges: &mut IndexMap<(usize, usize), usize>, v: [usize; 3]| {
        let id = faces.len();
        faces.push(Face::new(v, points));
        for k in 0..3 {
            edges.insert((v[k], v[(k + 1) % 3]), id);
        }
    };
    let [a, b, c, d] = seed;
    let inner = (points[a] + points[b] + points[c] + points[d]) / 4.0;
    for tri in [[a, b, c], [a, b, d], [a, c, d], [b, c, d]] {
        let f = Face::new(tri, points);
        let t = if f.distance(inner) > 0.0 { [tri[0], tri[2], tri[1]] } else { tri };
        add(&mut faces, &mut edges, t);
    }
    // Conflict lists (quickhull): each outside point waits on one face that sees it; a face's
    // farthest point is added next, and only the points of the faces it removes are re-assigned.
    let mut outside: Vec<Vec<usize>> = vec![Vec::new(); faces.len()];
    for i in (0..points.len()).filter(|i| !seed.contains(i)) {
        if let Some(f) = (0..faces.len()).find(|&f| faces[f].distance(points[i]) > eps) {
            outside[f].push(i);
        }
    }
    let mut visible: Vec<usize> = Vec::new();
    let mut is_visible: Vec<bool> = vec![false; faces.len()];
    let mut pending: Vec<usize> = (0..faces.len()).rev().collect();
    while let Some(start) = pending.pop() {
        if !faces[start].alive || outside[start].is_empty() {
            continue;
        }
        let p = *outside[start]
            .iter()
            .max_by(|&&a, &&b| {
                faces[start].distance(points[a]).total_cmp(&faces[start].distance(points[b])).then(b.cmp(&a))
            })
            .unwrap();
        let x = points[p];
        // The visible region, grown from that face so that it stays connected.
        is_visible.resize(faces.len(), false);
        visible.clear();
        visible.push(start);
        is_visible[start] = true;
        let mut k = 0;
        while k < visible.len() {
            let f = faces[visible[k]];
            for e in 0..3 {
                let twin = edges[&(f.v[(e + 1) % 3], f.v[e])];
                if !is_visible[twin] && faces[twin].distance(x) > eps {
                    is_visible[twin] = true;
                    visible.push(twin);
                }
            }
            k += 1;
        }
        let mut horizon: Vec<(usize, usize)> = Vec::new();
        for &f in &visible {
            let v = faces[f].v;
            for e in 0..3 {
                let (s, t) = (v[e], v[(e + 1) % 3]);
                if !is_visible[edges[&(t, s)]] {
                    horizon.push((s, t));
                }
            }
        }
        let mut orphans: Vec<usize> = Vec::new();
        for &f in &visible {
            faces[f].alive = false;
            orphans.append(&mut outside[f]);
            let v = faces[f].v;
            for e in 0..3 {
                edges.remove(&(v[e], v[(e + 1) % 3]));
            }
        }
        for f in visible.iter() {
            is_visible[*f] = false;
        }
        let first_new = faces.len();
        for (s, t) in horizon {
            if edges.contains_key(&(s, t)) {
                return Err(HullProblem::Failed("the horizon is not a simple loop".into()));
            }
            add(&mut faces, &mut edges, [s, t, p]);
            outside.push(Vec::new());
        }
        for i in orphans {
            if i == p {
                continue;
            }
            if let Some(f) = (first_new..faces.len()).find(|&f| faces[f].distance(points[i]) > eps) {
                outside[f].push(i);
            }
        }
        pending.extend((first_new..faces.len()).rev());
    }
    // Check: closed, and (in debug builds) every input point inside every face.
    let alive: Vec<&Face> = faces.iter().filter(|f| f.alive).collect();
    for f in &alive {
        for e in 0..3 {
            if !edges.contains_key(&(f.v[(e + 1) % 3], f.v[e])) {
                return Err(HullProblem::Failed("the hull is not closed".into()));
            }
        }
    }
    if cfg!(debug_assertions)
        && let Some(worst) =
            points.iter().map(|p| alive.iter().map(|f| f.distance(*p)).fold(f64::MIN, f64::max)).max_by(f64::total_cmp)
        && worst > 1e3 * eps
    {
        return Err(HullProblem::Failed(format!("a point lies {worst:.3e} cm outside the hull")));
    }
    let mut source: Vec<usize> = Vec::new();
    let mut index_of: IndexMap<usize, u32> = IndexMap::default();
    let mut triangles = Vec::with_capacity(alive.len());
    for f in &alive {
        triangles.push(f.v.map(|i| {
            *index_of.entry(i).or_insert_with(|| {
                source.push(i);
                (source.len() - 1) as u32
            })
        }));
    }
    let vertices: Vec<DVec3> = source.iter().map(|&i| points[i]).collect();
    let hull = orient(vertices, triangles)?;
    Ok((hull, source))
}

/// Reject point sets that are too few, collinear or coplanar; else four points spanning a tetrahedron.
fn check_spread(points: &[DVec3]) -> Result<[usize; 4], HullProblem> {
    let mut distinct: Vec<DVec3> = Vec::new();
    for p in points {
        if !distinct.contains(p) {
            distinct.push(*p);
            if distinct.len() >= 4 {
                break;
            }
        }
    }
    if distinct.len() < 4 {
        return Err(HullProblem::TooFewPoints(distinct.len()));
    }
    let far =
        |f: &dyn Fn(DVec3) -> f64| (0..points.len()).max_by(|&i, &j| f(points[i]).total_cmp(&f(points[j]))).unwrap();
    let ia = far(&|p| -p.x);
    let a = points[ia];
    let ib = far(&|p| (p - a).length());
    let extent = (points[ib] - a).length();
    let axis = (points[ib] - a) / extent;
    let off_line = |p: DVec3| (p - a).reject_from_normalized(axis).length();
    let ic = far(&|p| off_line(p));
    if off_line(points[ic]) <= FLAT * extent {
        return Err(HullProblem::Collinear(off_line(points[ic])));
    }
    let normal = axis.cross(points[ic] - a).normalize();
    let id = far(&|p| (p - a).dot(normal).abs());
    let off_plane = (points[id] - a).dot(normal).abs();
    if off_plane <= FLAT * extent {
        return Err(HullProblem::Coplanar(off_plane));
    }
    Ok([ia, ib, ic, id])
}

/// The hull from outward triangles, with its volume; refuses a (nearly) flat one.
fn orient(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Hull, HullProblem> {
    let inner = vertices.iter().copied().sum::<DVec3>() / vertices.len() as f64;
    let extent = vertices.iter().map(|v| (*v - inner).length()).fold(0.0, f64::max);
    let six: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize] - inner);
            a.dot(b.cross(c))
        })
        .sum();
    let volume = six / 6.0;
    if !(volume > FLAT * extent.powi(3)) {
        return Err(HullProblem::ZeroVolume(volume));
    }
    Ok(Hull::new(vertices, triangles, volume))
}

/// A face plane of a hull: outward unit normal and offset (`normal·x = offset` on the plane).
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    /// Outward unit normal.
    pub normal: DVec3,
    /// Signed offset, cm.
    pub offset: f64,
}

impl Hull {
    /// A hull from its parts; triangles are grouped into clusters (and reordered so each cluster
    /// is a contiguous run), and area vectors, edges and cluster sums are derived here.
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>, volume: f64) -> Hull {
        let (triangles, ranges) = cluster(&vertices, triangles);
        let areas: Vec<DVec3> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| vertices[i as usize]);
                (b - a).cross(c - a)
            })
            .collect();
        let mut edges: Vec<[u32; 2]> = triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let mut hull = Hull { vertices, triangles, areas, edges, volume, clusters: Vec::new() };
        hull.clusters = ranges.into_iter().map(|r| hull.cluster_of(r)).collect();
        hull
    }

    fn cluster_of(&self, range: std::ops::Range<usize>) -> Cluster {
        let corners: Vec<DVec3> =
            self.triangles[range.clone()].iter().flat_map(|t| t.map(|i| self.vertices[i as usize])).collect();
        let center = corners.iter().copied().sum::<DVec3>() / corners.len() as f64;
        let radius = corners.iter().map(|p| (*p - center).length()).fold(0.0, f64::max) * (1.0 + 1e-12);
        let (mut moment, mut area) = (0.0, DVec3::ZERO);
        for k in range.clone() {
            moment += self.vertices[self.triangles[k][0] as usize].dot(self.areas[k]);
            area += self.areas[k];
        }
        let mut corners_idx: Vec<u32> = self.triangles[range.clone()].iter().flat_map(|t| *t).collect();
        corners_idx.sort_unstable();
        corners_idx.dedup();
        Cluster { range, center, radius, moment, area, vertices: corners_idx }
    }

    /// For each directed edge (a → b) of a triangle, that triangle; its twin (b → a) is the neighbour.
    fn edge_owners(&self) -> IndexMap<(u32, u32), usize> {
        let mut owners = IndexMap::with_capacity_and_hasher(3 * self.triangles.len(), Default::default());
        for (k, t) in self.triangles.iter().enumerate() {
            for e in 0..3 {
                owners.insert((t[e], t[(e + 1) % 3]), k);
            }
        }
        owners
    }

    /// The distinct face planes (coplanar triangles merged), outward.
    ///
    /// A face of a convex polytope is connected, so each plane is grown from a seed triangle
    /// across shared edges to its coplanar neighbours: O(triangles).
    pub fn planes(&self) -> Vec<Plane> {
        self.faces().into_iter().map(|(p, _)| p).collect()
    }

    /// The distinct faces: each one's plane (outward) and its triangles (indices into
    /// `triangles`), in the order of [`Hull::planes`].
    pub fn faces(&self) -> Vec<(Plane, Vec<usize>)> {
        let scale = self.vertices.iter().map(|v| v.length()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let twin = self.edge_owners();
        let on = |p: &Plane, k: usize| {
            self.triangles[k]
                .iter()
                .all(|&i| (p.normal.dot(self.vertices[i as usize]) - p.offset).abs() <= 1e-9 * scale)
        };
        let mut seen = vec![false; self.triangles.len()];
        let mut faces: Vec<(Plane, Vec<usize>)> = Vec::new();
        let mut stack = Vec::new();
        for (k, t) in self.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let n = (b - a).cross(c - a);
            if seen[k] || n.length() <= 1e-14 * scale * scale {
                continue;
            }
            let normal = n.normalize();
            let plane = Plane { normal, offset: normal.dot(a) };
            seen[k] = true;
            stack.push(k);
            let mut tris = Vec::new();
            while let Some(f) = stack.pop() {
                tris.push(f);
                let tf = self.triangles[f];
                for e in 0..3 {
                    if let Some(&g) = twin.get(&(tf[(e + 1) % 3], tf[e]))
                        && !seen[g]
                        && on(&plane, g)
                    {
                        seen[g] = true;
                        stack.push(g);
                    }
                }
            }
            faces.push((plane, tris));
        }
        faces
    }

    /// Edges where the surface bends by more than 15° (the outline worth drawing: a box's edges, a
    /// cup's rim and base, not the facets of a curved wall), as vertex pairs.
    pub fn feature_edges(&self) -> Vec<[usize; 2]> {
        let of = self.edge_owners();
        let mut out = Vec::new();
        for (k, t) in self.triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                if a > b {
                    continue;
                }
                let bent = of.get(&(b, a)).is_none_or(|&g| {
                    let (n, m) = (self.areas[k], self.areas[g]);
                    n.dot(m) < 15f64.to_radians().cos() * n.length() * m.length()
                });
                if bent {
                    out.push([a as usize, b as usize]);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The smallest axis-aligned box holding the hull: [lowest corner, highest corner], cm.
    pub fn bounds(&self) -> [DVec3; 2] {
        self.vertices.iter().fold([DVec3::INFINITY, DVec3::NEG_INFINITY], |b, &v| [b[0].min(v), b[1].max(v)])
    }

    /// The hull's volume centroid (cm).
    pub fn centroid(&self) -> DVec3 {
        let o = self.vertices[0];
        let (mut sum, mut vol) = (DVec3::ZERO, 0.0);
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize] - o);
            let six = a.dot(b.cross(c));
            sum += six * (a + b + c) / 4.0;
            vol += six;
        }
        o + sum / vol
    }

    /// The same hull moved by `-origin` (vertices re-expressed relative to `origin`).
    pub fn relative_to(&self, origin: DVec3) -> Hull {
        let mut hull = Hull { vertices: self.vertices.iter().map(|v| *v - origin).collect(), ..self.clone() };
        hull.clusters = self.clusters.iter().map(|c| hull.cluster_of(c.range.clone())).collect();
        hull
    }

    /// The same hull scaled by `lambda` about the origin.
    pub fn scaled(&self, lambda: f64) -> Hull {
        let mut hull = Hull {
            vertices: self.vertices.iter().map(|v| *v * lambda).collect(),
            areas: self.areas.iter().map(|a| *a * (lambda * lambda)).collect(),
            volume: self.volume * lambda.powi(3),
            ..self.clone()
        };
        hull.clusters = self.clusters.iter().map(|c| hull.cluster_of(c.range.clone())).collect();
        hull
    }
}

/// The convex polyhedron `{x : nᵢ·x ≤ dᵢ}` for planes around an interior point `inner`.
///
/// Vertex enumeration by duality: each plane maps to the dual point `nᵢ/(dᵢ − nᵢ·inner)`; every
/// facet of the dual hull is a vertex of the primal, found by intersecting its three planes in f64.
pub fn intersect_halfspaces(planes: &[Plane], inner: DVec3) -> Result<Hull, HullProblem> {
    let dual: Vec<DVec3> = planes.iter().map(|p| p.normal / (p.offset - p.normal.dot(inner))).collect();
    if dual.iter().any(|d| !d.is_finite()) {
        return Err(HullProblem::Failed("interior point on a face plane".into()));
    }
    let (dual_hull, source) = convex_hull(&dual)?;
    let scale = planes.iter().map(|p| (p.offset - p.normal.dot(inner)).abs()).fold(0.0, f64::max);
    let mut corners: Vec<DVec3> = Vec::new();
    for t in &dual_hull.triangles {
        let [a, b, c] = t.map(|i| planes[source[i as usize]]);
        let det = a.normal.dot(b.normal.cross(c.normal));
        if det.abs() < 1e-12 {
            continue;
        }
        let (da, db, dc) =
            (a.offset - a.normal.dot(inner), b.offset - b.normal.dot(inner), c.offset - c.normal.dot(inner));
        let x = (da * b.normal.cross(c.normal) + db * c.normal.cross(a.normal) + dc * a.normal.cross(b.normal)) / det;
        if !corners.iter().any(|q| (*q - x).length() <= 1e-9 * scale) {
            corners.push(x);
        }
    }
    let (hull, _) = convex_hull(&corners)?;
    Ok(hull.relative_to(-inner))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(a: f64) -> Vec<DVec3> {
        let mut v = Vec::new();
        for i in 0..8 {
            v.push(DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * a);
        }
        v
    }

    #[test]
    fn cube_hull_is_exact() {
        let mut pts = cube(30.0);
        pts.push(DVec3::splat(15.0)); // interior point, dropped
        let (hull, source) = convex_hull(&pts).unwrap();
        assert_eq!(hull.vertices.len(), 8);
        assert!(source.iter().all(|&i| i < 8));
        assert!((hull.volume - 27000.0).abs() < 1e-9);
        assert_eq!(hull.planes().len(), 6);
    }

    #[test]
    fn flat_sets_are_refused() {
        let line: Vec<DVec3> = (0..5).map(|i| DVec3::new(i as f64, 2.0 * i as f64, 0.0)).collect();
        assert!(matches!(convex_hull(&line), Err(HullProblem::Collinear(_))));
        let plane: Vec<DVec3> = cube(1.0).into_iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
        assert!(matches!(convex_hull(&plane), Err(HullProblem::Coplanar(_))));
        let same = vec![DVec3::ONE; 6];
        assert!(matches!(convex_hull(&same), Err(HullProblem::TooFewPoints(1))));
    }

    #[test]
    fn halfspace_intersection_of_an_offset_cube() {
        let (hull, _) = convex_hull(&cube(2.0)).unwrap();
        let planes: Vec<Plane> = hull.planes().into_iter().map(|p| Plane { offset: p.offset + 0.5, ..p }).collect();
        let grown = intersect_halfspaces(&planes, DVec3::ONE).unwrap();
        assert_eq!(grown.vertices.len(), 8);
        assert!((grown.volume - 27.0).abs() < 1e-9, "{}", grown.volume);
    }
}
