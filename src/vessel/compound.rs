//! Compound vessels, the geometry (issue 13): a cavity that is the union of convex
//! **parts** with disjoint interiors, two parts sharing a planar piece of boundary joined by a
//! **portal** (the common polygon). Liquid passes a portal only where it lies below the level, so
//! at one orientation the cavity below a height H falls into connected pieces through the parts
//! and the submerged portals; [`Compound::fill_volume`] is the exact volume of the piece that
//! fills from the lowest point (for an upright bottle: v(H) of the whole cavity), and
//! [`Compound::settle`] where a volume poured in at the lowest point comes to rest as **bodies**,
//! one level each: a body reaching a saddle beyond which the cavity falls overflows into that
//! basin inside the vessel, and merges with it once it is full to the saddle.
//!
//! The bodies a session holds, and how they pour, land and turn, are in [`super::pockets`];
//! the stages of a step for compound vessels in `simulation::compound`.

use glam::DVec3;

use super::functions::{hull_below, polygon_area};
use super::hull::{self, Hull, Plane};
use super::{ShapeError, Vessel, shape_error};

/// A polygon two parts share: liquid passes it where it lies below the level.
#[derive(Clone, Debug, PartialEq)]
pub struct Portal {
    /// The two parts (indices, smaller first).
    pub parts: [usize; 2],
    /// The common polygon, counter-clockwise around `normal` (file coordinates, cm).
    pub polygon: Vec<DVec3>,
    /// Unit normal pointing out of `parts[0]` into `parts[1]`.
    pub normal: DVec3,
    /// Its area, cm².
    pub area: f64,
}

/// A validated compound cavity, in file coordinates (cm).
#[derive(Clone, Debug)]
pub struct Compound {
    /// Each part's convex hull.
    pub parts: Vec<Hull>,
    /// The portals between parts.
    pub portals: Vec<Portal>,
    /// The part the mouth is a face of.
    pub mouth_part: usize,
    /// The mouth polygon, counter-clockwise seen from outside.
    pub mouth: Vec<DVec3>,
    /// The mouth's outward unit normal.
    pub mouth_normal: DVec3,
    /// The whole cavity's volume (the parts' sum), cc.
    pub volume: f64,
    /// Each part's face planes (outward): inside is `normal·x ≤ offset` for all.
    pub planes: Vec<Vec<Plane>>,
    /// Its walls, when they have a thickness ([`Compound::with_walls`]).
    pub walls: Option<Walls>,
}

/// A compound vessel's walls of `thickness` cm. The outer solid is the union of the parts each
/// grown by the thickness (every face plane pushed out by it, the mouth's not). Its volume below
/// a level is counted by inclusion–exclusion: the grown parts' volumes less their pairwise
/// overlaps' (each overlap a convex solid of its own). That is exact where no three grown parts
/// meet; where they do, it is low by at most `bound` (the triple overlaps' volume, Bonferroni).
#[derive(Clone, Debug)]
pub struct Walls {
    /// Wall thickness, cm.
    pub thickness: f64,
    /// Each part grown by the thickness.
    pub grown: Vec<Hull>,
    /// The grown parts' pairwise overlaps.
    pub overlaps: Vec<Hull>,
    /// The volume of the outer solid (cavity and walls) as counted, cc.
    pub volume: f64,
    /// The most the count can be off, cc: the volume where three grown parts meet (0 when none
    /// do: then it is exact).
    pub bound: f64,
}

impl Walls {
    /// The walls whose outer solid is the union of the convex solids `grown`, counted by
    /// inclusion–exclusion (their pairwise overlaps subtracted; the triple overlaps bound it).
    pub fn union(thickness: f64, grown: Vec<Hull>) -> Walls {
        let mut overlaps = Vec::new();
        let mut pairs = Vec::new();
        for a in 0..grown.len() {
            for b in a + 1..grown.len() {
                if let Some(o) = intersection(&grown[a], &grown[b]) {
                    overlaps.push(o);
                    pairs.push(b);
                }
            }
        }
        let mut bound = 0.0;
        for (o, &b) in overlaps.iter().zip(&pairs) {
            for g in &grown[b + 1..] {
                bound += intersection(o, g).map_or(0.0, |t| t.volume);
            }
        }
        let volume = grown.iter().map(|h| h.volume).sum::<f64>() - overlaps.iter().map(|h| h.volume).sum::<f64>();
        Walls { thickness, grown, overlaps, volume, bound }
    }

    fn map(&self, f: impl Fn(&Hull) -> Hull, lambda: f64) -> Walls {
        Walls {
            thickness: self.thickness * lambda,
            grown: self.grown.iter().map(&f).collect(),
            overlaps: self.overlaps.iter().map(&f).collect(),
            volume: self.volume * lambda.powi(3),
            bound: self.bound * lambda.powi(3),
        }
    }
}

