//! Vessel geometry: a convex cavity with one open face (the mouth), an optional wall thickness,
//! and the exact f64 vessel functions of the paper (see [`functions`] and `README.md` here).
//!
//! Shapes are kept apart from queries: a [`Vessel`] is built once (validated, in its own frame
//! with origin C), and [`Vessel::at`] gives the functions at one tilt.

pub mod clip;
pub mod compound;
pub mod file;
pub mod functions;
pub mod hull;
pub mod mesh;
pub mod parry;
pub mod pockets;
pub mod polygon;
pub mod random;
pub mod shapes;
pub mod slabs;
pub mod sphere;

use std::sync::Arc;

use glam::{DQuat, DVec3};

pub use functions::{HeightSolve, VesselAt};
pub use hull::{Hull, HullProblem};

use crate::tilt::{self, Tilt};

/// A validated convex vessel, in its own frame: origin at C, axes as in its file, cm.
#[derive(Clone, Debug)]
pub struct Vessel {
    /// Name from the file (or the file stem).
    pub name: String,
    /// C, the centre of the minimal enclosing sphere of the outer hull, in file coordinates (cm).
    pub center: DVec3,
    /// r, the radius of that sphere, cm.
    pub radius: f64,
    /// Wall thickness, cm (0: the outer hull is the cavity).
    pub thickness: f64,
    /// The cavity (where liquid can be), vessel frame.
    pub cavity: Hull,
    /// The outer hull (walls included), vessel frame; equal to `cavity` when `thickness` is 0.
    pub outer: Hull,
    /// Mouth polygon as indices into `cavity.vertices`, counter-clockwise seen from outside.
    pub mouth: Vec<u32>,
    /// Outward unit normal of the mouth face, vessel frame.
    pub mouth_normal: DVec3,
    /// Number of planar faces of the cavity hull (coplanar triangles merged).
    pub faces: usize,
    /// The cavity's face planes (vessel frame, outward): inside is `normal·x ≤ offset` for all.
    pub cavity_planes: Vec<hull::Plane>,
    /// The outer hull's bounding box in the vessel frame (min, max corners), cm.
    pub bounds: [DVec3; 2],
    /// What kind of cavity it is: one convex hull, or convex parts joined by portals.
    pub kind: Kind,
}

/// A vessel's cavity: the paper's convex one, or a compound one (bottles, trays).
#[derive(Clone, Debug)]
pub enum Kind {
    /// One convex hull, [`Vessel::cavity`]; its functions are [`Vessel::at`]'s.
    Convex,
    /// Convex parts and the portals between them (vessel frame). Then [`Vessel::cavity`] is the
    /// mouth's part alone (the mouth tests use it), [`Vessel::outer`] the convex hull of every
    /// part (its envelope: bounds, culls, drawing), and liquid is held as bodies
    /// ([`pockets::Pockets`]), never through the convex functions of [`Vessel::at`].
    Compound(Arc<compound::Compound>),
}

/// What is wrong with a vessel description, naming the field at fault and the fix.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeError {
    /// The field, e.g. `mouth[2]` or `vertices`.
    pub field: String,
    /// What is wrong.
    pub problem: String,
    /// What would be valid.
    pub fix: String,
}

