//! [`World::step`]: one step in the paper's order, each stage a named method.

// Vessels are indices into parallel arrays (session, state, views): index loops read best here.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use glam::DVec3;

use super::particles::{ParticlePass, advance, catcher};
use super::{Event, StepReport, UpholdReport, World};
use crate::interaction::broad::Grid;
use crate::interaction::{self, Catch, Sweep, dip, flow_in, uphold};

/// Vessels beyond which the catch tests go through the broad phase (below, testing every
/// vessel's cull box is as cheap).
pub const BROAD_PHASE_MIN: usize = 4;
use crate::particles::{self, NO_SKIP};
use crate::tables::View;
use crate::vessel::pockets::Body;

/// Wall-clock laps of a step's stages.
struct Lap(Instant);

impl Lap {
    /// Store the time since the last lap in `slot`.
    fn to(&mut self, slot: &mut f64) {
        let now = Instant::now();
        *slot = (now - self.0).as_secs_f64();
        self.0 = now;
    }
}

/// Particles caught during the step outside the particle pass (spilled or emitted ones that
/// reach a vessel within their part of the step): (vessel, how).
type Fresh = Vec<(usize, Catch, DVec3)>;

impl<'s> World<'s> {
    /// Advance one step of 1/frame_rate s.
    pub fn step(&mut self) -> StepReport {
        let nv = self.session.vessels.len();
        let mut report = StepReport {
            frame: self.frame + 1,
            time: (self.frame + 1) as f64 * self.session.dt(),
            caught: vec![0; nv],
            swept: vec![0; nv],
            spilled: vec![0; nv],
            ..Default::default()
        };
        let mut lap = Lap(Instant::now());
        // The vessel functions are moved out of the world for the step (not copied), so what
        // they cache during it (Vm, outer heights) is kept for the next one.
        let mut views = std::mem::take(&mut self.views);
        let before: Vec<Vec<Body>> = self.vessels.iter().map(|v| v.bodies.clone()).collect();
        self.move_vessels(&mut views, report.time, &mut report.events);
        lap.to(&mut report.timings.poses);
        let sweeps = self.sweeps();
        let grid = self.broad_phase(&sweeps);
        let grid = grid.as_ref();
        let (gone, entries) = self.move_particles(&sweeps, grid, &mut report);
        lap.to(&mut report.timings.particles);
        self.apply_catches(&gone, &entries, &report);
        lap.to(&mut report.timings.catch);
        let moved = self.particles.len();
        self.interact(&views, &mut report);
        lap.to(&mut report.timings.interaction);
        let mut fresh = Fresh::new();
        self.spill(&views, &sweeps, grid, &mut fresh, &mut report);
        lap.to(&mut report.timings.spill);
        self.emit(&sweeps, grid, &mut fresh, &mut report);
        self.catch_fresh(&fresh, &mut report);
        lap.to(&mut report.timings.emit);
        self.drain_fresh(moved, &mut report);
        self.levels(&views, &report);
        for (j, before) in before.iter().enumerate() {
            if self.vessels[j].bodies != *before {
                super::compound::body_events(j, before, &self.vessels[j].bodies, &mut report.events);
            }
        }
        lap.to(&mut report.timings.finish);
        self.views = views;
        self.frame += 1;
        report
    }

