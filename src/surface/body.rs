//! The held liquid as a solid: the cavity cut by the free surface, less what the vessels dipped
//! into it displace (vessel frame, cm). See `README.md` in this folder.

use glam::{DQuat, DVec3};

use crate::simulation::World;
use crate::tables::View;
use crate::vessel::hull::Hull;

pub use crate::vessel::clip::Body;

/// The solids a vessel displaces when dipped, each with whether it is taken back (counted
/// negatively): its outer hull, its cavity when its walls are thin, or a compound vessel's outer
/// solids ([`crate::vessel::compound::Compound::outer_solids`]).
fn displacing(vessel: &crate::Vessel) -> Vec<(&Hull, bool)> {
    match vessel.parts.as_deref() {
        Some(c) => c.outer_solids(),
        None if vessel.thickness == 0.0 => vec![(&vessel.cavity, false)],
        None => vec![(&vessel.outer, false)],
    }
}

/// Vessel `j`'s liquid as solids in its frame: one per body (a convex vessel has one), empty when
/// it holds nothing. Each is the cavity (or the body's parts) below its level, with the vessels
/// dipped into it taken away below the surface (their displacement v⁺, clamped at their own
/// overflow point as the uphold solve takes it), so its volume is the liquid held: to the level
/// solve's tolerance in an exact run; in a table run, off by the table's error at that level.
/// Above Vm by less than a particle (what waits to spill as whole particles), it is the cavity up
/// to F: Vm.
pub fn liquid(world: &World, j: usize) -> Vec<Body> {
    let st = &world.vessels[j];
    if !(st.volume > 0.0) {
        return Vec::new();
    }
    let vessel = &world.session.vessels[j].vessel;
    let up = world.view(j).up();
    let unchanged = |p: DVec3| p;
    match vessel.parts.as_deref() {
        None => {
            let level = st.height;
            let mut body = Body::default();
            body.add_below(&vessel.cavity, up, level, unchanged, false);
            take_dipped(world, j, st.height, &mut body);
            vec![body]
        }
        Some(c) => st
            .bodies
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let upheld = st.upheld.filter(|u| u.0 == k).map(|u| u.1);
                let level = upheld.unwrap_or(b.level);
                let mut body = Body::default();
                for &p in &b.parts {
                    body.add_below(&c.parts[p], up, level, unchanged, false);
                }
                if upheld.is_some() {
                    take_dipped(world, j, level, &mut body);
                }
                body
            })
            .collect(),
    }
}

/// Take away from container `j`'s `body` (surface at `height` along its normal, relative to its
/// C) what each vessel dipped into it displaces.
fn take_dipped(world: &World, j: usize, height: f64, body: &mut Body) {
    let c = &world.vessels[j];
    let normal = DVec3::from(c.normal);
    let plane = normal.dot(c.pose.center) + height;
    let into_c: DQuat = c.pose.rotation.inverse();
    for (k, d) in world.dipped_into(j) {
        let vessel = &world.session.vessels[k].vessel;
        let view = View::along(vessel, d.pose.rotation, normal, None);
        let level = (plane - normal.dot(d.pose.center)).min(view.overflow_height());
        let place = |p: DVec3| into_c * (d.pose.to_world(p) - c.pose.center);
        for (hull, back) in displacing(vessel) {
            body.add_below(hull, view.up(), level, place, !back);
        }
    }
}
