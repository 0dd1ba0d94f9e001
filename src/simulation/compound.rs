//! The stages of a step for compound vessels (issue 13): their liquid is held as bodies
//! ([`Pockets`]); a turn re-settles them (the turning rule), a catch lands where the particle
//! falls, and what reaches the mouth waits as `due` to leave as whole particles at F (Eq. 16–17).
//! The rules are in `src/interaction/README.md` ("Compound vessels").

use glam::DVec3;

use super::{Event, UpholdReport, World};
use crate::interaction::{dip, flow_in, uphold};
use crate::tilt;
use std::sync::Arc;

use crate::tables::{VesselTables, View};
use crate::vessel::compound::Compound;
use crate::vessel::pockets::{self, Body, PartTable, Pockets};

/// What a compound vessel's bodies give its state at an orientation (`up`, vessel frame): the
/// highest body's level (the cavity's lowest point when it holds none), Vm filled from the
/// lowest point, and F (vessel frame); the parts' functions from `lut` where it answers.
pub(super) fn summary(c: &Compound, up: DVec3, bodies: &[Body], lut: Option<&dyn PartTable>) -> (f64, f64, DVec3) {
    (level_of_bodies(c, up, bodies), c.max_volume_by(up, lut), c.overflow_point(up))
}

/// The part tables of `tables`, as the geometry asks for them.
pub(super) fn part_table(tables: &Option<Arc<VesselTables>>) -> Option<&dyn PartTable> {
    tables.as_ref().and_then(|t| t.parts.as_deref()).map(|l| l as &dyn PartTable)
}

/// The highest body's level, or the cavity's lowest point when it holds none.
fn level_of_bodies(c: &Compound, up: DVec3, bodies: &[Body]) -> f64 {
    bodies.iter().map(|b| b.level).reduce(f64::max).unwrap_or_else(|| c.extent(up).0)
}

/// `volume` cc poured into the empty cavity at its lowest point: the bodies and what spilled.
pub(super) fn filled(c: &Compound, up: DVec3, volume: f64, lut: Option<&dyn PartTable>) -> (Vec<Body>, f64) {
    let mut p = Pockets::empty_by(c, up, lut);
    let spilled = p.pour(p.lowest_part(), volume);
    (p.into_bodies(), spilled)
}

/// The events of a compound vessel's bodies changing from `before` to `after` over a step: a
/// body where none was (a cascade, or the first catch), bodies that became one, one that became
/// several, one that is gone. Each names the body's lowest part (its first, parts ascending).
pub(super) fn body_events(vessel: usize, before: &[Body], after: &[Body], out: &mut Vec<Event>) {
    let meets = |a: &Body, b: &Body| a.parts.iter().any(|k| b.parts.contains(k));
    for b in after {
        match before.iter().filter(|o| meets(o, b)).count() {
            0 => out.push(Event::BodyForms { vessel, part: b.parts[0] }),
            1 => {}
            _ => out.push(Event::BodiesMerge { vessel, part: b.parts[0] }),
        }
    }
    for o in before {
        match after.iter().filter(|b| meets(o, b)).count() {
            0 => out.push(Event::BodyEmpties { vessel, part: o.parts[0] }),
            1 => {}
            _ => out.push(Event::BodySplits { vessel, part: o.parts[0] }),
        }
    }
}

impl<'s> World<'s> {
    /// Vessel `j`'s compound cavity, if it is compound.
    pub(super) fn compound(&self, j: usize) -> Option<&Compound> {
        self.session.vessels[j].vessel.compound()
    }

    /// Vessel `j`'s volume: its bodies and what is due to spill.
    pub(super) fn sync_volume(&mut self, j: usize) {
        let st = &mut self.vessels[j];
        st.volume = st.bodies.iter().map(|b| b.volume).sum::<f64>() + self.kept[j].due;
    }

    /// Up along vessel `j`'s surface normal in its frame (world up for a level surface): the
    /// direction a compound vessel's bodies stand in.
    pub(super) fn up_of(&self, j: usize) -> DVec3 {
        let st = &self.vessels[j];
        st.pose.rotation.inverse() * DVec3::from(st.normal)
    }

    /// The turning rule for compound vessel `j` after its orientation (or its surface normal)
    /// changed from `old_up` ([`Pockets::turned`]); what reaches the mouth is due to spill.
    pub(super) fn turn_bodies(&mut self, j: usize, old_up: DVec3) {
        let s = self.session;
        let Some(c) = s.vessels[j].vessel.compound() else { return };
        let up = self.up_of(j);
        let tables = self.kept[j].tables.clone();
        let st = &self.vessels[j];
        let (p, spilled) = Pockets::turned(c, &st.bodies, old_up, up, part_table(&tables));
        self.vessels[j].bodies = p.into_bodies();
        self.kept[j].due += spilled;
        self.sync_volume(j);
    }

