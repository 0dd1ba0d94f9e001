//! The free surface of a vessel's liquid as it is drawn: the cavity's section at the level, with
//! the outer sections of the vessels dipped into it cut out, triangulated (vessel frame, cm).

mod body;

use glam::DVec3;

pub use crate::vessel::polygon::{clip_convex, fan, triangulate};
pub use body::{Body, Cut, cut, liquid};

use crate::pose::Pose;
use crate::simulation::World;
use crate::vessel::Vessel;
use crate::vessel::functions::VesselAt;

/// A free surface in its vessel's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The section of the cavity at the level, counter-clockwise around up.
    pub outline: Vec<DVec3>,
    /// The dipped vessels' outer sections at the surface, clipped to the outline.
    pub holes: Vec<Vec<DVec3>>,
    /// The fill's vertices.
    pub positions: Vec<DVec3>,
    /// The fill's triangles (indices into `positions`), counter-clockwise around up.
    pub triangles: Vec<[u32; 3]>,
}

/// Vessel `j`'s free surface, or `None` when it holds nothing (or is flooded, or the section is
/// degenerate). Always from the exact geometry.
pub fn free(world: &World, j: usize) -> Option<Surface> {
    sheet(world, j)?.surface(world.view(j).exact(), |k| &world.session.vessels[k].vessel)
}

/// What vessel `j`'s free surface is cut from at one moment: its up and level, and where each
/// vessel dipped into it meets the surface plane, the vessels named by index, so that the
/// cutting ([`Sheet::surface`]) can run later, or on another thread, against the same vessels.
/// Making it takes no section.
#[derive(Clone, Debug, PartialEq)]
pub struct Sheet {
    up: DVec3,
    level: f64,
    dips: Vec<Dip>,
}

/// A vessel dipped into a surface: the plane in its own frame (`up`, `level` above its C), and
/// its pose and the container's, which place its section in the container's frame.
#[derive(Clone, Debug, PartialEq)]
struct Dip {
    vessel: usize,
    up: DVec3,
    level: f64,
    /// Its view's up is `up`: its outer section is the view's (its cavity's, with thin walls).
    along: bool,
    pose: Pose,
    container: Pose,
}

/// What vessel `j`'s free surface is cut from ([`Sheet`]), or `None` when it has none.
pub fn sheet(world: &World, j: usize) -> Option<Sheet> {
    let st = &world.vessels[j];
    if !st.has_surface() {
        return None;
    }
    let level = st.surface_level();
    Some(Sheet { up: world.view(j).up(), level, dips: dips(world, j, level) })
}

impl Sheet {
    /// Its up (the surface normal), vessel frame.
    pub fn up(&self) -> DVec3 {
        self.up
    }

    /// The surface, cut from `vessel(k)`'s hulls, `at` being the vessel's exact functions at
    /// [`Sheet::up`] (`vessel.at_up(up)`, or a view's): `None` when the section is degenerate.
    pub fn surface<'v>(&self, at: &VesselAt, vessel: impl Fn(usize) -> &'v Vessel) -> Option<Surface> {
        debug_assert_eq!(at.up(), self.up);
        let outline = at.section(self.level);
        if outline.len() < 3 {
            return None;
        }
        let holes = cut_holes(&self.dips, vessel, &outline, self.up);
        let (positions, triangles) = triangulate(&outline, &holes, self.up);
        Some(Surface { outline, holes, positions, triangles })
    }
}

/// What a compound vessel's bodies' free surfaces are cut from at one moment ([`bodies`]): its
/// up, and per body its parts, the level its surface stands at and, for the upheld body, where
/// the vessels dipped into it meet that surface, so that the cutting ([`BodySheets::surfaces`])
/// can run on another thread, as [`Sheet`]'s does. Making it takes no section.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySheets {
    up: DVec3,
    bodies: Vec<BodySheet>,
}

/// One body of [`BodySheets`].
#[derive(Clone, Debug, PartialEq)]
struct BodySheet {
    parts: Vec<usize>,
    level: f64,
    dips: Vec<Dip>,
}

/// One body's free surface, vessel frame: each of its parts' sections at the level, with the
/// dipped vessels' sections cut out of the upheld body's, filled as one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySurface {
    /// The parts' sections (each convex, counter-clockwise around up), then the holes.
    pub rings: Vec<Vec<DVec3>>,
    /// The fill's vertices.
    pub positions: Vec<DVec3>,
    /// The fill's triangles (indices into `positions`).
    pub triangles: Vec<[u32; 3]>,
}

