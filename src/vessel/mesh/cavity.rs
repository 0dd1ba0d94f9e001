//! The cavity a repaired mesh bounds: an open surface with one loop, a closed solid opened by a
//! cut, a walled vessel (the inner wall bounds the cavity, the outer wall is what it displaces),
//! or several solids that together enclose it ([`super::solids`]). See `README.md` here.

use glam::DVec3;
use serde::Serialize;

use super::cut::{self, boundary_loops, inside_xz, vector_area};
use super::repair::{self, Edges, Repair};
use super::{Mesh, MeshSpec};
use crate::input::InputError;
use crate::vessel::hull::convex_hull;

/// Relative tolerance (of the cavity's volume) for a surface to count as convex: its capped
/// volume equals its hull's.
pub const CONVEX: f64 = 1e-9;

/// The cavity's shape, in decant's coordinates (cm, y up).
#[derive(Clone, Debug)]
pub enum Shape {
    /// A convex cavity: its points and the mouth (indices into them, the hull's corners on it).
    Convex {
        /// The cavity surface's points.
        points: Vec<DVec3>,
        /// The mouth's corners, as indices into `points`.
        mouth: Vec<usize>,
        /// Their convex hull and each hull vertex's point, when made already.
        hull: Option<std::sync::Arc<(crate::vessel::Hull, Vec<usize>)>>,
    },
    /// A compound cavity: convex parts and the mouth, a face of part `mouth_part`.
    Compound {
        /// Each part's points.
        parts: Vec<Vec<DVec3>>,
        /// The part the mouth is a face of.
        mouth_part: usize,
        /// The mouth's corners, as indices into that part's points.
        mouth: Vec<usize>,
        /// How the parts were found: `slabs` (between vertex heights), `cut` (the cavity cut by
        /// its faces' planes), `cells` (the space several solids enclose).
        how: String,
    },
}

/// One connected piece of the mesh and what it is to the vessel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Piece {
    /// The objects it comes from.
    pub objects: Vec<String>,
    /// Its triangles (after the cut).
    pub triangles: usize,
    /// `cavity` (bounds the cavity), `outer wall` (what it displaces), `solid` (one of several
    /// enclosing it), or `outside` (bounds no cavity, e.g. a handle).
    pub role: String,
}

/// A piece that bounds no cavity (a handle), closed at its open ends, as parry's convex
/// decomposition gives it: approximate, its error stated where it is counted.
#[derive(Clone, Debug)]
pub struct Handle {
    /// Its convex parts (they overlap one another and the outer wall's hull).
    pub parts: Vec<crate::vessel::Hull>,
    /// The volume the closed piece encloses, cc.
    pub volume: f64,
    /// Its triangles, closed.
    pub triangles: usize,
}

/// Voxels along a handle's longest side in its decomposition, and the most parts it gives.
const HANDLE_VOXELS: u32 = 64;
const HANDLE_PARTS: u32 = 12;

/// What a mesh gives: the cavity, the outer wall if the mesh has one, and the report.
#[derive(Clone, Debug)]
pub struct MeshCavity {
    /// The cavity.
    pub shape: Shape,
    /// The outer solid (v⁺): the convex hull of the outer wall, or of the solids enclosing the
    /// cavity, when the mesh has walls.
    pub outer: Option<crate::vessel::Hull>,
    /// The pieces beside the outer wall that bound no cavity (a handle), as convex parts that
    /// count for v⁺ with the outer wall's hull.
    pub handles: Vec<Handle>,
    /// The least and largest wall thickness measured between the inner and the outer wall, cm.
    pub wall: Option<[f64; 2]>,
    /// Repairs made, in order.
    pub repairs: Vec<Repair>,
    /// The connected pieces and their roles.
    pub pieces: Vec<Piece>,
    /// The cavity's volume as the mesh encloses it (the capped surface, or the cells), cc.
    pub mesh_volume: f64,
    /// Warnings (an outer wall that is not convex, a cavity taken as its hull).
    pub warnings: Vec<String>,
    /// The mesh as read (decant's coordinates), for drawing.
    pub read: Mesh,
    /// The mouth polygon (decant's coordinates).
    pub mouth: Vec<DVec3>,
}

/// Read, repair, cut and classify the mesh a spec names. A mesh under [`SMALL_CM`] across read in
/// centimetres is most likely in metres: its error's fix says so, and so does a warning when it
/// loads.
pub fn from_spec(spec: &MeshSpec) -> Result<MeshCavity, InputError> {
    let read = super::read_mesh(spec)?;
    let hint = scale_hint(spec, &read);
    match classify(spec, read) {
        Ok(mut c) => {
            c.warnings.extend(hint);
            Ok(c)
        }
        Err(mut e) => {
            if let Some(h) = hint {
                e.fix = format!("{}; {h}", e.fix);
            }
            Err(e)
        }
    }
}

/// A mesh read in centimetres smaller than this across (cm) is most likely in metres (a 10 cm
/// mug in metres is 0.1 cm across read as centimetres).
pub const SMALL_CM: f64 = 1.0;

/// What to say of a mesh's scale: read in centimetres (the default) and under [`SMALL_CM`]
/// across, that a file in metres needs `"units": "m"` (and a z-up one `"up": "z"`).
fn scale_hint(spec: &MeshSpec, read: &Mesh) -> Option<String> {
    let across = read.diagonal();
    (spec.frame.units == super::Units::Cm && across < SMALL_CM && across > 0.0).then(|| {
        let up = if spec.frame.up == super::Up::Y { " (and, z up, \"up\": \"z\")" } else { "" };
        format!(
            "the mesh is {across:.3} cm across read in centimetres: if the file is in metres, give \"units\": \"m\"{up} in a vessel file that names the mesh"
        )
    })
}

