//! The free surface of a vessel's liquid as it is drawn: the cavity's section at the level, with
//! the outer sections of the vessels dipped into it cut out, triangulated (vessel frame, cm).

mod body;
mod polygon;

use glam::DVec3;

pub use body::{Body, Cut, cut, liquid};
pub use polygon::{clip_convex, fan, triangulate};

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
    let outline = at.section(st.height);
    if outline.len() < 3 {
        return None;
    }
    let up = at.up();
    let holes = holes_in(world, j, st.height, &outline);
    let (positions, triangles) = triangulate(&outline, &holes, up);
    Some(Surface { outline, holes, positions, triangles })
}

/// The outer sections of the vessels dipped into vessel `j` at its surface (level `height`
/// relative to its C), in its frame, each clipped to `outline` (a convex section of its cavity at
/// that level); those that miss it are left out.
pub fn holes_in(world: &World, j: usize, height: f64, outline: &[DVec3]) -> Vec<Vec<DVec3>> {
    let st = &world.vessels[j];
    let up = world.view(j).up();
    let surface_y = st.pose.center.y + height;
    let mut holes: Vec<Vec<DVec3>> = Vec::new();
    for (k, other) in world.dipped_into(j) {
        let hole: Vec<DVec3> = world
            .view(k)
            .exact()
            .outer_section(surface_y - other.pose.center.y)
            .into_iter()
            .map(|p| st.pose.to_local(other.pose.to_world(p)))
            .collect();
        let hole = clip_convex(&hole, outline, up);
        if hole.len() >= 3 {
            holes.push(hole);
        }
    }
    holes
}