    /// Stage 1: Poses at `t1`, velocities from consecutive poses; the vessel functions at each tilt,
    /// rebuilt only for vessels whose orientation changed; a compound vessel that turned has its
    /// bodies re-settled (the turning rule).
    fn move_vessels(&mut self, views: &mut [View<'s>], t1: f64, events: &mut Vec<Event>) {
        let s = self.session;
        let dt = s.dt();
        for (state, sv) in self.vessels.iter_mut().zip(&s.vessels) {
            state.prev_pose = state.pose;
            state.pose = sv.track.at(t1);
            state.velocity = ((state.pose.center - state.prev_pose.center) / dt).to_array();
            state.omega = interaction::angular_velocity(state.prev_pose.rotation, state.pose.rotation, dt).to_array();
        }
        for j in 0..s.vessels.len() {
            if s.vessels[j].surface != crate::swing::SurfaceMode::Level {
                self.swing_surface(j, &views[j], t1, events);
            }
        }
        let mut turned = Vec::new();
        for (j, (sv, st)) in s.vessels.iter().zip(&self.vessels).enumerate() {
            let key = (st.pose.rotation, DVec3::from(st.normal));
            let old = self.kept[j].view_key;
            if old != key {
                self.kept[j].view_key = key;
                views[j] = View::along(&sv.vessel, st.pose.rotation, key.1, self.kept[j].tables.as_ref());
                // Up along the surface normal before the turn, in the vessel frame.
                turned.push((j, old.0.inverse() * old.1));
            }
            if views[j].fell_back() {
                self.kept[j].fallbacks += 1;
            }
        }
        for (j, old_up) in turned {
            self.turn_bodies(j, old_up);
        }
    }

    /// The broad phase over the step's sweeps ([`Grid`]), when it is on and there are more than
    /// [`BROAD_PHASE_MIN`] vessels.
    fn broad_phase(&self, sweeps: &[Sweep]) -> Option<Grid> {
        (self.options.broad_phase && sweeps.len() > BROAD_PHASE_MIN)
            .then(|| Grid::new(sweeps.iter().map(Sweep::hull_box).collect()))
    }

    /// Each vessel's motion over the step, in catch order, for the catch tests.
    fn sweeps(&self) -> Vec<Sweep> {
        let s = self.session;
        let drop = 0.5 * s.gravity * s.dt() * s.dt();
        let max_move = self.max_speed_sq.sqrt() * s.dt() + drop.abs();
        self.catch_order
            .iter()
            .map(|&j| {
                let st = &self.vessels[j];
                Sweep::new(&s.vessels[j].vessel, st.prev_pose, st.pose, max_move)
            })
            .collect()
    }

    /// Stages 2–3: Particles move ballistically, then catch (Eq. 5), in one pass over the arrays. The
    /// catch test needs each path's start; it is recovered from the end exactly enough for a
    /// geometric test (x₀ = x₁ − v₁·dt − ½g·dt²·ŷ). Particles not caught and below the drain
    /// height are drained here too (emitted ones are drained in [`World::drain_fresh`]).
    /// Returns the indices of the particles that left (caught or drained), and where compound
    /// vessels caught theirs.
    fn move_particles(
        &mut self,
        sweeps: &[Sweep],
        grid: Option<&Grid>,
        report: &mut StepReport,
    ) -> (Vec<usize>, Vec<(usize, DVec3)>) {
        let s = self.session;
        let nv = s.vessels.len();
        let dt = s.dt();
        let compound: Vec<bool> = s.vessels.iter().map(|v| v.vessel.is_compound()).collect();
        let pass = ParticlePass {
            dt,
            drop: 0.5 * s.gravity * dt * dt,
            dv: s.gravity * dt,
            drain: s.drain_height,
            sweeps,
            order: &self.catch_order,
            session: s,
            compound: &compound,
            grid,
        };
        let chunks = pass.all(&mut self.particles, nv);
        let mut gone: Vec<usize> = Vec::new();
        let mut entries = Vec::new();
        let mut speed_sq: f64 = 0.0;
        for c in chunks {
            gone.extend(c.gone);
            entries.extend(c.entries);
            speed_sq = speed_sq.max(c.speed_sq);
            report.drained += c.drained;
            for j in 0..nv {
                report.caught[j] += c.caught[j];
                report.swept[j] += c.swept[j];
            }
        }
        self.max_speed_sq = speed_sq;
        (gone, entries)
    }

    /// The particle pass's catches join their vessels and the particles that left (`gone`) are
    /// removed. A spilled particle cannot rejoin the
    /// vessel it left until it is out of that vessel's enclosing sphere: falling from F down a
    /// vertical outer wall it grazes the cavity's boundary, and must not be caught back frame
    /// after frame. A compound vessel's catches land where they fall, in particle order.
    fn apply_catches(&mut self, gone: &[usize], entries: &[(usize, DVec3)], report: &StepReport) {
        let s = self.session;
        self.particles.swap_remove(gone);
        let p = &mut self.particles;
        for i in 0..p.len() {
            let j = p.skip[i];
            if j != NO_SKIP {
                let (c, r) = (self.vessels[j as usize].pose.center, s.vessels[j as usize].vessel.radius);
                if (DVec3::new(p.x[i], p.y[i], p.z[i]) - c).length_squared() > (r * (1.0 + 1e-9)).powi(2) {
                    p.skip[i] = NO_SKIP;
                }
            }
        }
        for (j, &c) in report.caught.iter().enumerate() {
            if self.compound(j).is_some() {
                let at = entries.iter().filter(|e| e.0 == j).map(|e| e.1);
                self.catch_into_bodies(j, at, 1.0 / s.exchange_rate);
            } else {
                self.vessels[j].volume += c as f64 / s.exchange_rate;
            }
            self.totals.caught += c;
        }
    }

    /// Stage 4: Interference (Eq. 7), then uphold (Eq. 9–10) or flow-in / skim (Eq. 11–15), per
    /// container ([`interaction::flow_in::settle`]). A compound container upholds one body: the
    /// one the first vessel dipped into it (in vessel order) entered ([`World::settle_body`]).
    fn interact(&mut self, views: &[View<'s>], report: &mut StepReport) {
        let s = self.session;
        let nv = s.vessels.len();
        let held: Vec<Vec<Body>> = self.vessels.iter().map(|v| v.bodies.clone()).collect();
        let placed: Vec<dip::Placed> = (0..nv)
            .map(|j| {
                let st = &self.vessels[j];
                dip::Placed {
                    vessel: &s.vessels[j].vessel,
                    pose: st.pose,
                    view: &views[j],
                    volume: st.volume,
                    height: st.height,
                    bodies: &held[j],
                }
            })
            .collect();
        let dip::Found { mut into, body, part, cuts } =
            dip::find(&placed, |i, j| self.may_interfere(i, j), self.partners());
        // In a compound container, only the vessels in the first one's body are dipped; the
        // body is upheld with the part that first one stands in.
        let mut upheld_body: Vec<Option<(usize, usize)>> = vec![None; nv];
        for j in 0..nv {
            if let Some(c) = into[j]
                && self.compound(c).is_some()
            {
                match (upheld_body[c], body[j].zip(part[j])) {
                    (None, Some(b)) => upheld_body[c] = Some(b),
                    (Some(a), Some(b)) if a.0 == b.0 => {}
                    _ => into[j] = None,
                }
            }
        }
        for (j, &c) in cuts.iter().enumerate() {
            if let Some(container) = c
                && self.vessels[j].cuts_into != c
            {
                report.events.push(Event::CutsThrough { vessel: j, container });
            }
            self.vessels[j].cuts_into = c;
        }
        for j in 0..nv {
            let was = self.vessels[j].dipped_into;
            if was != into[j] {
                if let Some(c) = was {
                    report.events.push(Event::UpholdEnd { vessel: j, container: c });
                }
                if let Some(c) = into[j] {
                    report.events.push(Event::UpholdBegin { vessel: j, container: c });
                }
            }
            self.vessels[j].dipped_into = into[j];
            if into[j].is_none() {
                self.vessels[j].flooded = false;
            }
        }
        let mut volume: Vec<f64> = self.vessels.iter().map(|v| v.volume).collect();
        let mut flooded: Vec<bool> = self.vessels.iter().map(|v| v.flooded).collect();
        let was_upheld: Vec<Option<(usize, f64)>> = self.vessels.iter_mut().map(|v| v.upheld.take()).collect();
        for guests in &mut self.guests {
            guests.clear();
        }
        for j in 0..nv {
            if let Some(c) = into[j] {
                self.guests[c].push(j);
            }
        }
        for c in 0..nv {
            self.vessels[c].displaced = 0.0;
            if self.guests[c].is_empty() {
                if let Some(kept) = self.kept[c].dip_part.take()
                    && was_upheld[c].is_some()
                {
                    self.release_body(c, kept);
                }
                continue;
            }
            let dipped = self.guests[c].clone();
            let nc = DVec3::from(self.vessels[c].normal);
            let tilted =
                std::iter::once(c).chain(dipped.iter().copied()).any(|k| self.vessels[k].normal != [0.0, 1.0, 0.0]);
            let settled = match (upheld_body[c], self.session.vessels[c].vessel.compound()) {
                (Some((b, kept)), Some(cc)) => {
                    let last = was_upheld[c].filter(|u| u.0 == b).map(|u| u.1);
                    self.settle_body(c, cc, (b, kept), last, dipped, &placed, &mut volume, &mut flooded)
                }
                _ if tilted => {
                    // Along the container's surface normal: heights are n_c·x, and every vessel's
                    // functions (the dipped ones' displacement and mouths) are seen along n_c.
                    // Only the container and the vessels dipped into it take part in the solve.
                    let involved: Vec<usize> = std::iter::once(c).chain(dipped.iter().copied()).collect();
                    let local_views: Vec<View<'s>> = involved
                        .iter()
                        .map(|&k| {
                            View::along(
                                &s.vessels[k].vessel,
                                self.vessels[k].pose.rotation,
                                nc,
                                self.kept[k].tables.as_ref(),
                            )
                        })
                        .collect();
                    let to = glam::DQuat::from_rotation_arc(nc, DVec3::Y);
                    let mut local: Vec<dip::Placed> = placed.clone();
                    for (&k, view) in involved.iter().zip(&local_views) {
                        let pose = placed[k].pose;
                        local[k] = dip::Placed {
                            pose: crate::pose::Pose { center: to * pose.center, rotation: to * pose.rotation },
                            view,
                            ..placed[k]
                        };
                    }
                    flow_in::settle(self.options.uphold, c, dipped, &local, &mut volume, &mut flooded)
                }
                _ => flow_in::settle(self.options.uphold, c, dipped, &placed, &mut volume, &mut flooded),
            };
            for h in &settled.happened {
                report.events.push(match *h {
                    flow_in::Happening::DoesNotFit(j) => Event::DoesNotFit { vessel: j, container: c },
                    flow_in::Happening::FlowIn(j, volume) => Event::FlowIn { vessel: j, container: c, volume },
                });
            }
            self.vessels[c].height = settled.height;
            self.vessels[c].displaced = settled.displaced;
            report.upholds.push(UpholdReport {
                container: c,
                dipped: settled.dipped,
                solve: settled.solve,
                volume: volume[c],
            });
        }
        for (j, (v, f)) in volume.into_iter().zip(flooded).enumerate() {
            self.vessels[j].flooded = f;
            match self.compound(j).map(|c| c.mouth.iter().copied().sum::<DVec3>() / c.mouth.len() as f64) {
                // Flow-in into a dipped compound vessel enters through its mouth and lands where
                // it falls; a compound container's bodies were settled with its body.
                Some(mouth) => {
                    let gained = v - self.vessels[j].volume;
                    if upheld_body[j].is_some() {
                        self.sync_volume(j);
                    } else if gained > 0.0 {
                        self.catch_into_bodies(j, std::iter::once(mouth), gained);
                    }
                }
                None => self.vessels[j].volume = v,
            }
        }
    }

    /// Stage 5: Spill (Eq. 16–17): whole particles of what exceeds Vm leave at F. Spilled particles
    /// are tested for a catch along their part of the step (at a long step they would otherwise
    /// pass a mouth unseen).
    fn spill(
        &mut self,
        views: &[View],
        sweeps: &[Sweep],
        grid: Option<&Grid>,
        fresh: &mut Fresh,
        report: &mut StepReport,
    ) {
        let s = self.session;
        let (dt, n) = (s.dt(), s.exchange_rate);
        for j in 0..s.vessels.len() {
            let st = &self.vessels[j];
            // A compound vessel spills what reached its mouth; a convex one what exceeds Vm.
            let compound = self.compound(j).map(|c| c.overflow_point(views[j].up()));
            let excess =
                if compound.is_some() { self.kept[j].due } else { st.volume + st.displaced - views[j].max_volume() };
            // A weir holds a head over F and lets out what its rim passes this step (None: the
            // paper's instant spill, also where no weir can stand: see weir_step).
            let weir = self.weir_step(views, j, excess, compound);
            // Whole particles only (the fraction stays for the next frame); the 1e-9 absorbs the
            // rounding of volumes that are whole numbers of particles. The instant spill's
            // fraction stays in the excess, which the next frame spills; a weir's outflow is
            // solved afresh each frame from the head, so its fraction is carried as a faucet's
            // (left in the head it would be floored away frame after frame: 0.27 cc a frame let
            // out as 0.2).
            let count = match &weir {
                None if excess > 0.0 => (excess * n + 1e-9).floor() as u64,
                None => 0,
                Some(w) => {
                    let due = w.out * n + self.kept[j].weir_carry;
                    let count = (due + 1e-9).floor().max(0.0);
                    self.kept[j].weir_carry = if w.out > 0.0 { (due - count).max(0.0) } else { 0.0 };
                    count as u64
                }
            };
            let spilling = count > 0;
            let (head, rate) =
                (weir.as_ref().map_or(0.0, |w| w.head), weir.as_ref().map_or(count as f64 / n / dt, |w| w.out / dt));
            if spilling {
                let st = &self.vessels[j];
                let f_local = compound.unwrap_or_else(|| views[j].overflow_local());
                // The instant spill: a level mouth (every vertex of a stretch of rim tied for F)
                // spills around the whole tied rim: particle k from the next tied vertex, in
                // mouth order, the turn carried over between steps.
                let tied: Vec<DVec3> = match (&weir, compound) {
                    (Some(_), _) | (None, Some(_)) => vec![f_local],
                    (None, None) => {
                        let v = &s.vessels[j].vessel;
                        let (up, top) = (views[j].up(), views[j].overflow_height() + 1e-9 * v.radius);
                        let rim: Vec<DVec3> = v.mouth_points().into_iter().filter(|p| up.dot(*p) <= top).collect();
                        if rim.len() > 1 { rim } else { vec![f_local] }
                    }
                };
                let source = (s.faucets.len() + j) as u32;
                let (first, phase) = (self.kept[j].spill_cursor, self.kept[j].weir_phase);
                let spread = weir.as_ref().and_then(|w| crate::interaction::weir::Spread::over(&w.crest, w.head));
                for k in 0..count {
                    // Where particle k leaves (vessel frame), and a weir's jet across its rim.
                    let (local, jet) = match &weir {
                        None => (tied[(first + k as usize) % tied.len()], None),
                        Some(w) => {
                            // Stratified over the flow along the wetted rim, turned a golden step
                            // a frame; something flows whenever a particle is due, else from F.
                            let u = ((k as f64 + 0.5) / count as f64 + phase).fract();
                            let (p, z, normal) = spread.as_ref().map_or((f_local, w.head, DVec3::ZERO), |sp| sp.at(u));
                            (p, Some(normal * (2.0 * w.g * (w.head - z).max(0.0)).sqrt()))
                        }
                    };
                    let f = st.pose.to_world(local);
                    let mut vel = DVec3::from(st.velocity) + DVec3::from(st.omega).cross(f - st.pose.center);
                    if let Some(jet) = jet {
                        vel += st.pose.rotation * jet;
                    }
                    let tau = (k as f64 + 0.5) / count as f64 * dt;
                    let (p, v) = advance(f, vel, tau, s.gravity);
                    match catcher(sweeps, &self.catch_order, s, (f, vel, p), 1.0 - tau / dt, j as u32, grid) {
                        Some(c) => fresh.push(c),
                        None => self.particles.push(p, v, source, j as u32),
                    }
                }
                match weir {
                    Some(_) => self.kept[j].weir_phase = (phase + 0.618_033_988_749_894_9).fract(),
                    None => self.kept[j].spill_cursor = (first + count as usize) % tied.len(),
                }
                self.vessels[j].volume -= count as f64 / n;
                if compound.is_some() {
                    self.kept[j].due -= count as f64 / n;
                }
                report.spilled[j] = count;
                self.totals.spilled += count;
            }
            (self.vessels[j].head, self.vessels[j].outflow_rate) = (head, rate);
            if spilling != self.vessels[j].spilling {
                report.events.push(if spilling {
                    Event::SpillStart { vessel: j }
                } else {
                    Event::SpillStop { vessel: j }
                });
                // Would a level surface at this orientation spill? If not, the swing did it.
                let st = &self.vessels[j];
                if spilling && compound.is_none() && st.normal != [0.0, 1.0, 0.0] {
                    let level = View::new(&s.vessels[j].vessel, st.pose.rotation, None);
                    if st.volume + count as f64 / n + st.displaced <= level.max_volume() {
                        report.events.push(Event::SpillBySwing { vessel: j });
                    }
                }
                self.vessels[j].spilling = spilling;
            }
        }
    }

    /// Vessel `j`'s weir this step, for an `excess` (cc) over its overflow volume: the head
    /// after the step and the volume let out ([`crate::interaction::weir::solve_head`]). `None`
    /// where the paper's instant spill holds: an instant vessel; a dipped one (its lip is under
    /// the container's surface: no free overfall); one whose rim has no horizontal length (no
    /// head can stand). A compound vessel's (`compound`: its overflow point) head is what
    /// reached its mouth, as a slab over its parts' section at F. In free fall nothing drives the
    /// flow: the head stays. A mouth turned past vertical is a window ([`weir::crest`]).
    fn weir_step(&self, views: &[View], j: usize, excess: f64, compound: Option<DVec3>) -> Option<WeirStep> {
        use crate::interaction::weir;
        let s = self.session;
        let crate::interaction::weir::Outflow::Weir { discharge_coefficient: cd } = s.vessels[j].outflow else {
            return None;
        };
        // Nothing above F: no head, nothing out, as the instant spill would say (and no crest
        // built for the vessels that are not overflowing, most of them most frames).
        if excess <= 0.0 {
            return None;
        }
        let st = &self.vessels[j];
        let v = &s.vessels[j].vessel;
        let view = &views[j];
        let up = view.up();
        if st.dipped_into.is_some() {
            return None;
        }
        let fh = compound.map_or_else(|| view.overflow_height(), |f| up.dot(f));
        let crest = weir::crest(&v.mouth_points(), v.mouth_normal, up, fh);
        if crest.iter().map(|c| c.length).sum::<f64>() <= 1e-9 * v.radius {
            return None;
        }
        // The volume above F: a convex vessel's exact closed cavity, unclamped; a compound
        // vessel's what reached its mouth, standing as the slab A_F h over its parts' section at F.
        let exact = view.exact();
        let slab = match self.compound(j) {
            Some(c) => {
                let area = crate::vessel::pockets::volume_and_area(c, up, &vec![true; c.parts.len()], fh, None).1;
                if area <= 1e-9 * v.radius * v.radius {
                    return None;
                }
                Some(area)
            }
            None => None,
        };
        let base = if slab.is_none() { exact.volume_and_area_unclamped(fh).0 } else { 0.0 };
        let above = |h: f64| match slab {
            Some(a) => (a * h, a),
            None => {
                let (vol, area) = exact.volume_and_area_unclamped(fh + h);
                (vol - base, area)
            }
        };
        let g = if s.vessels[j].surface == crate::swing::SurfaceMode::Level {
            s.gravity
        } else {
            (DVec3::new(0.0, -s.gravity, 0.0) - DVec3::from(st.acceleration)).length()
        };
        // In free fall nothing drives the flow: the head is the excess standing (a step of 0 s).
        let driven = !self.kept[j].free_fall && g > 0.0;
        let head = weir::solve_head(&crest, excess, above, if driven { s.dt() } else { 0.0 }, cd, g);
        let out = if driven { (excess - above(head).0).max(0.0) } else { 0.0 };
        Some(WeirStep { head, out, crest, g })
    }

    /// Stage 6: Faucets, spread along the step; emitted particles are tested for a catch on their
    /// part of the step.
    fn emit(&mut self, sweeps: &[Sweep], grid: Option<&Grid>, fresh: &mut Fresh, report: &mut StepReport) {
        let s = self.session;
        let (dt, n) = (s.dt(), s.exchange_rate);
        let (t0, t1) = (self.time(), report.time);
        for (k, f) in s.faucets.iter().enumerate() {
            let (a, b) = (t0.max(f.start), t1.min(f.stop));
            if b <= a || f.rate == 0.0 {
                continue;
            }
            let count = particles::whole_particles(f.rate * (b - a), n, &mut self.faucet_carry[k]);
            for m in 0..count {
                let emitted_at = a + (m as f64 + 0.5) / count as f64 * (b - a);
                let (p, v) = advance(f.position, f.velocity, t1 - emitted_at, s.gravity);
                let from = (emitted_at - t0) / dt;
                match catcher(sweeps, &self.catch_order, s, (f.position, f.velocity, p), from, NO_SKIP, grid) {
                    Some(c) => fresh.push(c),
                    None => self.particles.push(p, v, k as u32, NO_SKIP),
                }
            }
            report.emitted += count;
        }
        self.totals.emitted += report.emitted;
    }

    /// The spilled and emitted particles caught within the step join their vessels; catch
    /// events for the whole step.
    fn catch_fresh(&mut self, fresh: &Fresh, report: &mut StepReport) {
        let n = self.session.exchange_rate;
        for &(j, how, at) in fresh {
            report.caught[j] += 1;
            report.swept[j] += (how == Catch::Inside) as u64;
            if self.compound(j).is_some() {
                self.catch_into_bodies(j, std::iter::once(at), 1.0 / n);
            } else {
                self.vessels[j].volume += 1.0 / n;
            }
            self.totals.caught += 1;
        }
        for j in 0..self.vessels.len() {
            let now = report.caught[j] > 0;
            if now != self.vessels[j].catching {
                report.events.push(if now { Event::CatchStart { vessel: j } } else { Event::CatchStop { vessel: j } });
                self.vessels[j].catching = now;
            }
        }
    }

    /// Stage 7: Drain what was emitted or spilled this step (particles from index `moved` on) below
    /// the drain height.
    fn drain_fresh(&mut self, moved: usize, report: &mut StepReport) {
        let drain = self.session.drain_height;
        let fresh: Vec<usize> = (moved..self.particles.len()).filter(|&i| self.particles.y[i] < drain).collect();
        report.drained += fresh.len() as u64;
        self.particles.swap_remove(&fresh);
        for i in moved..self.particles.len() {
            self.max_speed_sq = self.max_speed_sq.max(self.particles.velocity(i).length_squared());
        }
        self.totals.drained += report.drained;
    }

    /// Stage 8: Levels (Eq. 6) of the vessels that are not containers of dipped ones, Vm and F.
    fn levels(&mut self, views: &[View<'s>], report: &StepReport) {
        let containers: Vec<usize> = report.upholds.iter().map(|u| u.container).collect();
        for j in 0..self.vessels.len() {
            if self.compound(j).is_some() {
                self.compound_levels(j);
                continue;
            }
            let st = &mut self.vessels[j];
            let at = &views[j];
            st.max_volume = at.max_volume();
            st.overflow = st.pose.to_world(at.overflow_local()).to_array();
            if st.flooded {
                st.height = at.overflow_height();
            } else if !containers.contains(&j) {
                // Warm start one Newton step ahead of the last level, along its slope.
                let (v0, a0) = self.kept[j].level;
                let guess = if a0 > 0.0 { st.height + (st.volume - v0) / a0 } else { st.height };
                let solve = at.height_near(st.volume, Some(guess));
                st.height = solve.height;
                self.kept[j].level = (st.volume, solve.area);
            }
        }
        for u in &report.upholds {
            self.resettle(views, u);
        }
    }

    /// Container `c`'s uphold (Eq. 10) solved again from `guess` (world cm): `view` (the container,
    /// or a compound container's body) holding `volume` cc, with the vessels `dipped`, each seen
    /// through its own view (level surfaces).
    pub(super) fn solve_again(
        &self,
        views: &[View<'s>],
        c: usize,
        view: &View,
        volume: f64,
        dipped: &[usize],
        guess: f64,
    ) -> uphold::Solve {
        let cy = self.vessels[c].pose.center.y;
        let dips: Vec<uphold::Dipped> =
            dipped.iter().map(|&k| uphold::Dipped { at: &views[k], center_y: self.vessels[k].pose.center.y }).collect();
        let r = self.session.vessels[c].vessel.radius;
        uphold::solve(self.options.uphold, view, cy, volume, &dips, r, Some(guess))
    }

    /// A container with level surfaces that caught particles after its uphold solve in this step
    /// (what a dipped vessel spilled, a faucet's fresh drops): its surface solved again with the
    /// volume it now holds, so that its level holds it on every frame (a compound container's
    /// upheld body: [`World::resettle_body`]).
    fn resettle(&mut self, views: &[View<'s>], u: &UpholdReport) {
        let c = u.container;
        let level = |k: usize| self.vessels[k].normal == [0.0, 1.0, 0.0];
        let st = &self.vessels[c];
        if st.volume == u.volume
            || u.dipped.is_empty()
            || st.flooded
            || !std::iter::once(c).chain(u.dipped.iter().copied()).all(level)
            || u.solve.ending == uphold::Ending::DoesNotFit
        {
            return;
        }
        if self.compound(c).is_some() {
            return self.resettle_body(views, u);
        }
        let cy = st.pose.center.y;
        let solve = self.solve_again(views, c, &views[c], st.volume, &u.dipped, cy + st.height);
        if solve.ending != uphold::Ending::DoesNotFit {
            self.vessels[c].height = solve.surface - cy;
            self.vessels[c].displaced = solve.displaced;
        }
    }
}

/// A weir's step ([`World::weir_step`]).
struct WeirStep {
    /// The head over F after the step, cm.
    head: f64,
    /// The volume let out this step, cc.
    out: f64,
    /// The mouth as crest edges.
    crest: Vec<crate::interaction::weir::Crest>,
    /// The gravity driving it, cm/s².
    g: f64,
}