/// The intersection of two convex solids (`None` when they do not overlap in a volume): `a`
/// clipped by each face plane of `b` in turn.
fn intersection(a: &Hull, b: &Hull) -> Option<Hull> {
    let ([lo_a, hi_a], [lo_b, hi_b]) = (a.bounds(), b.bounds());
    if (lo_a.cmpgt(hi_b) | lo_b.cmpgt(hi_a)).any() {
        return None;
    }
    let mut cur = a.clone();
    for pl in b.planes() {
        let mut cut = super::clip::Body::default();
        cut.add_below(&cur, pl.normal, pl.offset, |p| p, false);
        if cut.triangles.is_empty() {
            return None;
        }
        let (h, _) = hull::convex_hull(&cut.positions).ok()?;
        if h.volume <= 1e-12 * a.volume.max(b.volume) {
            return None;
        }
        cur = h;
    }
    Some(cur)
}

/// Relative tolerance (of the extent) for coincident faces and separated parts.
const COINCIDENT: f64 = 1e-9;

impl Compound {
    /// Build a compound cavity from each part's points (file coordinates, cm; each part is their
    /// convex hull) and the mouth, as indices into the points of part `mouth_part`.
    ///
    /// Errors name the part and the fix: a part that is no solid, two parts that overlap, a part
    /// that touches no other, a cavity in pieces, a mouth that is not a whole face of its part,
    /// or one that lies on a portal.
    pub fn build(parts: &[Vec<DVec3>], mouth_part: usize, mouth: &[usize]) -> Result<Compound, ShapeError> {
        if parts.is_empty() {
            return Err(shape_error("parts", "there are no parts", "give at least one part with its vertices"));
        }
        let all: Vec<DVec3> = parts.iter().flatten().copied().collect();
        let centre = all.iter().copied().sum::<DVec3>() / all.len().max(1) as f64;
        let extent = all.iter().map(|p| (*p - centre).length()).fold(0.0, f64::max);
        let tol = COINCIDENT * extent;
        let mut hulls = Vec::with_capacity(parts.len());
        for (k, points) in parts.iter().enumerate() {
            let (h, _) = hull::convex_hull(points).map_err(|p| {
                shape_error(format!("parts[{k}].vertices"), format!("part {k}: {p}"), p.fix().to_string())
            })?;
            hulls.push(h);
        }
        if mouth_part >= parts.len() {
            return Err(shape_error(
                "mouth.part",
                format!("there is no part {mouth_part}: there are {} parts", parts.len()),
                format!("give a part index in 0..={}", parts.len() - 1),
            ));
        }
        // The mouth is validated against its part as a convex vessel of its own would be.
        let (alone, _) = Vessel::build("part", &parts[mouth_part], mouth, 0.0).map_err(|e| ShapeError {
            field: e.field.replacen("mouth", "mouth.vertices", 1),
            problem: format!("part {mouth_part}: {}", e.problem),
            ..e
        })?;
        let mouth_pts: Vec<DVec3> = alone.mouth_points().into_iter().map(|p| p + alone.center).collect();
        let mouth_normal = alone.mouth_normal;

        let planes: Vec<Vec<Plane>> = hulls.iter().map(Hull::planes).collect();
        let mut portals = Vec::new();
        for a in 0..hulls.len() {
            for b in a + 1..hulls.len() {
                let found = shared_faces(&hulls[a], &planes[a], &hulls[b], &planes[b], tol, extent);
                if found.is_empty() && !separated(&hulls[a], &planes[a], &hulls[b], &planes[b], tol) {
                    return Err(shape_error(
                        format!("parts[{b}]"),
                        format!("parts {a} and {b} overlap (their interiors intersect)"),
                        "give parts that only touch, sharing whole or partial faces",
                    ));
                }
                portals.extend(found.into_iter().map(|(polygon, normal, area)| Portal {
                    parts: [a, b],
                    polygon,
                    normal,
                    area,
                }));
            }
        }
        for p in portals.iter().filter(|p| p.parts.contains(&mouth_part)) {
            let out = if p.parts[0] == mouth_part { p.normal } else { -p.normal };
            if out.dot(mouth_normal) > 1.0 - 1e-9 && (out.dot(p.polygon[0]) - out.dot(mouth_pts[0])).abs() <= tol {
                return Err(shape_error(
                    "mouth",
                    format!("the mouth lies on the portal between parts {} and {}", p.parts[0], p.parts[1]),
                    "choose a face of the mouth's part that no other part touches",
                ));
            }
        }
        // Every part reached from part 0 through the portals.
        let reached = spread(&portals, hulls.len(), 0, |_| true);
        if let Some(k) = (0..hulls.len()).find(|&k| !reached[k]) {
            let touches = portals.iter().any(|p| p.parts.contains(&k));
            let apart: Vec<String> = (0..hulls.len()).filter(|&j| !reached[j]).map(|j| j.to_string()).collect();
            return Err(if touches {
                shape_error(
                    format!("parts[{k}]"),
                    format!("the cavity is in pieces: parts {} are not connected to part 0", apart.join(", ")),
                    "join the pieces with a part (a pipe) that shares a face with each",
                )
            } else {
                shape_error(
                    format!("parts[{k}]"),
                    format!("part {k} touches no other part"),
                    "move it so that one of its faces lies on a face of another part",
                )
            });
        }
        let volume = hulls.iter().map(|h| h.volume).sum();
        Ok(Compound { parts: hulls, portals, mouth_part, mouth: mouth_pts, mouth_normal, volume, planes, walls: None })
    }

