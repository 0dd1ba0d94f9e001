//! The free surface of a vessel's liquid as it is drawn: the cavity's section at the level, with
//! the outer sections of the vessels dipped into it cut out, triangulated (vessel frame, cm).

mod body;

use glam::DVec3;

pub use crate::vessel::polygon::{clip_convex, fan, triangulate};
pub use body::{Body, Cut, cut, liquid};

use crate::simulation::World;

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
    let st = &world.vessels[j];
    if !st.has_surface() {
        return None;
    }
    let at = world.view(j).exact();
    let level = st.surface_level();
    let outline = at.section(level);
    if outline.len() < 3 {
        return None;
    }
    let up = at.up();
    let holes = holes_in(world, j, level, &outline);
    let (positions, triangles) = triangulate(&outline, &holes, up);
    Some(Surface { outline, holes, positions, triangles })
}

/// The outer sections of the vessels dipped into vessel `j` at its surface (level `height`
/// relative to its C, along its surface normal), in its frame, each clipped to `outline` (a
/// convex section of its cavity at that level); those that miss it are left out. A dipped
/// compound vessel gives one section per outer solid (its parts, or its parts grown by its
/// walls): convex pieces that touch where the parts meet, whose union is its section.
pub fn holes_in(world: &World, j: usize, height: f64, outline: &[DVec3]) -> Vec<Vec<DVec3>> {
    let st = &world.vessels[j];
    let up = world.view(j).up();
    // The surface plane (world): its normal and a point on it.
    let normal = DVec3::from(st.normal);
    let on = st.pose.center + normal * height;
    let mut holes: Vec<Vec<DVec3>> = Vec::new();
    for (k, other) in world.dipped_into(j) {
        let (vessel, view) = (&world.session.vessels[k].vessel, world.view(k));
        // The plane in vessel k's frame: along `up_k`, at `level` above its C.
        let up_k = other.pose.rotation.inverse() * normal;
        let level = normal.dot(on - other.pose.center);
        let sections: Vec<Vec<DVec3>> = match vessel.compound() {
            Some(c) => c
                .outer_solids()
                .into_iter()
                .filter(|(_, negative)| !negative)
                .map(|(h, _)| crate::vessel::functions::hull_section(h, up_k, level))
                .collect(),
            None if view.up() == up_k => vec![view.exact().outer_section(level)],
            None => vec![crate::vessel::functions::hull_section(&vessel.outer, up_k, level)],
        };
        for section in sections {
            let hole: Vec<DVec3> = section.into_iter().map(|p| st.pose.to_local(other.pose.to_world(p))).collect();
            let hole = clip_convex(&hole, outline, up);
            if hole.len() >= 3 {
                holes.push(hole);
            }
        }
    }
    holes
}
