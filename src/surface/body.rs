//! The held liquid as a solid: the cavity cut by the free surface, less what the vessels dipped
//! into it displace (vessel frame, cm). See `README.md` in this folder.

use glam::{DQuat, DVec3};

use crate::pose::Pose;
use crate::simulation::World;
use crate::tables::View;
use crate::vessel::hull::Hull;

pub use crate::vessel::clip::Body;

/// The solids a vessel displaces when dipped, each with whether it is taken back (counted
/// negatively): its outer hull, its cavity when its walls are thin, or a compound vessel's outer
/// solids ([`crate::vessel::compound::Compound::outer_solids`]).
fn displacing(vessel: &crate::Vessel) -> Vec<(&Hull, bool)> {
    match vessel.compound() {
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
/// to F: Vm. A weir's is the cavity up to its head above F: Vm + u(h), the held volume to the
/// fraction of a particle its outflow carries.
pub fn liquid(world: &World, j: usize) -> Vec<Body> {
    cut(world, j).bodies(|k| &world.session.vessels[k].vessel)
}

/// Which solid of a vessel a piece is cut from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Solid {
    /// The cavity of a convex vessel.
    Cavity,
    /// Part k of a compound vessel.
    Part(usize),
    /// The k-th solid the vessel displaces when dipped ([`displacing`]).
    Displacing(usize),
}

/// Where a piece's vertices go: unchanged (the container's own), or from a dipped vessel's frame
/// into the container's (`into_c · (pose.to_world(p) − centre)`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    Same,
    Into { into_c: DQuat, pose: Pose, center: DVec3 },
}

/// One hull cut by a plane into one body of the liquid.
#[derive(Clone, Debug, PartialEq)]
struct Piece {
    body: usize,
    vessel: usize,
    solid: Solid,
    up: DVec3,
    level: f64,
    place: Place,
    hollow: bool,
}

/// What vessel `j`'s liquid solids are cut from at one moment: each body's pieces, the hulls named
/// by vessel index, so that the cutting ([`Cut::bodies`]) can run later, or on another thread,
/// against the same vessels. Making it costs no clipping.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Cut {
    bodies: usize,
    pieces: Vec<Piece>,
}

/// The pieces of vessel `j`'s liquid ([`liquid`] cuts them).
pub fn cut(world: &World, j: usize) -> Cut {
    let st = &world.vessels[j];
    if !(st.volume > 0.0) {
        return Cut::default();
    }
    let vessel = &world.session.vessels[j].vessel;
    let up = world.view(j).up();
    let own = |body: usize, solid: Solid, level: f64| Piece {
        body,
        vessel: j,
        solid,
        up,
        level,
        place: Place::Same,
        hollow: false,
    };
    let mut cut = Cut::default();
    match vessel.compound() {
        None => {
            cut.bodies = 1;
            // A weir's liquid stands its head above F, inside the closed cavity.
            let level = st.surface_level();
            cut.pieces.push(own(0, Solid::Cavity, level));
            take_dipped(world, j, 0, level, &mut cut.pieces);
        }
        Some(_) => {
            cut.bodies = st.bodies.len();
            for (k, b) in st.bodies.iter().enumerate() {
                let upheld = st.upheld.filter(|u| u.0 == k).map(|u| u.1);
                let level = upheld.unwrap_or(b.level);
                cut.pieces.extend(b.parts.iter().map(|&p| own(k, Solid::Part(p), level)));
                if upheld.is_some() {
                    take_dipped(world, j, k, level, &mut cut.pieces);
                }
            }
        }
    }
    cut
}

impl Cut {
    /// The solids, one per body (empty: nothing held), cut from `vessel(k)`'s hulls.
    pub fn bodies<'v>(&self, vessel: impl Fn(usize) -> &'v crate::Vessel) -> Vec<Body> {
        let mut out = vec![Body::default(); self.bodies];
        for p in &self.pieces {
            let v = vessel(p.vessel);
            let hull = match p.solid {
                Solid::Cavity => &v.cavity,
                Solid::Part(k) => &v.parts()[k],
                Solid::Displacing(k) => displacing(v)[k].0,
            };
            let body = &mut out[p.body];
            match p.place {
                Place::Same => body.add_below(hull, p.up, p.level, |x| x, p.hollow),
                Place::Into { into_c, pose, center } => {
                    body.add_below(hull, p.up, p.level, |x| into_c * (pose.to_world(x) - center), p.hollow)
                }
            }
        }
        out
    }
}

/// The pieces taking away from container `j`'s body `b` (surface at `height` along its normal,
/// relative to its C) what each vessel dipped into it displaces.
fn take_dipped(world: &World, j: usize, b: usize, height: f64, pieces: &mut Vec<Piece>) {
    let c = &world.vessels[j];
    let normal = DVec3::from(c.normal);
    let plane = normal.dot(c.pose.center) + height;
    let into_c: DQuat = c.pose.rotation.inverse();
    for (k, d) in world.dipped_into(j) {
        let vessel = &world.session.vessels[k].vessel;
        let view = View::along(vessel, d.pose.rotation, normal, None);
        let level = (plane - normal.dot(d.pose.center)).min(view.overflow_height());
        let place = Place::Into { into_c, pose: d.pose, center: c.pose.center };
        for (i, (_, back)) in displacing(vessel).into_iter().enumerate() {
            pieces.push(Piece {
                body: b,
                vessel: k,
                solid: Solid::Displacing(i),
                up: view.up(),
                level,
                place,
                hollow: !back,
            });
        }
    }
}