    /// The same cavity with walls of `thickness` cm ([`Walls`]); 0 keeps thin walls.
    pub fn with_walls(mut self, thickness: f64) -> Result<Compound, ShapeError> {
        if !thickness.is_finite() || thickness < 0.0 {
            return Err(shape_error(
                "thickness",
                format!("{} is not a wall thickness", crate::input::num(thickness)),
                "give a finite thickness ≥ 0 cm (0 for thin walls)",
            ));
        }
        if thickness == 0.0 {
            self.walls = None;
            return Ok(self);
        }
        let extent = self.parts.iter().flat_map(|h| &h.vertices).map(|v| v.length()).fold(0.0, f64::max);
        let tol = COINCIDENT * extent.max(1.0);
        let mut grown = Vec::with_capacity(self.parts.len());
        for (k, (h, planes)) in self.parts.iter().zip(&self.planes).enumerate() {
            let pushed: Vec<Plane> = planes
                .iter()
                .map(|p| {
                    let mouth = k == self.mouth_part
                        && p.normal.dot(self.mouth_normal) > 1.0 - 1e-9
                        && (p.offset - p.normal.dot(self.mouth[0])).abs() <= tol;
                    Plane { offset: if mouth { p.offset } else { p.offset + thickness }, ..*p }
                })
                .collect();
            grown.push(hull::intersect_halfspaces(&pushed, h.centroid()).map_err(|e| {
                shape_error("thickness", format!("part {k} grown by {thickness} cm: {e}"), "use a smaller thickness")
            })?);
        }
        self.walls = Some(Walls::union(thickness, grown));
        Ok(self)
    }

    /// The hulls whose signed volumes below a level add up to the outer solid's: (hull, counted
    /// negatively). Thin walls: the parts.
    pub fn outer_solids(&self) -> Vec<(&Hull, bool)> {
        match &self.walls {
            None => self.parts.iter().map(|h| (h, false)).collect(),
            Some(w) => w.grown.iter().map(|h| (h, false)).chain(w.overlaps.iter().map(|h| (h, true))).collect(),
        }
    }

    /// (volume, cross-section area) of the outer solid below `level` along `up`, exact: the signed
    /// sum over [`Compound::outer_solids`].
    pub fn outer_below(&self, up: DVec3, level: f64) -> (f64, f64) {
        self.outer_solids().into_iter().fold((0.0, 0.0), |(v, a), (h, less)| {
            let (dv, da) = hull_below(h, up, level);
            if less { (v - dv, a - da) } else { (v + dv, a + da) }
        })
    }

    /// The same cavity with `origin` moved to 0 (e.g. into a vessel frame centred on C).
    pub fn relative_to(&self, origin: DVec3) -> Compound {
        let parts: Vec<Hull> = self.parts.iter().map(|h| h.relative_to(origin)).collect();
        Compound {
            planes: parts.iter().map(Hull::planes).collect(),
            parts,
            portals: self
                .portals
                .iter()
                .map(|p| Portal { polygon: p.polygon.iter().map(|v| *v - origin).collect(), ..p.clone() })
                .collect(),
            mouth: self.mouth.iter().map(|v| *v - origin).collect(),
            walls: self.walls.as_ref().map(|w| w.map(|h| h.relative_to(origin), 1.0)),
            ..self.clone()
        }
    }

    /// The same cavity scaled by `lambda` about the origin (lengths × λ, volumes × λ³).
    pub fn scaled(&self, lambda: f64) -> Compound {
        let parts: Vec<Hull> = self.parts.iter().map(|h| h.scaled(lambda)).collect();
        Compound {
            planes: parts.iter().map(Hull::planes).collect(),
            parts,
            portals: self
                .portals
                .iter()
                .map(|p| Portal {
                    polygon: p.polygon.iter().map(|v| *v * lambda).collect(),
                    area: p.area * lambda * lambda,
                    ..p.clone()
                })
                .collect(),
            mouth: self.mouth.iter().map(|v| *v * lambda).collect(),
            volume: self.volume * lambda.powi(3),
            walls: self.walls.as_ref().map(|w| w.map(|h| h.scaled(lambda), lambda)),
            ..self.clone()
        }
    }

    /// Whether a point is inside some part (within `slack` cm of its faces).
    pub fn contains(&self, x: DVec3, slack: f64) -> bool {
        self.planes.iter().any(|planes| planes.iter().all(|p| p.normal.dot(x) <= p.offset + slack))
    }

    /// The part a point is in, or nearest to being in (the least violated face; the first of ties).
    pub fn part_at(&self, x: DVec3) -> usize {
        let outside =
            |planes: &Vec<Plane>| planes.iter().map(|p| p.normal.dot(x) - p.offset).fold(f64::NEG_INFINITY, f64::max);
        (0..self.planes.len())
            .min_by(|&a, &b| outside(&self.planes[a]).max(0.0).total_cmp(&outside(&self.planes[b]).max(0.0)))
            .unwrap_or(0)
    }