    /// Particles of `volume` cc each caught by compound vessel `j` at `entries` (its frame): each
    /// lands where it falls ([`Pockets::catch`]), in order; what reaches the mouth is due to spill.
    pub(super) fn catch_into_bodies(&mut self, j: usize, entries: impl Iterator<Item = DVec3>, volume: f64) {
        let s = self.session;
        let Some(c) = s.vessels[j].vessel.compound() else { return };
        let up = self.up_of(j);
        let tables = self.kept[j].tables.clone();
        let mut p = Pockets::with_by(c, up, std::mem::take(&mut self.vessels[j].bodies), part_table(&tables));
        let mut spilled = 0.0;
        for x in entries {
            spilled += p.catch(x, volume);
        }
        self.vessels[j].bodies = p.into_bodies();
        self.kept[j].due += spilled;
        self.sync_volume(j);
    }

    /// Compound vessel `j`'s level (the highest body's, or the upheld surface), Vm and F at the
    /// end of the step.
    pub(super) fn compound_levels(&mut self, j: usize) {
        let s = self.session;
        let Some(c) = s.vessels[j].vessel.compound() else { return };
        let up = self.up_of(j);
        let moving = s.vessels[j].surface != crate::swing::SurfaceMode::Level;
        let tables = self.kept[j].tables.clone();
        let st = &mut self.vessels[j];
        let height = level_of_bodies(c, up, &st.bodies);
        st.height = st.upheld.map_or(height, |u| height.max(u.1));
        // Vm and F change only with the orientation or the surface normal (settling a volume
        // without end is the dear part).
        if st.pose.rotation != st.prev_pose.rotation || moving {
            st.max_volume = c.max_volume_by(up, part_table(&tables));
        }
        st.overflow = st.pose.to_world(c.overflow_point(up)).to_array();
    }