/// [`from_spec`] on the mesh as read.
fn classify(spec: &MeshSpec, read: Mesh) -> Result<MeshCavity, InputError> {
    let file = spec.mesh.as_path();
    let mut mesh = read.clone();
    let mut repairs = repair::repair(&mut mesh, &spec.frame, file)?;
    let tol = repair::WELD * mesh.diagonal();
    let [lo, hi] = mesh.bounds();
    let level = cut_at(spec, &mut mesh, &mut repairs, tol)?;
    let edges = Edges::of(&mesh.triangles);
    let (piece_of, n_pieces) = cut::pieces(&mesh.triangles, &edges);
    let (loops, pinches) = boundary_loops(&mesh.triangles, &edges, &piece_of);
    let loop_points = |l: &[u32]| l.iter().map(|&i| mesh.positions[i as usize]).collect::<Vec<DVec3>>();
    let piece_info = |role: &[&str]| -> Vec<Piece> {
        (0..n_pieces)
            .map(|p| {
                let tris: Vec<usize> = (0..mesh.triangles.len()).filter(|&t| piece_of[t] as usize == p).collect();
                let mut objects: Vec<String> =
                    tris.iter().map(|&t| mesh.objects[mesh.object_of[t] as usize].clone()).collect();
                objects.sort();
                objects.dedup();
                Piece { objects, triangles: tris.len(), role: role[p].to_string() }
            })
            .collect()
    };
    let mut warnings = Vec::new();

    // The loops that make mouths: on the cut plane, or (no cut) the largest open loop.
    let t = Topology { mesh: &mesh, edges: &edges, piece_of: &piece_of, loops: &loops };
    let (cavity_piece, mouth_loop, outer_piece, solids) = mouth_loops(spec, &t, level, [lo, hi])?;
    if let (None, Some(y)) = (cavity_piece, level) {
        // Several solids: each piece capped at the cut, or closed below it.
        let SideBySide { role, shape, outer, mesh_volume, mouth } =
            side_by_side(spec, &t, n_pieces, &solids, y, tol, &mut warnings)?;
        return Ok(MeshCavity {
            shape,
            outer: Some(outer),
            handles: Vec::new(),
            wall: None,
            repairs,
            pieces: piece_info(&role),
            mesh_volume,
            warnings,
            read,
            mouth,
        });
    }

    let cavity_piece = cavity_piece.expect("a cavity piece") as usize;
    let mouth_loop = mouth_loop.expect("a mouth loop");
    let mut role = vec!["outside"; n_pieces];
    role[cavity_piece] = "cavity";
    if let Some(op) = outer_piece {
        role[op as usize] = "outer wall";
    }

    // The cavity surface: its triangles, with holes and slits closed.
    let mut surface = piece_mesh(&mesh, &piece_of, cavity_piece);
    // How much the cavity's volume depends on how its non-planar polygons are cut into
    // triangles: the tolerance of every "exact" below.
    // Triangles given as such count the warp of the quads they pair into along the mouth's axis.
    let mouth_pts = loop_points(&loops[mouth_loop].0);
    let mouth_vector = vector_area(&mouth_pts);
    let quads = super::quad_warp(&mesh, &edges, mouth_vector.normalize_or_zero(), tol);
    let warp_of = |t: usize| mesh.warp[t] + quads[t];
    let warped: Vec<usize> =
        (0..mesh.triangles.len()).filter(|&t| piece_of[t] as usize == cavity_piece && warp_of(t) > 0.0).collect();
    let ambiguity: f64 = warped.iter().map(|&t| warp_of(t)).sum();
    let paired = warped.iter().filter(|&&t| quads[t] > 0.0).count();
    let mouth_area = mouth_vector.length();
    let mouth_idx = loops[mouth_loop].0.clone();
    if pinches > 0 {
        repairs.push(Repair::new(
            "figure_eight",
            pinches,
            format!(
                "{pinches} open boundaries met themselves at a vertex (a figure eight): split there into simple loops"
            ),
            0.0,
        ));
    }
    close_holes(spec, &t, cavity_piece, mouth_loop, mouth_area, &mut surface, &mut repairs)?;
    let Surface { points, faces, mouth_idx, corners, straight, kept, hull_points, volume } =
        cavity_surface(surface, mouth_idx, tol);
    // Walls that pass through each other bound no cavity.
    if let Some(at) = self_crossing(&points, &faces, tol) {
        return Err(InputError::new(
            Some(file),
            "mesh",
            format!("the cavity's wall passes through itself near {}", spec.frame.show(at)),
            "repair the mesh so that its walls do not cross (or pick the vessel's own part with `object`)",
        ));
    }
    // The cavity's hull, and the outer wall's beside it (on the other core).
    let outer_points = outer_piece.map(|op| piece_points(&mesh, &piece_of, op as usize));
    let (cavity_hull, outer_hull) =
        rayon::join(|| convex_hull(&hull_points), || outer_points.as_ref().map(|p| convex_hull(p)));
    let (h, source) =
        cavity_hull.map_err(|e| InputError::new(Some(file), "mesh", format!("the cavity's surface: {e}"), e.fix()))?;
    if ambiguity > CONVEX * volume {
        repairs.push(Repair::new(
            "warped",
            warped.len(),
            format!(
                "the cavity's polygons are not all planar{}: how they are cut into triangles changes its volume by at most {ambiguity:.3e} cc ({:.1e} of it); decant's cavity is exact to that",
                if paired > 0 {
                    format!(" ({paired} of its triangles pair into quads cut along a diagonal, two corners at each of two heights)")
                } else {
                    String::new()
                },
                ambiguity / volume
            ),
            ambiguity,
        ));
    }
    let slack = if ambiguity > CONVEX * volume { ambiguity } else { 0.0 };
    if !straight.is_empty() {
        repairs.push(Repair::new(
            "rim",
            straight.len(),
            format!(
                "{} rim points on straight runs of the mouth (no corner of it) left out of the mouth polygon",
                straight.len()
            ),
            0.0,
        ));
    }
    let shape = cavity_shape(
        &points,
        &faces,
        &mouth_idx,
        &corners,
        &kept,
        &hull_points,
        (&h, &source),
        volume,
        slack,
        tol,
        &mut warnings,
    );

    // The outer wall: its hull is the outer solid (v⁺); the wall thickness measured from the
    // inner wall's points to it.
    let (outer, wall) = match outer_piece.zip(outer_hull) {
        Some((op, oh)) => {
            let oh = oh.map_err(|e| InputError::new(Some(file), "mesh", format!("the outer wall: {e}"), e.fix()))?.0;
            outer_wall(&t, op as usize, oh, &points, &quads, &mut warnings)
        }
        None => (None, None),
    };
    // Pieces that bound no cavity (a handle) beside an outer wall: each closed at its open ends
    // and cut into convex parts by parry's decomposition, which count for v⁺ with the wall's hull.
    let handles = if outer.is_some() { handles_of(spec, &t, &role, &mut warnings) } else { Vec::new() };
    Ok(MeshCavity {
        shape,
        outer,
        handles,
        wall,
        repairs,
        pieces: piece_info(&role),
        mesh_volume: volume,
        warnings,
        read,
        mouth: mouth_pts,
    })
}