    /// A drop at `x` in part `part` falling along −`up`: where it leaves the part, if that is
    /// through a portal (the part beyond and the point), or `None` where it lands on a wall.
    pub fn drop_through(&self, part: usize, x: DVec3, up: DVec3) -> Option<(usize, DVec3)> {
        let mut t = f64::INFINITY;
        for p in &self.planes[part] {
            let rate = -p.normal.dot(up);
            if rate > 1e-12 {
                t = t.min(((p.offset - p.normal.dot(x)) / rate).max(0.0));
            }
        }
        if !t.is_finite() {
            return None;
        }
        let y = x - up * t;
        let scale = self.parts[part].vertices.iter().map(|v| (*v - y).length()).fold(0.0, f64::max);
        let tol = 1e-9 * scale;
        self.portals.iter().find_map(|p| {
            let (out, other) = match p.parts {
                [a, b] if a == part => (p.normal, b),
                [a, b] if b == part => (-p.normal, a),
                _ => return None,
            };
            if out.dot(up) >= 0.0 || (out.dot(y) - out.dot(p.polygon[0])).abs() > tol {
                return None;
            }
            let n = p.polygon.len();
            let inside = (0..n).all(|k| {
                let (a, b) = (p.polygon[k], p.polygon[(k + 1) % n]);
                (b - a).cross(y - a).dot(p.normal) >= -tol * (b - a).length()
            });
            inside.then_some((other, y))
        })
    }

    /// The lowest and highest heights of the cavity's vertices along `up`, cm.
    pub fn extent(&self, up: DVec3) -> (f64, f64) {
        let heights = self.parts.iter().flat_map(|h| &h.vertices).map(|v| up.dot(*v));
        heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)))
    }

    /// The overflow point of the mouth along `up`: its lowest vertex (the first of ties).
    pub fn overflow_point(&self, up: DVec3) -> DVec3 {
        self.mouth.iter().copied().min_by(|a, b| up.dot(*a).total_cmp(&up.dot(*b))).unwrap_or_default()
    }

    /// Each part marked when `parts` lists it: a body's parts as the functions take them.
    pub fn mask(&self, parts: &[usize]) -> Vec<bool> {
        (0..self.parts.len()).map(|k| parts.contains(&k)).collect()
    }

    /// Which parts the liquid filling from the lowest point (along `up`) reaches below `level`:
    /// the part holding the lowest vertex, and every part joined to a reached one by a portal
    /// whose lowest point is below the level.
    pub fn reached(&self, up: DVec3, level: f64) -> Vec<bool> {
        let low = |pts: &[DVec3]| pts.iter().map(|v| up.dot(*v)).fold(f64::INFINITY, f64::min);
        let lows: Vec<f64> = self.parts.iter().map(|h| low(&h.vertices)).collect();
        let start = (0..lows.len()).min_by(|&a, &b| lows[a].total_cmp(&lows[b])).unwrap_or(0);
        if !(level > lows[start]) {
            return vec![false; self.parts.len()];
        }
        let open: Vec<bool> = self.portals.iter().map(|p| low(&p.polygon) < level).collect();
        spread(&self.portals, self.parts.len(), start, |k| open[k])
    }

    /// Volume (cc) below `level` (along `up`, file coordinates) of the liquid that fills the
    /// cavity from its lowest point: the sum of the reached parts' exact clipped volumes.
    pub fn fill_volume(&self, up: DVec3, level: f64) -> f64 {
        let reached = self.reached(up, level);
        self.parts.iter().zip(&reached).filter(|(_, r)| **r).map(|(h, _)| hull_below(h, up, level).0).sum()
    }
}

/// The parts (of `parts`) reached from part `start` through the portals `open(k)` lets through.
fn spread(portals: &[Portal], parts: usize, start: usize, open: impl Fn(usize) -> bool) -> Vec<bool> {
    let mut reached = vec![false; parts];
    reached[start] = true;
    let mut grew = true;
    while grew {
        grew = false;
        for (k, p) in portals.iter().enumerate() {
            let [a, b] = p.parts;
            if reached[a] != reached[b] && open(k) {
                reached[a] = true;
                reached[b] = true;
                grew = true;
            }
        }
    }
    reached
}

/// The face of `hull` on `plane`: its vertices on the plane, counter-clockwise around the normal.
fn face(hull: &Hull, plane: &Plane, tol: f64) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> =
        hull.vertices.iter().copied().filter(|v| (plane.normal.dot(*v) - plane.offset).abs() <= tol).collect();
    let c = pts.iter().copied().sum::<DVec3>() / pts.len().max(1) as f64;
    let u = plane.normal.any_orthonormal_vector();
    let w = plane.normal.cross(u);
    pts.sort_by(|a, b| {
        let (da, db) = (*a - c, *b - c);
        da.dot(w).atan2(da.dot(u)).total_cmp(&db.dot(w).atan2(db.dot(u)))
    });
    pts
}

/// The polygons where a face of `a` lies on a face of `b` facing it, with `a`'s outward normal
/// and their area (at least `tol · extent`).
fn shared_faces(
    a: &Hull,
    pa: &[Plane],
    b: &Hull,
    pb: &[Plane],
    tol: f64,
    extent: f64,
) -> Vec<(Vec<DVec3>, DVec3, f64)> {
    let mut out = Vec::new();
    for p in pa {
        for q in pb {
            if p.normal.dot(q.normal) > -1.0 + 1e-9 || (p.offset + q.offset).abs() > tol {
                continue;
            }
            let fa = face(a, p, tol);
            let mut fb = face(b, q, tol);
            fb.reverse(); // counter-clockwise around p's normal
            let common = crate::vessel::polygon::clip_convex(&fa, &fb, p.normal);
            let area = polygon_area(&common, p.normal);
            if common.len() >= 3 && area > tol * extent {
                out.push((common, p.normal, area));
            }
        }
    }
    out
}