/// What compound vessel `j`'s bodies' surfaces are cut from ([`BodySheets`]): an upheld body's
/// surface stands at the upheld level, and only it has the vessels dipped in cut out.
pub fn bodies(world: &World, j: usize) -> BodySheets {
    let st = &world.vessels[j];
    let bodies = st
        .bodies
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let upheld = st.upheld.filter(|u| u.0 == k).map(|u| u.1);
            let level = upheld.unwrap_or(b.level);
            BodySheet { parts: b.parts.clone(), level, dips: upheld.map_or_else(Vec::new, |h| dips(world, j, h)) }
        })
        .collect();
    BodySheets { up: world.view(j).up(), bodies }
}

impl BodySheets {
    /// Each body's surface, cut from `compound`'s parts and `vessel(k)`'s hulls: `None` for a
    /// body whose parts' sections are all degenerate.
    pub fn surfaces<'v>(
        &self,
        compound: &crate::vessel::compound::Compound,
        vessel: impl Fn(usize) -> &'v Vessel + Copy,
    ) -> Vec<Option<BodySurface>> {
        let up = self.up;
        self.bodies
            .iter()
            .map(|b| {
                let sections: Vec<Vec<DVec3>> = b
                    .parts
                    .iter()
                    .map(|&p| crate::vessel::functions::hull_section(&compound.parts[p], up, b.level))
                    .filter(|s| s.len() >= 3)
                    .collect();
                if sections.is_empty() {
                    return None;
                }
                let holes: Vec<Vec<Vec<DVec3>>> =
                    sections.iter().map(|ring| cut_holes(&b.dips, vessel, ring, up)).collect();
                let (mut positions, mut triangles) = (Vec::new(), Vec::new());
                for (ring, holes) in sections.iter().zip(&holes) {
                    let first = positions.len() as u32;
                    let (p, t) = triangulate(ring, holes, up);
                    positions.extend(p);
                    triangles.extend(t.iter().map(|t| t.map(|i| i + first)));
                }
                let rings = sections.into_iter().chain(holes.into_iter().flatten()).collect();
                Some(BodySurface { rings, positions, triangles })
            })
            .collect()
    }
}

/// The outer sections of the vessels dipped into vessel `j` at its surface (level `height`
/// relative to its C, along its surface normal), in its frame, each clipped to `outline` (a
/// convex section of its cavity at that level); those that miss it are left out. A dipped
/// compound vessel gives one section per outer solid (its parts, or its parts grown by its
/// walls): convex pieces that touch where the parts meet, whose union is its section.
pub fn holes_in(world: &World, j: usize, height: f64, outline: &[DVec3]) -> Vec<Vec<DVec3>> {
    let up = world.view(j).up();
    cut_holes(&dips(world, j, height), |k| &world.session.vessels[k].vessel, outline, up)
}

/// Where each vessel dipped into vessel `j` meets its surface plane (level `height` relative to
/// its C, along its surface normal).
fn dips(world: &World, j: usize, height: f64) -> Vec<Dip> {
    let st = &world.vessels[j];
    // The surface plane (world): its normal and a point on it.
    let normal = DVec3::from(st.normal);
    let on = st.pose.center + normal * height;
    world
        .dipped_into(j)
        .map(|(k, other)| {
            // The plane in vessel k's frame: along `up_k`, at `level` above its C.
            let up = other.pose.rotation.inverse() * normal;
            let level = normal.dot(on - other.pose.center);
            Dip { vessel: k, up, level, along: world.view(k).up() == up, pose: other.pose, container: st.pose }
        })
        .collect()
}

/// The dipped vessels' sections at `dips`, in the container's frame, clipped to `outline` (up
/// `up`).
fn cut_holes<'v>(dips: &[Dip], vessel: impl Fn(usize) -> &'v Vessel, outline: &[DVec3], up: DVec3) -> Vec<Vec<DVec3>> {
    let mut holes: Vec<Vec<DVec3>> = Vec::new();
    for d in dips {
        let vessel = vessel(d.vessel);
        let sections: Vec<Vec<DVec3>> = match vessel.compound() {
            Some(c) => c
                .outer_solids()
                .into_iter()
                .filter(|(_, negative)| !negative)
                .map(|(h, _)| crate::vessel::functions::hull_section(h, d.up, d.level))
                .collect(),
            None => {
                // Along its view's up, its view's outer section: the cavity's with thin walls.
                let hull = if d.along && vessel.thickness == 0.0 { &vessel.cavity } else { &vessel.outer };
                vec![crate::vessel::functions::hull_section(hull, d.up, d.level)]
            }
        };
        for section in sections {
            let hole: Vec<DVec3> = section.into_iter().map(|p| d.container.to_local(d.pose.to_world(p))).collect();
            let hole = clip_convex(&hole, outline, up);
            if hole.len() >= 3 {
                holes.push(hole);
            }
        }
    }
    holes
}