/// The mesh, its edges, its connected pieces and their open boundary loops, as the steps of
/// [`from_spec`] read them.
struct Topology<'m> {
    mesh: &'m Mesh,
    edges: &'m Edges,
    piece_of: &'m [u32],
    loops: &'m [(Vec<u32>, u32)],
}

impl Topology<'_> {
    fn loop_points(&self, l: &[u32]) -> Vec<DVec3> {
        l.iter().map(|&i| self.mesh.positions[i as usize]).collect()
    }
}

/// The cavity's surface, oriented and renumbered, with its mouth's corners.
struct Surface {
    /// The surface's own points.
    points: Vec<DVec3>,
    /// Its triangles, into `points`.
    faces: Vec<Vec<usize>>,
    /// The mouth loop, into `points`.
    mouth_idx: Vec<usize>,
    /// The mouth's corners (of its convex hull in its plane).
    corners: Vec<usize>,
    /// Rim points on straight runs: no corner, left out of the hull and the mouth.
    straight: Vec<usize>,
    /// The points kept for the hull (all but `straight`), ascending.
    kept: Vec<usize>,
    /// Those points.
    hull_points: Vec<DVec3>,
    /// The volume the surface encloses capped by its mouth, cc.
    volume: f64,
}

/// The surface turned to enclose positive volume capped by its mouth (a walled solid's inner
/// wall faces into the cavity), only its own points kept, and its mouth's corners found.
fn cavity_surface(mut surface: Mesh, mut mouth_idx: Vec<u32>, tol: f64) -> Surface {
    surface.object_of = vec![0; surface.triangles.len()];
    // Orient the surface so that, capped by its mouth, it encloses positive volume (a walled
    // solid's inner wall faces into the cavity: turned).
    let mut volume = capped(&surface, &mouth_idx);
    if volume < 0.0 {
        for t in &mut surface.triangles {
            t.swap(1, 2);
        }
        mouth_idx.reverse();
        volume = -volume;
    }
    // Only the surface's own points, renumbered (the mouth with them).
    let used = used_points(&surface);
    let mut new_index = vec![u32::MAX; surface.positions.len()];
    for (n, &i) in used.iter().enumerate() {
        new_index[i] = n as u32;
    }
    let points: Vec<DVec3> = used.iter().map(|&i| surface.positions[i]).collect();
    let faces: Vec<Vec<usize>> =
        surface.triangles.iter().map(|t| t.iter().map(|&i| new_index[i as usize] as usize).collect()).collect();
    let mouth_idx: Vec<usize> = mouth_idx.iter().map(|&i| new_index[i as usize] as usize).collect();
    // The mouth's corners: the rim points that are corners of its convex hull in its plane.
    // Points on straight runs (within the weld tolerance of the hull's edges) or dented in by
    // less than the warp of the faces they come from are no corner of it: left out of the hull
    // and the mouth.
    let mut distinct: Vec<usize> = Vec::new();
    for &i in &mouth_idx {
        if !distinct.iter().any(|&j| points[j] == points[i]) {
            distinct.push(i);
        }
    }
    let plane_normal = vector_area(&distinct.iter().map(|&i| points[i]).collect::<Vec<_>>()).normalize_or_zero();
    let corners = hull_corners(&points, &distinct, plane_normal, tol);
    let straight: Vec<usize> = distinct.iter().copied().filter(|i| !corners.contains(i)).collect();
    let kept: Vec<usize> = (0..points.len()).filter(|i| !straight.contains(i)).collect();
    let hull_points: Vec<DVec3> = kept.iter().map(|&i| points[i]).collect();
    Surface { points, faces, mouth_idx, corners, straight, kept, hull_points, volume }
}