    /// A compound container's upheld body that caught particles after its uphold solve in this
    /// step (a faucet's fresh drops, what a dipped vessel spilled): its upheld surface solved
    /// again with what the body now holds, as [`World::resettle`] does for a convex container, so
    /// that it holds the body's liquid on every frame. The body is found again by the part the
    /// first dipped vessel stands in (the catches may have re-ordered the bodies); the surface is
    /// left as it was where the solve does not converge below the body's top (the next step's
    /// settle lets the excess go).
    pub(super) fn resettle_body(&mut self, views: &[View<'s>], u: &UpholdReport) {
        let (c, s) = (u.container, self.session);
        let Some(cc) = s.vessels[c].vessel.compound() else { return };
        let (Some(kept), Some((_, last))) = (self.kept[c].dip_part, self.vessels[c].upheld) else { return };
        let st = &self.vessels[c];
        let Some(b) = pockets::holding(&st.bodies, kept) else { return };
        let body = &st.bodies[b];
        let (view, top, _) = self.body_view(c, cc, body, tilt::UP);
        let cy = st.pose.center.y;
        let solve = self.solve_again(views, c, &view, body.volume, &u.dipped, cy + last);
        let height = level_of_bodies(cc, self.up_of(c), &st.bodies);
        let st = &mut self.vessels[c];
        st.upheld = Some((b, last));
        if solve.ending == uphold::Ending::Converged && solve.surface - cy <= top {
            st.upheld = Some((b, solve.surface - cy));
            st.height = height.max(solve.surface - cy);
            st.displaced = solve.displaced;
        }
    }

    /// Body `body` of compound container `c` as a container with its surface along `normal`
    /// (world): its functions ([`View::body`]: its parts up to its top, from the part tables
    /// where they answer), that top (its lowest saddle out, or the mouth) and the part beyond the
    /// saddle.
    fn body_view(&self, c: usize, cc: &Compound, body: &Body, normal: DVec3) -> (View<'s>, f64, Option<usize>) {
        let vessel = &self.session.vessels[c].vessel;
        let (top, beyond) = Pockets::empty(cc, self.up_of(c)).top_of(body);
        let tables = self.kept[c].tables.as_ref();
        (View::body(vessel, self.vessels[c].pose.rotation, normal, cc.mask(&body.parts), top, tables), top, beyond)
    }

    /// The dip into compound container `c` ended (the first vessel dipped stood in part `kept`):
    /// its surface falls to the own level of the body holding `kept`, and where that is below a
    /// saddle inside the body, the pockets cut off stay behind full to it
    /// ([`Pockets::separate`]): what flowed out went from `kept`'s pocket.
    pub(super) fn release_body(&mut self, c: usize, kept: usize) {
        let s = self.session;
        let Some(cc) = s.vessels[c].vessel.compound() else { return };
        let bodies = &self.vessels[c].bodies;
        let Some(b) = pockets::holding(bodies, kept) else { return };
        let level = bodies[b].level;
        let tables = self.kept[c].tables.clone();
        let mut p = Pockets::with_by(cc, self.up_of(c), bodies.clone(), part_table(&tables));
        if p.separate(b, level, kept) {
            self.vessels[c].bodies = p.into_bodies();
        }
    }

    /// Uphold and flow-in (Eq. 9–15) in body `b` of compound container `c` (the first vessel
    /// dipped into it stands in part `kept`): the body's parts are
    /// the container ([`View::body`], up to its top: its lowest saddle out, or the mouth), `last`
    /// its upheld surface in the last step. What the uphold lifts past the top leaves the body:
    /// over the saddle into the basin beyond (poured there), or out of the mouth (due to spill).
    /// Where the upheld surface falls below a saddle inside the body, the pockets cut off from
    /// `kept`'s stay behind full to it ([`Pockets::separate`]).
    /// The body keeps the level of its own liquid; the upheld surface is `upheld`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn settle_body(
        &mut self,
        c: usize,
        cc: &Compound,
        (b, kept): (usize, usize),
        last: Option<f64>,
        dipped: Vec<usize>,
        placed: &[dip::Placed<'_, 's>],
        volume: &mut [f64],
        flooded: &mut [bool],
    ) -> flow_in::Settled {
        let s = self.session;
        let bodies = self.vessels[c].bodies.clone();
        let up = self.up_of(c);
        let nc = DVec3::from(self.vessels[c].normal);
        let body = &bodies[b];
        let (view, top, beyond) = self.body_view(c, cc, body, nc);
        let mask = cc.mask(&body.parts);
        let tables = self.kept[c].tables.clone();
        let mut local: Vec<dip::Placed<'_, 's>> = placed.to_vec();
        // A surface that is not level: heights along its normal n_c, every vessel taking part
        // seen along it and turned with it (as a convex container's tilted solve).
        let along: Vec<View<'s>> = if nc == tilt::UP {
            Vec::new()
        } else {
            dipped.iter().map(|&k| View::along(&s.vessels[k].vessel, self.vessels[k].pose.rotation, nc, None)).collect()
        };
        if nc != tilt::UP {
            let to = glam::DQuat::from_rotation_arc(nc, DVec3::Y);
            let turn = |p: crate::pose::Pose| crate::pose::Pose { center: to * p.center, rotation: to * p.rotation };
            local[c].pose = turn(placed[c].pose);
            for (&k, v) in dipped.iter().zip(&along) {
                local[k] = dip::Placed { pose: turn(placed[k].pose), view: v, ..placed[k] };
            }
        }
        local[c].view = &view;
        local[c].volume = body.volume;
        local[c].height = last.unwrap_or(body.level);
        let rest = volume[c] - body.volume;
        volume[c] = body.volume;
        let settled = flow_in::settle(self.options.uphold, c, dipped, &local, volume, flooded);
        let mut own = volume[c];
        let excess = if settled.solve.ending == uphold::Ending::Overflows {
            (own + settled.displaced - view.volume(top)).clamp(0.0, own)
        } else {
            0.0
        };
        own -= excess;
        let mut next = bodies.clone();
        next[b].volume = own;
        next[b].level = pockets::level_in(cc, up, &mask, own, top, part_table(&tables));
        let mut p = Pockets::with_by(cc, up, next, part_table(&tables));
        let spilled = match beyond {
            Some(q) => p.pour_away(q, excess, body.parts[0]),
            None => excess,
        };
        self.kept[c].due += spilled;
        let split = excess == 0.0 && p.separate(b, settled.height, kept);
        self.kept[c].dip_part = Some(kept);
        let first = if split { kept } else { body.parts[0] };
        let out = p.into_bodies();
        self.vessels[c].upheld = pockets::holding(&out, first).map(|k| (k, settled.height));
        self.vessels[c].bodies = out;
        volume[c] = rest + own + excess;
        settled
    }
}