fn shape_error(field: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> ShapeError {
    ShapeError { field: field.into(), problem: problem.into(), fix: fix.into() }
}

/// Relative tolerance (of the extent) for a mouth vertex to count as on the mouth plane.
const PLANAR: f64 = 1e-7;

impl Vessel {
    /// Build a vessel from points (file coordinates, cm), the mouth as indices into them, and a
    /// wall thickness (cm). Returns the vessel and warnings (e.g. points inside the hull).
    pub fn build(
        name: &str,
        points: &[DVec3],
        mouth: &[usize],
        thickness: f64,
    ) -> Result<(Vessel, Vec<String>), ShapeError> {
        Vessel::build_on(name, points, mouth, thickness, None, None)
    }

    /// [`Vessel::build`] with the outer solid given (a convex hull, file coordinates, which must
    /// contain the cavity: a mesh's outer wall; `thickness` is then the least wall thickness
    /// measured, cm) and the points' convex hull already made (with each hull vertex's point, as
    /// [`hull::convex_hull`] gives it), each when there is one.
    pub fn build_on(
        name: &str,
        points: &[DVec3],
        mouth: &[usize],
        thickness: f64,
        outer_hull: Option<&Hull>,
        made: Option<(Hull, Vec<usize>)>,
    ) -> Result<(Vessel, Vec<String>), ShapeError> {
        let mut warnings = Vec::new();
        for (i, p) in points.iter().enumerate() {
            if !p.is_finite() {
                return Err(shape_error(
                    format!("vertices[{i}]"),
                    format!("{p:?} is not a finite number"),
                    "give finite coordinates in cm",
                ));
            }
            if p.abs().max_element() > 1e12 {
                return Err(shape_error(
                    format!("vertices[{i}]"),
                    format!("{p:?} is too large"),
                    "keep coordinates within ±1e12 cm",
                ));
            }
        }
        if !thickness.is_finite() || thickness < 0.0 {
            return Err(shape_error(
                "thickness",
                format!("{} is not a wall thickness", crate::input::num(thickness)),
                "give a finite thickness ≥ 0 cm (0 for a thin wall)",
            ));
        }
        if mouth.len() < 3 {
            return Err(shape_error(
                "mouth",
                format!("has {} vertices", mouth.len()),
                "list at least 3 vertex indices of the open face",
            ));
        }
        for (k, &i) in mouth.iter().enumerate() {
            if i >= points.len() {
                return Err(shape_error(
                    format!("mouth[{k}]"),
                    format!("index {i} is out of range: there are {} vertices", points.len()),
                    format!("use indices 0..={}", points.len().saturating_sub(1)),
                ));
            }
            if mouth[..k].contains(&i) {
                return Err(shape_error(
                    format!("mouth[{k}]"),
                    format!("index {i} is listed twice"),
                    "list each mouth vertex once",
                ));
            }
        }
        let (hull, source) = match made {
            Some(m) => m,
            None => hull::convex_hull(points).map_err(|p| shape_error("vertices", p.to_string(), p.fix()))?,
        };
        let extent = hull.vertices.iter().map(|v| (*v - hull.vertices[0]).length()).fold(0.0, f64::max);
        let tol = PLANAR * extent;

        // Which hull vertex each mouth point is (by position: duplicates of a hull vertex count).
        let mut mouth_hull = Vec::with_capacity(mouth.len());
        for (k, &i) in mouth.iter().enumerate() {
            match hull.vertices.iter().position(|v| *v == points[i]) {
                Some(h) if !mouth_hull.contains(&(h as u32)) => mouth_hull.push(h as u32),
                Some(_) => {
                    return Err(shape_error(
                        format!("mouth[{k}]"),
                        format!("vertex {i} repeats the position of another mouth vertex"),
                        "list each mouth corner once",
                    ));
                }
                None => {
                    return Err(shape_error(
                        format!("mouth[{k}]"),
                        format!(
                            "vertex {i} at {:?} is not a corner of the convex hull (it lies inside it, or on an edge or face)",
                            points[i]
                        ),
                        "the mouth must be a face of the hull: list only its corners",
                    ));
                }
            }
        }
        let mouth_pts: Vec<DVec3> = mouth_hull.iter().map(|&h| hull.vertices[h as usize]).collect();
        let (normal, offset) = mouth_plane(&mouth_pts, tol).map_err(|off| {
            // Blame the one vertex without which the rest is planar, if there is one.
            let planar_without = |k: usize| {
                let others: Vec<DVec3> =
                    mouth_pts.iter().enumerate().filter(|(j, _)| *j != k).map(|(_, p)| *p).collect();
                mouth_plane(&others, tol).is_ok()
            };
            let alone: Vec<usize> = (0..mouth_pts.len()).filter(|&k| planar_without(k)).collect();
            let culprit = if alone.len() == 1 { Some(alone[0]) } else { None };
            match (culprit, off) {
                (_, None) => {
                    shape_error("mouth", "the mouth's vertices are collinear", "list the corners of one flat face")
                }
                (Some(k), _) => shape_error(
                    format!("mouth[{k}]"),
                    format!("the mouth is not planar: vertex {} is off the plane of the others", mouth[k]),
                    "list the corners of one flat face",
                ),
                (None, Some(off)) => shape_error(
                    "mouth",
                    format!("the mouth is not planar: its vertices stray {off:.3e} cm from their best plane"),
                    "list the corners of one flat face",
                ),
            }
        })?;
        // The plane must support the hull (all on one side), and the mouth must be that whole face.
        let side: Vec<f64> = hull.vertices.iter().map(|v| normal.dot(*v) - offset).collect();
        let (above, below) =
            (side.iter().cloned().fold(f64::MIN, f64::max), side.iter().cloned().fold(f64::MAX, f64::min));
        let normal = if above <= tol {
            normal
        } else if below >= -tol {
            -normal
        } else {
            return Err(shape_error(
                "mouth",
                format!(
                    "the mouth's plane cuts through the hull (hull points lie {above:.3} cm on one side and {:.3} cm on the other)",
                    -below
                ),
                "the mouth must be a face on the outside of the hull",
            ));
        };
        let offset = normal.dot(mouth_pts[0]);
        for (h, v) in hull.vertices.iter().enumerate() {
            if (normal.dot(*v) - offset).abs() <= tol && !mouth_hull.contains(&(h as u32)) {
                let i = source[h];
                return Err(shape_error(
                    "mouth",
                    format!("the mouth's face also has vertex {i} at {v:?}, which the mouth list leaves out"),
                    format!("add index {i} to the mouth: it must list every corner of the face"),
                ));
            }
        }
        let mouth_hull = order_ccw(&hull.vertices, mouth_hull, normal);

        // Points that are no hull vertex (by index or by position), counted in O(n).
        let sources: std::collections::HashSet<usize> = source.iter().copied().collect();
        let corners: std::collections::HashSet<[u64; 3]> =
            hull.vertices.iter().map(|v| v.to_array().map(|c| (c + 0.0).to_bits())).collect();
        let inside = (0..points.len())
            .filter(|i| !sources.contains(i) && !corners.contains(&points[*i].to_array().map(|c| (c + 0.0).to_bits())))
            .count();
        if inside > 0 {
            warnings
                .push(format!("{inside} vertices lie inside the convex hull and are ignored (the cavity is the hull)"));
        }

        let outer = if let Some(outer) = outer_hull {
            // Every corner of the cavity inside the outer solid, or on it (parry3d-f64's
            // projection onto the closed hull: a point inside projects onto itself).
            let slack = 1e-9 * extent.max(f64::MIN_POSITIVE);
            let solid = parry::trimesh(&outer.vertices, &outer.triangles, true)
                .ok_or_else(|| shape_error("outer wall", "its hull is no closed mesh", "give a closed outer wall"))?;
            use rayon::prelude::*;
            if let Some(v) = hull.vertices.par_iter().find_first(|v| {
                let (q, inside) = parry::project(&solid, **v, true);
                !inside && (q - **v).length() > slack
            }) {
                return Err(shape_error(
                    "outer wall",
                    format!("the cavity's corner {v:?} lies outside the outer wall"),
                    "give a mesh whose outer wall encloses its inner wall",
                ));
            }
            outer.clone()
        } else if thickness > 0.0 {
            let planes: Vec<hull::Plane> = hull
                .planes()
                .into_iter()
                .map(|p| {
                    let is_mouth = p.normal.dot(normal) > 1.0 - 1e-9 && (p.offset - offset).abs() <= tol;
                    hull::Plane { offset: if is_mouth { offset } else { p.offset + thickness }, ..p }
                })
                .collect();
            hull::intersect_halfspaces(&planes, hull.centroid())
                .map_err(|p| shape_error("thickness", p.to_string(), "use a smaller thickness"))?
        } else {
            hull.clone()
        };
        let sphere = sphere::minimal_enclosing_sphere(&outer.vertices);
        let cavity = hull.relative_to(sphere.center);
        let cavity_planes = cavity.planes();
        let outer = outer.relative_to(sphere.center);
        let bounds = outer.bounds();
        let vessel = Vessel {
            name: name.to_string(),
            center: sphere.center,
            radius: sphere.radius,
            thickness,
            faces: cavity_planes.len(),
            cavity,
            bounds,
            outer,
            mouth: mouth_hull,
            mouth_normal: normal,
            cavity_planes,
            kind: Kind::Convex,
        };
        Ok((vessel, warnings))
    }

    /// A compound vessel from its parts' points (file coordinates, cm), the mouth (indices into
    /// part `mouth_part`'s points) and the validated cavity built from them
    /// ([`compound::Compound::build`], with its walls if it has them).
    pub fn from_compound(
        name: &str,
        parts: &[Vec<DVec3>],
        mouth_part: usize,
        mouth: &[usize],
        cavity: &compound::Compound,
    ) -> Result<Vessel, ShapeError> {
        let (alone, _) = Vessel::build(name, &parts[mouth_part], mouth, 0.0)?;
        let all: Vec<DVec3> = parts.iter().flatten().copied().collect();
        // The envelope of the outer solid: of the grown parts when the walls have a thickness.
        let outside: Vec<DVec3> = match &cavity.walls {
            Some(w) => w.grown.iter().flat_map(|h| h.vertices.iter().copied()).collect(),
            None => all.clone(),
        };
        let (envelope, _) = hull::convex_hull(&outside).map_err(|p| shape_error("parts", p.to_string(), p.fix()))?;
        let sphere = sphere::minimal_enclosing_sphere(&all);
        let c = sphere.center;
        let mouth_cavity = alone.cavity.relative_to(c - alone.center);
        let outer = envelope.relative_to(c);
        let bounds = outer.bounds();
        Ok(Vessel {
            name: name.to_string(),
            center: c,
            radius: sphere.radius,
            thickness: cavity.walls.as_ref().map_or(0.0, |w| w.thickness),
            faces: cavity.planes.iter().map(Vec::len).sum(),
            cavity_planes: mouth_cavity.planes(),
            cavity: mouth_cavity,
            outer,
            mouth: alone.mouth,
            mouth_normal: alone.mouth_normal,
            bounds,
            kind: Kind::Compound(Arc::new(cavity.relative_to(c))),
        })
    }

    /// Vm at orientation `q`: the most it holds filled from its lowest point (a compound
    /// vessel's bodies, [`compound::Compound::max_volume`]), cc.
    pub fn max_volume_at(&self, q: DQuat) -> f64 {
        match &self.kind {
            Kind::Compound(c) => c.max_volume(tilt::up_in_vessel(q)),
            Kind::Convex => self.oriented(q).max_volume(),
        }
    }

    /// A compound vessel's parts and portals (`None`: a convex vessel).
    pub fn compound(&self) -> Option<&compound::Compound> {
        match &self.kind {
            Kind::Convex => None,
            Kind::Compound(c) => Some(c),
        }
    }

    /// The cavity's convex parts (vessel frame): a compound vessel's, or a convex vessel's one
    /// hull.
    pub fn parts(&self) -> &[Hull] {
        match &self.kind {
            Kind::Convex => std::slice::from_ref(&self.cavity),
            Kind::Compound(c) => &c.parts,
        }
    }

    /// Whether the cavity is compound (its liquid is held as bodies).
    pub fn is_compound(&self) -> bool {
        matches!(self.kind, Kind::Compound(_))
    }

    /// The cavity's whole volume, cc (a compound vessel's: every part's).
    pub fn capacity(&self) -> f64 {
        match &self.kind {
            Kind::Convex => self.cavity.volume,
            Kind::Compound(c) => c.volume,
        }
    }

    /// Whether a vessel-frame point is inside the cavity (within `slack` cm of its faces).
    pub fn cavity_contains(&self, local: DVec3, slack: f64) -> bool {
        match &self.kind {
            Kind::Compound(c) => c.contains(local, slack),
            Kind::Convex => self.cavity_planes.iter().all(|p| p.normal.dot(local) <= p.offset + slack),
        }
    }

    /// Offset of the mouth plane: `mouth_normal·x` for points on it (vessel frame, cm).
    pub fn mouth_offset(&self) -> f64 {
        self.mouth_normal.dot(self.cavity.vertices[self.mouth[0] as usize])
    }

    /// Whether a vessel-frame point on the mouth plane lies within the mouth polygon.
    pub fn mouth_contains(&self, local: DVec3) -> bool {
        let m = &self.mouth;
        (0..m.len()).all(|k| {
            let a = self.cavity.vertices[m[k] as usize];
            let b = self.cavity.vertices[m[(k + 1) % m.len()] as usize];
            (b - a).cross(local - a).dot(self.mouth_normal) >= 0.0
        })
    }

    /// Mouth polygon vertices in the vessel frame (relative to C), counter-clockwise from outside, cm.
    pub fn mouth_points(&self) -> Vec<DVec3> {
        self.mouth.iter().map(|&i| self.cavity.vertices[i as usize]).collect()
    }

    /// F = f(θ, φ, ψ): the overflow point relative to C on world-aligned axes, cm (Eq. 1).
    pub fn overflow_point(&self, tilt: Tilt, psi: f64) -> DVec3 {
        tilt::rotation(tilt, psi) * self.at(tilt).overflow_local()
    }

    /// The vessel at an orientation `q` (vessel frame → world-aligned axes).
    pub fn oriented(&self, q: DQuat) -> VesselAt<'_> {
        self.at_up(tilt::up_in_vessel(q))
    }

    /// A copy scaled by `lambda` about C (lengths × λ, volumes × λ³).
    pub fn scaled(&self, lambda: f64) -> Vessel {
        let scale = |h: &Hull| h.scaled(lambda);
        Vessel {
            cavity_planes: self
                .cavity_planes
                .iter()
                .map(|p| hull::Plane { normal: p.normal, offset: p.offset * lambda })
                .collect(),
            center: self.center * lambda,
            radius: self.radius * lambda,
            bounds: self.bounds.map(|b| b * lambda),
            thickness: self.thickness * lambda,
            cavity: scale(&self.cavity),
            outer: scale(&self.outer),
            kind: match &self.kind {
                Kind::Convex => Kind::Convex,
                Kind::Compound(c) => Kind::Compound(Arc::new(c.scaled(lambda))),
            },
            ..self.clone()
        }
    }
}