/// The hint of an error that asks for a cut: the mesh's range along its up axis.
fn range_hint(spec: &MeshSpec, [lo, hi]: [DVec3; 2]) -> String {
    let frame = spec.frame;
    format!(
        "open it with `\"mouth\": {{\"cut\": H}}`, H a height along {} from {} to {} {}",
        frame.up_name(),
        super::short(frame.height_to_file(lo.y)),
        super::short(frame.height_to_file(hi.y)),
        frame.units.symbol()
    )
}

/// `mouth.cut`: the mesh cut at that height (everything above removed, a repair says so); the
/// cut's height in decant's coordinates, or `None` without one.
fn cut_at(spec: &MeshSpec, mesh: &mut Mesh, repairs: &mut Vec<Repair>, tol: f64) -> Result<Option<f64>, InputError> {
    let (file, frame) = (spec.mesh.as_path(), spec.frame);
    let [lo, hi] = mesh.bounds();
    Ok(match spec.mouth.cut {
        Some(h) => {
            let y = frame.height_to_decant(h);
            if y >= hi.y - tol || y <= lo.y + tol {
                return Err(InputError::new(
                    Some(file),
                    "mouth.cut",
                    format!(
                        "{} {} is {} the mesh, which spans {} from {} to {} {}",
                        super::short(h),
                        frame.units.symbol(),
                        if y >= hi.y - tol { "above" } else { "below" },
                        frame.up_name(),
                        super::short(frame.height_to_file(lo.y)),
                        super::short(frame.height_to_file(hi.y)),
                        frame.units.symbol()
                    ),
                    "give a cut height between the two, in the file's units along its up axis",
                ));
            }
            let clipped = cut::cut(mesh, y, tol);
            repairs.push(Repair::new(
                "cut",
                clipped,
                format!(
                    "cut at {} = {} {}: {clipped} triangles clipped, everything above removed",
                    frame.up_name(),
                    super::short(h),
                    frame.units.symbol()
                ),
                0.0,
            ));
            Some(y)
        }
        None => None,
    })
}

/// The loops that make the mouth: on the cut plane (an inner wall's inside an outer wall's, one
/// loop, or several solids side by side), or without a cut the largest open loop. Returns the
/// cavity's piece, its mouth loop, the outer wall's piece, and the loops of solids side by side.
#[allow(clippy::type_complexity)]
fn mouth_loops(
    spec: &MeshSpec,
    t: &Topology,
    level: Option<f64>,
    bounds: [DVec3; 2],
) -> Result<(Option<u32>, Option<usize>, Option<u32>, Vec<usize>), InputError> {
    let (file, frame) = (spec.mesh.as_path(), spec.frame);
    let (mesh, piece_of, loops) = (t.mesh, t.piece_of, t.loops);
    let loop_points = |l: &[u32]| t.loop_points(l);
    let range_hint = || range_hint(spec, bounds);
    Ok(match level {
        Some(y) => {
            let on: Vec<usize> =
                (0..loops.len()).filter(|&k| loops[k].0.iter().all(|&i| mesh.positions[i as usize].y == y)).collect();
            if on.is_empty() {
                return Err(InputError::new(
                    Some(file),
                    "mouth.cut",
                    format!(
                        "the cut at {} {} crosses no surface of the mesh",
                        super::short(frame.height_to_file(y)),
                        frame.units.symbol()
                    ),
                    range_hint(),
                ));
            }
            // Nesting on the plane: how many other loops enclose each one (every point of it
            // inside the other's polygon: loops of solids that overlap side by side do not nest).
            let within = |k: usize, j: usize| {
                let outer = loop_points(&loops[j].0);
                loops[k].0.iter().all(|&i| inside_xz(&outer, mesh.positions[i as usize]))
            };
            let depth: Vec<usize> =
                on.iter().map(|&k| on.iter().filter(|&&j| j != k && within(k, j)).count()).collect();
            let inner: Vec<usize> = (0..on.len()).filter(|&i| depth[i] == 1).collect();
            let deeper = depth.iter().any(|&d| d > 1);
            if deeper || inner.len() > 1 {
                return Err(InputError::new(
                    Some(file),
                    "mouth.cut",
                    format!(
                        "the cut opens {} cavities inside walls (decant takes one mouth per vessel)",
                        inner.len().max(2)
                    ),
                    "pick one vessel with `object`, or cut where the mesh has one opening",
                ));
            }
            if let [i] = inner[..] {
                let k = on[i];
                let p = mesh.positions[loops[k].0[0] as usize];
                let around =
                    on.iter().copied().find(|&j| j != k && within(k, j)).expect("a loop at depth 1 is inside another");
                let (cp, op) = (piece_of[loops[k].1 as usize], piece_of[loops[around].1 as usize]);
                if cp == op {
                    return Err(InputError::new(
                        Some(file),
                        "mouth.cut",
                        format!(
                            "the inner and the outer wall at the cut near {} are one surface: the wall is open below (no floor), so nothing is held",
                            frame.show(p)
                        ),
                        "cut a mesh whose inner wall closes below the mouth",
                    ));
                }
                (Some(cp), Some(k), Some(op), Vec::new())
            } else if on.len() == 1 {
                (Some(piece_of[loops[on[0]].1 as usize]), Some(on[0]), None, Vec::new())
            } else {
                // Several solids side by side at the cut: they enclose the cavity together.
                (None, None, None, on)
            }
        }
        None => {
            if loops.is_empty() {
                return Err(InputError::new(
                    Some(file),
                    "mesh",
                    "the mesh is closed: it has no open edge loop for a mouth",
                    range_hint(),
                ));
            }
            let k = (0..loops.len())
                .max_by(|&a, &b| {
                    vector_area(&loop_points(&loops[a].0))
                        .length()
                        .total_cmp(&vector_area(&loop_points(&loops[b].0)).length())
                })
                .expect("there are loops");
            (Some(piece_of[loops[k].1 as usize]), Some(k), None, Vec::new())
        }
    })
}