/// Whether convex hulls `a` and `b` have disjoint interiors: a face plane of either, or the
/// cross product of an edge of each, separates them (within `tol`).
fn separated(a: &Hull, pa: &[Plane], b: &Hull, pb: &[Plane], tol: f64) -> bool {
    let apart = |planes: &[Plane], other: &Hull| {
        planes.iter().any(|p| other.vertices.iter().all(|v| p.normal.dot(*v) >= p.offset - tol))
    };
    if apart(pa, b) || apart(pb, a) {
        return true;
    }
    let span = |h: &Hull, n: DVec3| {
        h.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(n.dot(*v)), hi.max(n.dot(*v))))
    };
    for ea in &a.edges {
        let da = a.vertices[ea[1] as usize] - a.vertices[ea[0] as usize];
        for eb in &b.edges {
            let n = da.cross(b.vertices[eb[1] as usize] - b.vertices[eb[0] as usize]);
            if n.length_squared() <= 1e-24 * da.length_squared() {
                continue;
            }
            let n = n.normalize();
            let ((alo, ahi), (blo, bhi)) = (span(a, n), span(b, n));
            if ahi <= blo + tol || bhi <= alo + tol {
                return true;
            }
        }
    }
    false
}

/// A lathe: the profile (radius, height) pairs from the bottom up, turned about the y axis with
/// `segments` points per ring; each slab between two profile points is a convex frustum part,
/// so the decomposition is exact. Returns the parts' points and the mouth (the top ring) as
/// indices into the last part's points.
pub fn lathe(profile: &[[f64; 2]], segments: usize) -> Result<(Vec<Vec<DVec3>>, Vec<usize>), ShapeError> {
    if profile.len() < 2 {
        return Err(shape_error(
            "lathe.profile",
            "needs at least 2 points",
            "give [radius, height] pairs from the bottom up",
        ));
    }
    if segments < 3 {
        return Err(shape_error("lathe.segments", format!("{segments} is too few"), "give at least 3 segments"));
    }
    for (k, w) in profile.windows(2).enumerate() {
        if !(w[1][1] > w[0][1]) {
            return Err(shape_error(
                format!("lathe.profile[{}]", k + 1),
                format!("height {} does not rise above {}", w[1][1], w[0][1]),
                "list the profile from the bottom up with rising heights",
            ));
        }
    }
    for (k, p) in profile.iter().enumerate() {
        if !(p[0] >= 0.0) || !p[0].is_finite() || !p[1].is_finite() {
            return Err(shape_error(
                format!("lathe.profile[{k}]"),
                format!("{p:?} is not a radius and a height"),
                "give a radius ≥ 0 and a finite height, cm",
            ));
        }
    }
    if profile.last().is_some_and(|p| !(p[0] > 0.0)) {
        return Err(shape_error(
            "lathe.profile",
            "the top radius is 0: there is no mouth",
            "end the profile with a radius > 0",
        ));
    }
    let ring = |[r, y]: [f64; 2]| -> Vec<DVec3> {
        if r == 0.0 {
            return vec![DVec3::new(0.0, y, 0.0)];
        }
        (0..segments)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / segments as f64;
                DVec3::new(r * a.cos(), y, -r * a.sin())
            })
            .collect()
    };
    let mut parts = Vec::with_capacity(profile.len() - 1);
    for w in profile.windows(2) {
        let mut pts = ring(w[0]);
        pts.extend(ring(w[1]));
        parts.push(pts);
    }
    let top = parts.last().map_or(0, Vec::len);
    Ok((parts, (top - segments..top).collect()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::vessel::pockets::{Body, Settled};

    /// The corners of the box [lo, hi] (corner k takes hi on axis i where bit i of k is set).
    pub(crate) fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Vec<DVec3> {
        (0..8)
            .map(|k| {
                DVec3::new(
                    if k & 1 == 0 { lo[0] } else { hi[0] },
                    if k & 2 == 0 { lo[1] } else { hi[1] },
                    if k & 4 == 0 { lo[2] } else { hi[2] },
                )
            })
            .collect()
    }

    /// The top face of a cuboid from `cuboid` (indices 2, 3, 6, 7: y = hi).
    const TOP: [usize; 4] = [2, 3, 7, 6];

    #[test]
    fn an_upright_lathe_bottle_holds_the_sum_of_its_frustums() {
        // A bottle: a base, a wide body, a shoulder, a narrow neck.
        let profile = [[3.0, 0.0], [4.0, 2.0], [4.0, 12.0], [1.5, 15.0], [1.2, 19.0]];
        let n = 48;
        let (parts, mouth) = lathe(&profile, n).unwrap();
        let c = Compound::build(&parts, parts.len() - 1, &mouth).unwrap();
        assert_eq!(c.portals.len(), profile.len() - 2, "one portal between each two slabs");
        // A regular n-gon of circumradius r has area n r² sin(2π/n) / 2; a slab cut by a level
        // plane is a frustum of a pyramid: V = h (A₀ + A₁ + √(A₀A₁)) / 3.
        let area = |r: f64| 0.5 * n as f64 * r * r * (std::f64::consts::TAU / n as f64).sin();
        let frustums = |h: f64| -> f64 {
            profile
                .windows(2)
                .map(|w| {
                    let ([r0, y0], [r1, y1]) = (w[0], w[1]);
                    if h <= y0 {
                        return 0.0;
                    }
                    let y = h.min(y1);
                    let r = r0 + (r1 - r0) * (y - y0) / (y1 - y0);
                    let (a0, a1) = (area(r0), area(r));
                    (y - y0) * (a0 + a1 + (a0 * a1).sqrt()) / 3.0
                })
                .sum()
        };
        for h in [0.5, 2.0, 7.3, 12.0, 13.9, 15.0, 17.25, 19.0, 25.0] {
            let (got, want) = (c.fill_volume(DVec3::Y, h), frustums(h));
            assert!((got - want).abs() <= 1e-12 * want, "H {h}: {got} against the frustums' {want}");
        }
        assert!((c.volume - frustums(19.0)).abs() <= 1e-12 * c.volume);
    }

    #[test]
    fn an_l_channel_has_one_portal_and_fills_past_it_only_below_the_level() {
        // A horizontal leg and a vertical leg standing on its right end.
        let parts = vec![cuboid([0.0, 0.0, 0.0], [30.0, 10.0, 10.0]), cuboid([20.0, 10.0, 0.0], [30.0, 40.0, 10.0])];
        let c = Compound::build(&parts, 1, &TOP).unwrap();
        assert_eq!(c.portals.len(), 1);
        let p = &c.portals[0];
        assert_eq!(p.parts, [0, 1]);
        assert!((p.area - 100.0).abs() < 1e-9 && (p.normal - DVec3::Y).length() < 1e-12, "{p:?}");
        assert!((c.volume - (3000.0 + 3000.0)).abs() < 1e-9);
        // Upright: the leg fills first; above y = 10 the vertical leg fills too.
        assert!((c.fill_volume(DVec3::Y, 4.0) - 1200.0).abs() < 1e-9);
        assert!((c.fill_volume(DVec3::Y, 25.0) - (3000.0 + 1500.0)).abs() < 1e-9);
    }

    #[test]
    fn communicating_boxes_fill_together_and_a_tilt_keeps_the_far_box_dry_above_the_pipe() {
        // Two boxes joined at the bottom by a 2 × 2 pipe.
        let parts = vec![
            cuboid([0.0, 0.0, 0.0], [10.0, 10.0, 10.0]),
            cuboid([10.0, 0.0, 4.0], [20.0, 2.0, 6.0]),
            cuboid([20.0, 0.0, 0.0], [30.0, 10.0, 10.0]),
        ];
        let c = Compound::build(&parts, 0, &TOP).unwrap();
        assert_eq!(c.portals.len(), 2);
        assert!(c.portals.iter().all(|p| (p.area - 4.0).abs() < 1e-9));
        // Level upright: one level in both boxes and the pipe.
        assert!((c.fill_volume(DVec3::Y, 5.0) - (500.0 + 40.0 + 500.0)).abs() < 1e-9);
        // Poured in, it comes to rest as one body with one level on both sides: 100 L + 100 L
        // + 20 (L ≥ 2) = 1040 at L = 5; below the pipe's top, 220 L = 330 at L = 1.5.
        for (v, level) in [(1040.0, 5.0), (330.0, 1.5)] {
            let s = c.settle(DVec3::Y, v);
            assert_eq!(s.bodies.len(), 1, "{s:?}");
            assert_eq!(s.bodies[0].parts, vec![0, 1, 2]);
            assert!((s.bodies[0].level - level).abs() < 1e-9, "{v} cc: {s:?}");
        }
        // Seen along a tilt that lowers the first box: the pipe's mouth at x = 10 is its lowest
        // point; below it nothing passes.
        let up = DVec3::new(0.1, 1.0, 0.0).normalize();
        let pipe_low = up.dot(DVec3::new(10.0, 0.0, 4.0));
        let below = c.reached(up, pipe_low - 1e-6);
        assert_eq!(below, vec![true, false, false]);
        let above = c.reached(up, pipe_low + 1e-6);
        assert_eq!(above, vec![true, true, false], "the pipe fills before the far box");
    }

    #[test]
    fn liquid_poured_past_a_high_pipe_fills_the_far_box_from_its_bottom_before_the_levels_meet() {
        // Two boxes joined at the top (y 8..10) by a pipe; the mouth is the first box's top.
        let parts = vec![
            cuboid([0.0, 0.0, 0.0], [10.0, 10.0, 10.0]),
            cuboid([10.0, 8.0, 4.0], [20.0, 10.0, 6.0]),
            cuboid([20.0, 0.0, 0.0], [30.0, 10.0, 10.0]),
        ];
        let c = Compound::build(&parts, 0, &TOP).unwrap();
        let body = |parts: &[usize], level: f64, volume: f64| Body { parts: parts.to_vec(), level, volume };
        let close = |got: &Settled, want: &[Body], spilled: f64| {
            assert_eq!(got.bodies.len(), want.len(), "{got:?}");
            for (g, w) in got.bodies.iter().zip(want) {
                assert_eq!(g.parts, w.parts, "{got:?}");
                assert!((g.level - w.level).abs() < 1e-9 && (g.volume - w.volume).abs() < 1e-9, "{g:?} against {w:?}");
            }
            assert!((got.spilled - spilled).abs() < 1e-9, "{got:?}");
        };
        close(&c.settle(DVec3::Y, 300.0), &[body(&[0], 3.0, 300.0)], 0.0);
        // Past the saddle at y = 8 the overflow falls into the far box; the first stays at 8.
        close(&c.settle(DVec3::Y, 1000.0), &[body(&[0, 1], 8.0, 800.0), body(&[2], 2.0, 200.0)], 0.0);
        // The far box full to 8: one body, 100 L + 100 L + 20 (L − 8) = 2000.
        close(&c.settle(DVec3::Y, 2000.0), &[body(&[0, 1, 2], 2160.0 / 220.0, 2000.0)], 0.0);
        // At the mouth (y = 10) it holds 2040 and spills the rest.
        close(&c.settle(DVec3::Y, 5000.0), &[body(&[0, 1, 2], 10.0, 2040.0)], 2960.0);
        assert!((c.max_volume(DVec3::Y) - 2040.0).abs() < 1e-9);
    }

    #[test]
    fn a_tray_fills_cell_after_cell_and_holds_the_boxes_below_its_mouth_when_tilted() {
        // 3 × 2 cells 9 × 5 × 9, 1 cm walls apart (cells sharing a face would be joined by a
        // portal), under one head space 30 × 10 × 20; the mouth is its top.
        let mut parts = vec![cuboid([0.0, 5.0, 0.0], [30.0, 15.0, 20.0])];
        for i in 0..3 {
            for j in 0..2 {
                let (x, z) = (10.0 * i as f64 + 0.5, 10.0 * j as f64 + 0.5);
                parts.push(cuboid([x, 0.0, z], [x + 9.0, 5.0, z + 9.0]));
            }
        }
        let c = Compound::build(&parts, 0, &TOP).unwrap();
        assert_eq!(c.portals.len(), 6);
        // Upright: the first cell fills, then the next, one after another.
        let s = c.settle(DVec3::Y, 1200.0);
        assert_eq!(s.bodies.len(), 2, "{s:?}");
        assert!((s.bodies[0].level - 5.0).abs() < 1e-9 && (s.bodies[0].volume - 810.0).abs() < 1e-9, "{s:?}");
        assert_eq!(s.bodies[0].parts.len(), 3, "two cells and the head space: {s:?}");
        assert!((s.bodies[1].level - 390.0 / 81.0).abs() < 1e-9 && s.bodies[1].parts.len() == 1, "{s:?}");
        // Tilted about z by θ: the cells whose rim's lowest point is below the mouth's lowest
        // point F are under the main body and hold their box below the plane through F; the
        // others hold nothing (filled from the lowest point). Closed form: a rectangle
        // [x₀, x₁] × [y₀, y₁] below n₁x + n₂y ≤ F has area
        // Σ_S (−1)^|S| max(0, F − n·lo − Σ_{i∈S} nᵢaᵢ)² / (2 n₁ n₂).
        for deg in [5.0f64, 20.0, 40.0, 60.0] {
            let t = deg.to_radians();
            let up = DVec3::new(t.sin(), t.cos(), 0.0);
            let f = up.dot(DVec3::new(0.0, 15.0, 0.0));
            let below = |lo: [f64; 3], hi: [f64; 3]| {
                let (n1, n2) = (up.x, up.y);
                let (a1, a2) = (hi[0] - lo[0], hi[1] - lo[1]);
                let d = f - n1 * lo[0] - n2 * lo[1];
                let sq = |x: f64| x.max(0.0).powi(2);
                (sq(d) - sq(d - n1 * a1) - sq(d - n2 * a2) + sq(d - n1 * a1 - n2 * a2)) / (2.0 * n1 * n2)
                    * (hi[2] - lo[2])
            };
            let mut want = below([0.0, 5.0, 0.0], [30.0, 15.0, 20.0]);
            for i in 0..3 {
                let x = 10.0 * i as f64 + 0.5;
                if up.dot(DVec3::new(x, 5.0, 0.0)) < f {
                    want += 2.0 * below([x, 0.0, 0.0], [x + 9.0, 5.0, 9.0]);
                }
            }
            let got = c.max_volume(up);
            assert!((got - want).abs() <= 1e-9 * want, "θ {deg}°: {got} against {want}");
        }
    }

    #[test]
    fn an_upright_bottle_settles_at_the_level_of_its_volume() {
        let profile = [[3.0, 0.0], [4.0, 2.0], [4.0, 12.0], [1.5, 15.0], [1.2, 19.0]];
        let (parts, mouth) = lathe(&profile, 32).unwrap();
        let c = Compound::build(&parts, parts.len() - 1, &mouth).unwrap();
        for v in [10.0, 300.0, 520.0, 560.0] {
            let s = c.settle(DVec3::Y, v);
            assert_eq!(s.bodies.len(), 1, "{s:?}");
            let b = &s.bodies[0];
            assert!((c.fill_volume(DVec3::Y, b.level) - v).abs() <= 1e-9 * v, "{v} cc settles at {}", b.level);
        }
        let full = c.settle(DVec3::Y, 1e6);
        assert!((full.held() - c.volume).abs() <= 1e-9 * c.volume && full.spilled > 0.0, "{full:?}");
    }

    #[test]
    fn a_bottle_lying_level_holds_the_volume_below_its_necks_lowest_line() {
        // A cylindrical neck (r 1.5), so the neck's lowest line is the mouth's lowest point.
        let (n, neck) = (48usize, 1.5);
        let profile = [[3.0, 0.0], [4.0, 2.0], [4.0, 12.0], [neck, 15.0], [neck, 19.0]];
        let (parts, mouth) = lathe(&profile, n).unwrap();
        let c = Compound::build(&parts, parts.len() - 1, &mouth).unwrap();
        // θ = 90°: up is the vessel's x axis; the bottle lies on its −x side.
        let up = DVec3::X;
        let line = -neck; // the neck's lowest line (a ring vertex at angle π)
        // Independently: a section at height y is the regular n-gon of radius r(y) in the x–z
        // plane; its part with x ≤ line, clipped in 2-D. With the cut edges fixed its corners move
        // linearly in r, so its area is quadratic in r, and in y on a linear slab: Simpson's rule
        // is exact between the heights where the line passes a corner (r·cos aₖ = line).
        let section = |r: f64| -> f64 {
            let ring: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    (r * a.cos(), -r * a.sin())
                })
                .collect();
            let mut out: Vec<(f64, f64)> = Vec::new();
            for i in 0..n {
                let (p, q) = (ring[i], ring[(i + 1) % n]);
                let (ip, iq) = (p.0 <= line, q.0 <= line);
                if ip {
                    out.push(p);
                }
                if ip != iq {
                    let t = (line - p.0) / (q.0 - p.0);
                    out.push((line, p.1 + t * (q.1 - p.1)));
                }
            }
            let k = out.len();
            (0..k).map(|i| out[i].0 * out[(i + 1) % k].1 - out[(i + 1) % k].0 * out[i].1).sum::<f64>().abs() / 2.0
        };
        let mut want = 0.0;
        for w in profile.windows(2) {
            let ([r0, y0], [r1, y1]) = (w[0], w[1]);
            let r = |y: f64| r0 + (r1 - r0) * (y - y0) / (y1 - y0);
            let mut cuts = vec![y0, y1];
            if r1 != r0 {
                for i in 0..n {
                    let ca = (std::f64::consts::TAU * i as f64 / n as f64).cos();
                    if ca < 0.0 {
                        let y = y0 + (line / ca - r0) / (r1 - r0) * (y1 - y0);
                        if y > y0 && y < y1 {
                            cuts.push(y);
                        }
                    }
                }
            }
            cuts.sort_by(f64::total_cmp);
            for p in cuts.windows(2) {
                let (a, b) = (p[0], p[1]);
                want += (b - a) / 6.0 * (section(r(a)) + 4.0 * section(r(0.5 * (a + b))) + section(r(b)));
            }
        }
        let got = c.max_volume(up);
        assert!((got - want).abs() <= 1e-12 * want, "lying: holds {got} against {want}");
        let poured = c.settle(up, 2.0 * c.volume);
        assert!((poured.held() - want).abs() <= 1e-12 * want && poured.spilled > 0.0, "{poured:?}");
    }

    #[test]
    fn bad_parts_are_refused_naming_the_part_and_the_fix() {
        let a = cuboid([0.0, 0.0, 0.0], [10.0, 10.0, 10.0]);
        let overlapping =
            Compound::build(&[a.clone(), cuboid([5.0, 0.0, 0.0], [15.0, 10.0, 10.0])], 0, &TOP).unwrap_err();
        assert!(overlapping.problem.contains("parts 0 and 1 overlap"), "{overlapping:?}");
        let alone = Compound::build(&[a.clone(), cuboid([20.0, 0.0, 0.0], [30.0, 10.0, 10.0])], 0, &TOP).unwrap_err();
        assert_eq!(alone.field, "parts[1]");
        assert!(alone.problem.contains("touches no other part"), "{alone:?}");
        let pieces = Compound::build(
            &[
                a.clone(),
                cuboid([10.0, 0.0, 0.0], [20.0, 10.0, 10.0]),
                cuboid([40.0, 0.0, 0.0], [50.0, 10.0, 10.0]),
                cuboid([50.0, 0.0, 0.0], [60.0, 10.0, 10.0]),
            ],
            0,
            &TOP,
        )
        .unwrap_err();
        assert!(pieces.problem.contains("in pieces") && pieces.field == "parts[2]", "{pieces:?}");
        // The mouth on the face the second part stands on.
        let on_portal =
            Compound::build(&[a.clone(), cuboid([0.0, 10.0, 0.0], [10.0, 20.0, 10.0])], 0, &TOP).unwrap_err();
        assert!(on_portal.problem.contains("portal between parts 0 and 1"), "{on_portal:?}");
        let flat = Compound::build(&[a.clone(), cuboid([10.0, 0.0, 0.0], [10.0, 10.0, 10.0])], 0, &TOP).unwrap_err();
        assert_eq!(flat.field, "parts[1].vertices", "{flat:?}");
        let bad_mouth = Compound::build(&[a], 0, &[0, 1, 2]).unwrap_err();
        assert!(bad_mouth.field.starts_with("mouth"), "{bad_mouth:?}");
    }
}