/// Plane through the mouth points (unit normal, offset), or the largest distance off a trial plane
/// (`None` when the points are collinear).
fn mouth_plane(pts: &[DVec3], tol: f64) -> Result<(DVec3, f64), Option<f64>> {
    let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let far = |f: &dyn Fn(DVec3) -> f64| pts.iter().copied().max_by(|a, b| f(*a).total_cmp(&f(*b))).unwrap();
    let a = far(&|p| (p - c).length());
    let b = far(&|p| (p - c).cross(a - c).length());
    let n = (a - c).cross(b - c);
    if n.length() <= tol * tol {
        return Err(None);
    }
    let n = n.normalize();
    let off = pts.iter().map(|p| (*p - c).dot(n).abs()).fold(0.0, f64::max);
    if off > tol { Err(Some(off)) } else { Ok((n, n.dot(c))) }
}

/// Order polygon vertices counter-clockwise around `normal` (seen from the side it points to).
fn order_ccw(vertices: &[DVec3], mut idx: Vec<u32>, normal: DVec3) -> Vec<u32> {
    let c = idx.iter().map(|&i| vertices[i as usize]).sum::<DVec3>() / idx.len() as f64;
    let u = (vertices[idx[0] as usize] - c).normalize();
    let w = normal.cross(u);
    let angle = |i: u32| {
        let d = vertices[i as usize] - c;
        let a = d.dot(w).atan2(d.dot(u));
        if a < -1e-12 { a + std::f64::consts::TAU } else { a.max(0.0) }
    };
    idx.sort_by(|a, b| angle(*a).total_cmp(&angle(*b)));
    idx
}