/// What solids side by side enclose: each piece's role, the cavity's shape, the solids' hull (the
/// outer solid), the volume they enclose and the mouth.
struct SideBySide {
    role: Vec<&'static str>,
    shape: Shape,
    outer: crate::vessel::Hull,
    mesh_volume: f64,
    mouth: Vec<DVec3>,
}

/// Several solids side by side at the cut `y` (the loops `solids`), which enclose the cavity
/// together: each closed, the space they enclose, their hull the outer solid.
fn side_by_side(
    spec: &MeshSpec,
    t: &Topology,
    n_pieces: usize,
    solids: &[usize],
    y: f64,
    tol: f64,
    warnings: &mut Vec<String>,
) -> Result<SideBySide, InputError> {
    let file = spec.mesh.as_path();
    let (mesh, edges, piece_of, loops) = (t.mesh, t.edges, t.piece_of, t.loops);
    let mut role = vec!["outside"; n_pieces];
    let mut chosen: Vec<usize> = solids.iter().map(|&k| piece_of[loops[k].1 as usize] as usize).collect();
    for (p, r) in role.iter_mut().enumerate() {
        let tris = (0..mesh.triangles.len()).filter(|&t| piece_of[t] as usize == p);
        let closed = tris.clone().all(|t| {
            let tri = mesh.triangles[t];
            (0..3).all(|k| edges.valence(tri[k], tri[(k + 1) % 3]) == 2)
        });
        if closed && !chosen.contains(&p) {
            chosen.push(p);
        }
        if chosen.contains(&p) {
            *r = "solid";
        }
    }
    chosen.sort_unstable();
    // Each solid closed: its triangles and the caps of its loops on the cut.
    let closed_solids: Vec<Mesh> = chosen.iter().map(|&p| closed_piece(mesh, piece_of, p, loops)).collect();
    let enclosed = super::solids::enclosed(&closed_solids, y, tol).map_err(|e| {
        InputError::new(
            Some(file),
            "mouth.cut",
            e,
            "cut below the lowest rim of the solids, where they close the cavity all round",
        )
    })?;
    let (shape, mesh_volume, mouth) = (enclosed.shape, enclosed.volume, enclosed.mouth);
    if enclosed.hull_error > 0.0 {
        warnings.push(format!(
            "the space the solids enclose is not convex and its convex parts do not share one mouth: decant takes its hull, which holds {:.6} cc more than the {:.6} cc they enclose ({:.3e} of it)",
            enclosed.hull_error,
            mesh_volume,
            enclosed.hull_error / mesh_volume
        ));
    }
    let outer_points: Vec<DVec3> = closed_solids.iter().flat_map(|m| m.positions.iter().copied()).collect();
    let (outer, _) = convex_hull(&outer_points)
        .map_err(|e| InputError::new(Some(file), "mesh", format!("the solids' hull: {e}"), e.fix()))?;
    Ok(SideBySide { role, shape, outer, mesh_volume, mouth })
}

/// The cavity surface's holes and slits (its open loops but the mouth) closed by fans, each at
/// most `spec.holes` of the mouth's area; a repair says how many.
fn close_holes(
    spec: &MeshSpec,
    t: &Topology,
    cavity_piece: usize,
    mouth_loop: usize,
    mouth_area: f64,
    surface: &mut Mesh,
    repairs: &mut Vec<Repair>,
) -> Result<(), InputError> {
    let (file, frame) = (spec.mesh.as_path(), spec.frame);
    let (piece_of, loops) = (t.piece_of, t.loops);
    let loop_points = |l: &[u32]| t.loop_points(l);
    let holes: Vec<usize> = (0..loops.len())
        .filter(|&k| k != mouth_loop && piece_of[loops[k].1 as usize] as usize == cavity_piece)
        .collect();
    let mut closed = 0;
    let mut closed_area = 0.0;
    for &k in &holes {
        let pts = loop_points(&loops[k].0);
        let m = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
        let fan: f64 = (0..pts.len()).map(|j| (pts[j] - m).cross(pts[(j + 1) % pts.len()] - m).length() / 2.0).sum();
        if fan > spec.holes * mouth_area {
            let problem = format!(
                "the cavity's wall has a hole of {} edges near {} ({:.3}% of the mouth's area), too large to close",
                pts.len(),
                frame.show(m),
                100.0 * fan / mouth_area
            );
            let raise = format!("raise `holes` above {:.3} (now {})", fan / mouth_area, spec.holes);
            if spec.mouth.cut.is_some() {
                let fix = format!("close it in the mesh, cut below it with `mouth.cut`, or {raise}");
                return Err(InputError::new(Some(file), "holes", problem, fix));
            }
            // Without a cut the mouth is the largest open loop: a rounded or closed rim leaves a
            // smaller one (a handle's open end) to be taken for it.
            let mouth = loop_points(&loops[mouth_loop].0);
            let (lo, hi) = mouth.iter().fold((mouth[0], mouth[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
            let centre = (lo + hi) / 2.0;
            let area = mouth_area / (frame.units.to_cm() * frame.units.to_cm());
            let problem = format!(
                "{problem}; with no `mouth.cut` the mouth is the mesh's largest open loop, {} edges near {} ({} {}²)",
                mouth.len(),
                frame.show(centre),
                super::short(area),
                frame.units.symbol()
            );
            let fix = format!(
                "{} at the rim if that loop is not the vessel's mouth (a rounded or closed rim leaves none open), close the hole in the mesh, or {raise}",
                range_hint(spec, t.mesh.bounds())
            );
            return Err(InputError::new(Some(file), "holes", problem, fix));
        }
        let c = surface.positions.len() as u32;
        surface.positions.push(m);
        let l = &loops[k].0;
        for j in 0..l.len() {
            // The patch runs the hole's loop backwards (the loop runs the surface's open edges).
            surface.triangles.push([l[(j + 1) % l.len()], l[j], c]);
        }
        closed += 1;
        closed_area += fan;
    }
    if closed > 0 {
        repairs.push(Repair::new(
            "hole",
            closed,
            format!(
                "{closed} holes or slits in the cavity's wall closed ({:.3}% of the mouth's area in all; at most {} of it each)",
                100.0 * closed_area / mouth_area,
                spec.holes
            ),
            0.0,
        ));
    }
    Ok(())
}

/// The cavity's shape: its hull when the surface is convex (to the slack of its warped
/// polygons); else exact convex slabs, else exact convex cells merged into parts with the mouth
/// on one; else the hull, with a warning.
#[allow(clippy::too_many_arguments)]
fn cavity_shape(
    points: &[DVec3],
    faces: &[Vec<usize>],
    mouth_idx: &[usize],
    corners: &[usize],
    kept: &[usize],
    hull_points: &[DVec3],
    (h, source): (&crate::vessel::Hull, &Vec<usize>),
    volume: f64,
    slack: f64,
    tol: f64,
    warnings: &mut Vec<String>,
) -> Shape {
    if (h.volume - volume).abs() <= CONVEX * h.volume + slack {
        let mouth = corners.iter().map(|&i| kept.binary_search(&i).expect("a corner is kept")).collect();
        Shape::Convex {
            points: hull_points.to_vec(),
            mouth,
            hull: Some(std::sync::Arc::new((h.clone(), source.clone()))),
        }
    } else {
        match crate::vessel::slabs::slabs(points, faces, corners, volume, slack) {
            Ok((parts, mouth)) => {
                let last = parts.len() - 1;
                Shape::Compound { parts, mouth_part: last, mouth, how: "slabs".into() }
            }
            Err(why) => {
                // Not slabs: the cavity, closed by its mouth, cut by its own faces' planes into
                // convex cells (exact), merged into convex parts with the mouth on one of them.
                let mut closed = Mesh { positions: points.to_vec(), ..Mesh::default() };
                closed.triangles = faces.iter().map(|f| [f[0] as u32, f[1] as u32, f[2] as u32]).collect();
                let c = closed.positions.len() as u32;
                let ring: Vec<DVec3> = mouth_idx.iter().map(|&i| points[i]).collect();
                closed.positions.push(ring.iter().copied().sum::<DVec3>() / ring.len() as f64);
                for j in 0..mouth_idx.len() {
                    closed.triangles.push([mouth_idx[(j + 1) % mouth_idx.len()] as u32, mouth_idx[j] as u32, c]);
                }
                closed.object_of = vec![0; closed.triangles.len()];
                let n = -vector_area(&ring).normalize_or_zero();
                let cells = super::solids::decompose(&closed, n, n.dot(ring[0]), tol)
                    .ok()
                    .filter(|e| e.hull_error == 0.0 && (e.volume - volume).abs() <= CONVEX * volume + slack);
                match cells {
                    Some(e) => {
                        let mut shape = e.shape;
                        if let Shape::Compound { how, .. } = &mut shape {
                            *how = "cut".into();
                        }
                        shape
                    }
                    None => {
                        warnings.push(format!(
                        "the mesh is not convex: its hull holds {:.6} cc, the mesh {:.6} cc (difference {:.6} cc); decant uses the hull (it cannot be cut into exact convex slabs: {why}; nor into exact convex parts with the mouth on one of them)",
                        h.volume,
                        volume,
                        h.volume - volume
                    ));
                        let mouth = corners
                            .iter()
                            .filter(|&&i| h.vertices.contains(&points[i]))
                            .map(|&i| kept.binary_search(&i).expect("a corner is kept"))
                            .collect();
                        Shape::Convex { points: hull_points.to_vec(), mouth, hull: None }
                    }
                }
            }
        }
    }
}

/// The outer wall's hull `oh` as the outer solid, a warning when the wall is not convex (beyond
/// its warp and its triangles' `quads`), and the wall's thickness from the cavity's `points` to
/// it.
fn outer_wall(
    t: &Topology,
    op: usize,
    oh: crate::vessel::Hull,
    points: &[DVec3],
    quads: &[f64],
    warnings: &mut Vec<String>,
) -> (Option<crate::vessel::Hull>, Option<[f64; 2]>) {
    let (mesh, piece_of, loops) = (t.mesh, t.piece_of, t.loops);
    let ov = capped_volume(mesh, piece_of, op, loops).abs();

    // The outer wall's own warped polygons (and quads, [`super::quad_warp`]) leave its volume
    // that uncertain.
    let warp: f64 =
        (0..mesh.triangles.len()).filter(|&t| piece_of[t] as usize == op).map(|t| mesh.warp[t] + quads[t]).sum();
    if (oh.volume - ov).abs() > CONVEX * oh.volume + warp {
        warnings.push(format!(
            "the outer wall is not convex: v⁺ (what the vessel displaces when dipped) comes from its hull, {:.6} cc against the wall's {:.6} cc",
            oh.volume, ov
        ));
    }
    let outer_mesh = piece_mesh(mesh, piece_of, op);
    let wall = wall_thickness(&outer_mesh, points);
    (Some(oh), wall)
}

/// Each piece outside the cavity and its wall that bounds a solid (a handle), cut into convex
/// parts by parry's decomposition; a sheet bounding nothing is drawn and left out of v⁺.
fn handles_of(spec: &MeshSpec, t: &Topology, role: &[&str], warnings: &mut Vec<String>) -> Vec<Handle> {
    let frame = spec.frame;
    let (mesh, piece_of, loops) = (t.mesh, t.piece_of, t.loops);
    let mut handles = Vec::new();

    for p in (0..role.len()).filter(|&p| role[p] == "outside") {
        let closed = closed_piece(mesh, piece_of, p, loops);
        let centre = closed.positions.iter().copied().sum::<DVec3>() / closed.positions.len().max(1) as f64;
        let volume = super::signed_volume(&closed.positions, &closed.triangles, centre).abs();
        let [lo, hi] = closed.bounds();
        if volume <= CONVEX * (hi - lo).max_element().powi(3) {
            warnings.push(format!(
                "a piece of {} triangles near {} bounds no cavity and no solid (a sheet): drawn, not counted in v⁺",
                closed.triangles.len(),
                frame.show(closed.positions[0])
            ));
            continue;
        }
        let parts: Vec<crate::vessel::Hull> = crate::vessel::parry::convex_decomposition(
            &closed.positions,
            &closed.triangles,
            HANDLE_VOXELS,
            HANDLE_PARTS,
        )
        .iter()
        .filter_map(|pts| convex_hull(pts).ok().map(|(h, _)| h))
        .collect();
        if !parts.is_empty() {
            handles.push(Handle { parts, volume, triangles: closed.triangles.len() });
        }
    }
    handles
}

/// The points of `loop_` (indices into `points`) that are corners of their convex hull in the
/// plane of normal `n`, in the loop's order; points within `tol` of the hull's edges are not.
fn hull_corners(points: &[DVec3], loop_: &[usize], n: DVec3, tol: f64) -> Vec<usize> {
    if loop_.len() < 3 || n == DVec3::ZERO {
        return loop_.to_vec();
    }
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let mut idx: Vec<usize> = loop_.to_vec();
    let at = |i: usize| (points[i].dot(u), points[i].dot(w));
    idx.sort_by(|&a, &b| at(a).partial_cmp(&at(b)).expect("finite"));
    // Andrew's monotone chain; a point within tol of the chord is popped.
    let turn = |o: usize, a: usize, b: usize| {
        let ((ox, oy), (ax, ay), (bx, by)) = (at(o), at(a), at(b));
        let cross = (ax - ox) * (by - oy) - (ay - oy) * (bx - ox);
        cross / ((bx - ox).hypot(by - oy)).max(f64::MIN_POSITIVE)
    };
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let seq: Vec<usize> = if pass == 0 { idx.clone() } else { idx.iter().rev().copied().collect() };
        for i in seq {
            while hull.len() >= start + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], i) <= tol {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    loop_.iter().copied().filter(|i| hull.contains(i)).collect()
}

/// Where two triangles of a surface that share no corner cross (penetrate by more than `tol`):
/// candidates from parry3d-f64's bounding-volume tree, each pair cleared at once when one lies
/// wholly on one side of the other's plane, the rest by parry's contact query.
fn self_crossing(points: &[DVec3], faces: &[Vec<usize>], tol: f64) -> Option<DVec3> {
    use parry3d_f64::bounding_volume::Aabb;
    use parry3d_f64::shape::Triangle;
    use rayon::prelude::*;
    let tris: Vec<[u32; 3]> = faces.iter().map(|f| [f[0] as u32, f[1] as u32, f[2] as u32]).collect();
    let mesh = crate::vessel::parry::trimesh(points, &tris, false)?;
    let v = crate::vessel::parry::to_vector;
    let corners = |t: usize| tris[t].map(|i| points[i as usize]);
    let side = |a: [DVec3; 3], b: [DVec3; 3]| {
        // Whether b lies wholly on one side of a's plane (beyond tol).
        let n = (a[1] - a[0]).cross(a[2] - a[0]).normalize_or_zero();
        let d: Vec<f64> = b.iter().map(|p| n.dot(*p - a[0])).collect();
        d.iter().all(|x| *x > tol) || d.iter().all(|x| *x < -tol)
    };
    (0..tris.len()).into_par_iter().find_map_first(|i| {
        let a = corners(i);
        let lo = a[0].min(a[1]).min(a[2]) - DVec3::splat(tol);
        let hi = a[0].max(a[1]).max(a[2]) + DVec3::splat(tol);
        let aabb = Aabb::new(v(lo), v(hi));
        for j in mesh.bvh().intersect_aabb(&aabb) {
            let j = j as usize;
            if j <= i || tris[j].iter().any(|k| tris[i].contains(k)) {
                continue;
            }
            let b = corners(j);
            if side(a, b) || side(b, a) {
                continue;
            }
            let (ta, tb) = (Triangle::new(v(a[0]), v(a[1]), v(a[2])), Triangle::new(v(b[0]), v(b[1]), v(b[2])));
            let id = parry3d_f64::math::Pose::IDENTITY;
            if let Ok(Some(c)) = parry3d_f64::query::contact(&id, &ta, &id, &tb, 0.0)
                && c.dist < -tol
            {
                return Some(crate::vessel::parry::from_vector(c.point1));
            }
        }
        None
    })
}

/// The indices of the points a mesh's triangles use, sorted.
fn used_points(m: &Mesh) -> Vec<usize> {
    let mut u: Vec<usize> = m.triangles.iter().flatten().map(|&i| i as usize).collect();
    u.sort_unstable();
    u.dedup();
    u
}

/// Piece `p` of the mesh as a mesh of its own (all the positions, its triangles).
fn piece_mesh(mesh: &Mesh, piece_of: &[u32], p: usize) -> Mesh {
    let triangles: Vec<[u32; 3]> =
        (0..mesh.triangles.len()).filter(|&t| piece_of[t] as usize == p).map(|t| mesh.triangles[t]).collect();
    Mesh { positions: mesh.positions.clone(), object_of: vec![0; triangles.len()], triangles, ..Mesh::default() }
}

fn piece_points(mesh: &Mesh, piece_of: &[u32], p: usize) -> Vec<DVec3> {
    let mut u: Vec<usize> = (0..mesh.triangles.len())
        .filter(|&t| piece_of[t] as usize == p)
        .flat_map(|t| mesh.triangles[t])
        .map(|i| i as usize)
        .collect();
    u.sort_unstable();
    u.dedup();
    u.into_iter().map(|i| mesh.positions[i]).collect()
}

/// The volume a piece encloses with its open loops capped (about each loop's mean), cc.
/// Piece `p` closed: its triangles and a fan about the mean of each of its open loops, with only
/// the points it uses.
fn closed_piece(mesh: &Mesh, piece_of: &[u32], p: usize, loops: &[(Vec<u32>, u32)]) -> Mesh {
    let mut m = piece_mesh(mesh, piece_of, p);
    for (l, t) in loops {
        if piece_of[*t as usize] as usize == p {
            let pts: Vec<DVec3> = l.iter().map(|&i| mesh.positions[i as usize]).collect();
            let c = m.positions.len() as u32;
            m.positions.push(pts.iter().copied().sum::<DVec3>() / pts.len() as f64);
            for j in 0..l.len() {
                m.triangles.push([l[(j + 1) % l.len()], l[j], c]);
            }
        }
    }
    repair::drop_unused(&mut m);
    m.object_of = vec![0; m.triangles.len()];
    m
}

fn capped_volume(mesh: &Mesh, piece_of: &[u32], p: usize, loops: &[(Vec<u32>, u32)]) -> f64 {
    let piece = piece_mesh(mesh, piece_of, p);
    let mut v = super::signed_volume(&piece.positions, &piece.triangles, DVec3::ZERO);
    for (l, t) in loops {
        if piece_of[*t as usize] as usize == p {
            v += cap(&mesh.positions, l);
        }
    }
    v
}

/// The signed volume of the cap closing a loop (the fan about its mean, run backwards), about 0.
fn cap(positions: &[DVec3], l: &[u32]) -> f64 {
    let pts: Vec<DVec3> = l.iter().map(|&i| positions[i as usize]).collect();
    let m = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    (0..pts.len()).map(|k| m.dot(pts[(k + 1) % pts.len()].cross(pts[k]))).sum::<f64>() / 6.0
}

/// The volume a surface encloses with its mouth loop capped, cc (signed).
fn capped(surface: &Mesh, mouth: &[u32]) -> f64 {
    super::signed_volume(&surface.positions, &surface.triangles, DVec3::ZERO) + cap(&surface.positions, mouth)
}

/// The least and largest distance from the inner wall's points to the outer wall (parry3d-f64's
/// point projection on the outer wall's triangles), cm.
fn wall_thickness(outer: &Mesh, inner: &[DVec3]) -> Option<[f64; 2]> {
    let t = crate::vessel::parry::trimesh(&outer.positions, &outer.triangles, false)?;
    use rayon::prelude::*;
    let (lo, hi) = inner
        .par_iter()
        .map(|p| {
            let d = (crate::vessel::parry::project(&t, *p, false).0 - *p).length();
            (d, d)
        })
        .reduce(|| (f64::INFINITY, 0.0f64), |a, b| (a.0.min(b.0), a.1.max(b.1)));
    lo.is_finite().then_some([lo, hi])
}
