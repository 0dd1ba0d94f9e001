//! The model of the paper, one step at a time, with exact volume accounting.
//!
//! [`World::step`] follows the paper's order: poses, particles, catch (Eq. 5), interference and
//! uphold or flow-in (Eq. 7–15), spill (Eq. 16–17), faucets, drain. It returns plain data (a
//! [`StepReport`]); nothing here knows about Rerun. Where the paper is ambiguous, what decant does
//! is written down in `src/interaction/README.md`.

// Vessels are indices into parallel arrays (session, state, views): index loops read best here.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::interaction::{self, uphold};
use crate::liquid::{self, NO_SKIP, Particles};
use crate::session::{Pose, Session};
use crate::tables::{VesselTables, View};
use std::sync::Arc;

/// Options of a run.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The uphold solver.
    pub uphold: uphold::Method,
}

impl Default for Options {
    fn default() -> Self {
        Options { uphold: uphold::Method::Newton }
    }
}

/// The state of one vessel after a step (world frame unless stated).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VesselState {
    /// Pose at the current time.
    #[serde(skip)]
    pub pose: Pose,
    /// Pose one step earlier.
    #[serde(skip)]
    pub prev_pose: Pose,
    /// Velocity of C, cm/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub omega: [f64; 3],
    /// Liquid held, cc.
    pub volume: f64,
    /// Level relative to C's height, cm (the container's surface while upheld; F_y while flooded).
    pub height: f64,
    /// Vm at the current tilt, cc.
    pub max_volume: f64,
    /// U: volume of this vessel's liquid displaced by vessels dipped into it, cc.
    pub displaced: f64,
    /// The overflow point F in the world, cm.
    pub overflow: [f64; 3],
    /// Submerged past its overflow point in another vessel's liquid (flow-in regime).
    pub flooded: bool,
    /// The container this vessel is dipped into, if any (index).
    pub dipped_into: Option<usize>,
    /// Spilled during the last step.
    pub spilling: bool,
    /// Caught particles during the last step.
    pub catching: bool,
    /// The container whose walls this vessel cuts through (its centre inside the container's
    /// cavity, its lowest point outside it, below the container's surface); such a vessel is not
    /// dipped.
    pub cuts_into: Option<usize>,
}

/// Something that happened during a step, for the event log.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// A vessel started catching particles.
    CatchStart { vessel: usize },
    /// A vessel stopped catching particles.
    CatchStop { vessel: usize },
    /// A vessel started spilling.
    SpillStart { vessel: usize },
    /// A vessel stopped spilling.
    SpillStop { vessel: usize },
    /// Liquid flowed from a container into a dipped vessel (Eq. 11–15), cc.
    FlowIn { vessel: usize, container: usize, volume: f64 },
    /// A vessel began upholding a container's level.
    UpholdBegin { vessel: usize, container: usize },
    /// A vessel stopped upholding a container's level.
    UpholdEnd { vessel: usize, container: usize },
    /// A vessel dipped into a container does not fit (its cross-section exceeds the container's).
    DoesNotFit { vessel: usize, container: usize },
    /// A vessel started to cut through a container's walls or bottom (it is larger than the
    /// container, or was pushed through it): it is not dipped while it does.
    CutsThrough { vessel: usize, container: usize },
}

/// Wall-clock time of each stage of a step, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Poses and velocities.
    pub poses: f64,
    /// Moving particles and their catch tests (one pass over the arrays).
    pub particles: f64,
    /// Applying the catches: removing the caught and drained particles, volumes, spill sources.
    pub catch: f64,
    /// Interference, uphold, flow-in.
    pub interaction: f64,
    /// Spilling.
    pub spill: f64,
    /// Faucets.
    pub emit: f64,
    /// Drain and levels.
    pub finish: f64,
}

/// One uphold solve of a step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UpholdReport {
    /// The container (index).
    pub container: usize,
    /// The vessels dipped into it (indices).
    pub dipped: Vec<usize>,
    /// The solve.
    pub solve: uphold::Solve,
}

/// What a step did: counts are for this step only.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Frame number after the step (1 for the first step).
    pub frame: u64,
    /// Time after the step, s.
    pub time: f64,
    /// Events, in order.
    pub events: Vec<Event>,
    /// Uphold solves, one per container with vessels dipped into it.
    pub upholds: Vec<UpholdReport>,
    /// Particles caught, per vessel.
    pub caught: Vec<u64>,
    /// Of those, the particles not caught through the mouth but found inside the cavity at the
    /// step's end (swept in by a moving wall, or emitted inside), per vessel.
    pub swept: Vec<u64>,
    /// Particles spilled, per vessel.
    pub spilled: Vec<u64>,
    /// Particles emitted by faucets.
    pub emitted: u64,
    /// Particles drained.
    pub drained: u64,
    /// Time per stage.
    pub timings: StageTimes,
}

/// Cumulative particle counts over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Totals {
    /// Emitted by faucets.
    pub emitted: u64,
    /// Caught by vessels.
    pub caught: u64,
    /// Spilled by vessels.
    pub spilled: u64,
    /// Drained below the drain height.
    pub drained: u64,
}

/// The whole simulated world of one session.
#[derive(Clone, Debug)]
pub struct World<'s> {
    /// The session being stepped.
    pub session: &'s Session,
    /// Options.
    pub options: Options,
    /// Frames stepped so far.
    pub frame: u64,
    /// Per vessel, in session order.
    pub vessels: Vec<VesselState>,
    /// Airborne particles.
    pub particles: Particles,
    /// Cumulative counts.
    pub totals: Totals,
    /// Σ initial volumes, cc.
    pub initial_volume: f64,
    faucet_carry: Vec<f64>,
    /// Largest squared particle speed, (cm/s)², for the catch cull of the next step.
    max_speed_sq: f64,
    /// Per vessel, the functions at its current orientation (kept while it does not turn) ...
    views: Vec<View<'s>>,
    /// Per vessel, the tables that answer its functions (`None`: exact).
    tables: Vec<Option<Arc<VesselTables>>>,
    /// Per vessel, frames where its tilt was outside its table's range (exact answered).
    pub fallbacks: Vec<u64>,
    /// ... and that orientation.
    view_keys: Vec<glam::DQuat>,
    /// Per vessel, (volume, A) at its last solved level: the slope for the next warm start.
    levels: Vec<(f64, f64)>,
    /// Vessels in catch priority order (smallest cavity first: the innermost of nested vessels).
    catch_order: Vec<usize>,
    /// Which vessel pairs are tested for interference (`None`: all), from the run's plan.
    pairs: Option<Vec<Vec<bool>>>,
}

impl<'s> World<'s> {
    /// The world at t = 0.
    pub fn new(session: &'s Session, options: Options) -> World<'s> {
        Self::with_tables(session, options, vec![None; session.vessels.len()])
    }

    /// The world at t = 0 with vessel j's functions answered by `tables[j]` (`None`: exact).
    pub fn with_tables(session: &'s Session, options: Options, tables: Vec<Option<Arc<VesselTables>>>) -> World<'s> {
        assert_eq!(tables.len(), session.vessels.len(), "one table slot per vessel");
        let mut catch_order: Vec<usize> = (0..session.vessels.len()).collect();
        catch_order.sort_by(|&a, &b| {
            session.vessels[a].vessel.cavity.volume.total_cmp(&session.vessels[b].vessel.cavity.volume).then(a.cmp(&b))
        });
        let vessels = session
            .vessels
            .iter()
            .enumerate()
            .map(|(j, sv)| {
                let pose = sv.track.at(0.0);
                let at = View::new(&sv.vessel, pose.rotation, tables[j].as_ref());
                VesselState {
                    pose,
                    prev_pose: pose,
                    velocity: [0.0; 3],
                    omega: [0.0; 3],
                    volume: sv.volume,
                    height: at.height(sv.volume),
                    max_volume: at.max_volume(),
                    displaced: 0.0,
                    overflow: pose.to_world(at.overflow_local()).to_array(),
                    flooded: false,
                    dipped_into: None,
                    spilling: false,
                    catching: false,
                    cuts_into: None,
                }
            })
            .collect();
        World {
            session,
            options,
            frame: 0,
            vessels,
            particles: Particles::default(),
            totals: Totals::default(),
            initial_volume: session.vessels.iter().map(|v| v.volume).sum(),
            faucet_carry: vec![0.0; session.faucets.len()],
            max_speed_sq: 0.0,
            views: (session.vessels.iter().zip(&tables))
                .map(|(sv, t)| View::new(&sv.vessel, sv.track.at(0.0).rotation, t.as_ref()))
                .collect(),
            fallbacks: vec![0; session.vessels.len()],
            pairs: None,
            tables,
            view_keys: session.vessels.iter().map(|sv| sv.track.at(0.0).rotation).collect(),
            levels: session.vessels.iter().map(|sv| (sv.volume, 0.0)).collect(),
            catch_order,
        }
    }

    /// Test for interference only the pairs `m[i][j]` allows (a run's plan); by default every pair.
    pub fn limit_pairs(&mut self, m: Vec<Vec<bool>>) {
        self.pairs = Some(m);
    }

    fn may_interfere(&self, i: usize, j: usize) -> bool {
        self.pairs.as_ref().is_none_or(|m| m[i][j])
    }

    /// The tables answering vessel `j`'s functions, if any.
    pub fn tables(&self, j: usize) -> Option<&Arc<VesselTables>> {
        self.tables[j].as_ref()
    }

    /// Vessel `j`'s functions at its current orientation (cached between steps while it does not turn).
    pub fn view(&self, j: usize) -> &View<'s> {
        &self.views[j]
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.frame as f64 * self.session.dt()
    }

    /// Liquid supplied so far: initial volumes plus everything the faucets emitted, cc.
    pub fn supplied(&self) -> f64 {
        self.initial_volume + self.totals.emitted as f64 / self.session.exchange_rate
    }

    /// Liquid in flight, cc.
    pub fn airborne(&self) -> f64 {
        self.particles.len() as f64 / self.session.exchange_rate
    }

    /// Liquid drained, cc.
    pub fn drained(&self) -> f64 {
        self.totals.drained as f64 / self.session.exchange_rate
    }

    /// Σ vessel volumes + airborne + drained − supplied, cc: zero up to rounding.
    pub fn conservation_error(&self) -> f64 {
        let held: f64 = self.vessels.iter().map(|v| v.volume).sum();
        held + self.airborne() + self.drained() - self.supplied()
    }

    /// Advance one step of 1/frame_rate s.
    pub fn step(&mut self) -> StepReport {
        let s = self.session;
        let dt = s.dt();
        let n = s.exchange_rate;
        let t0 = self.time();
        let t1 = (self.frame + 1) as f64 * dt;
        let nv = s.vessels.len();
        let mut report = StepReport {
            frame: self.frame + 1,
            time: t1,
            caught: vec![0; nv],
            swept: vec![0; nv],
            spilled: vec![0; nv],
            ..Default::default()
        };
        let mut clock = Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = Instant::now();
            *slot = (now - clock).as_secs_f64();
            clock = now;
        };

        // 1. Poses at t1, velocities from consecutive poses.
        for (state, sv) in self.vessels.iter_mut().zip(&s.vessels) {
            state.prev_pose = state.pose;
            state.pose = sv.track.at(t1);
            state.velocity = ((state.pose.center - state.prev_pose.center) / dt).to_array();
            state.omega = interaction::angular_velocity(state.prev_pose.rotation, state.pose.rotation, dt).to_array();
        }
        // The vessel functions at each tilt, rebuilt only for vessels whose orientation changed.
        // They are moved out of the world for the step (not copied), so what they cache during it
        // (Vm, outer heights) is kept for the next one.
        let mut views = std::mem::take(&mut self.views);
        for (j, (sv, st)) in s.vessels.iter().zip(&self.vessels).enumerate() {
            if self.view_keys[j] != st.pose.rotation {
                self.view_keys[j] = st.pose.rotation;
                views[j] = View::new(&sv.vessel, st.pose.rotation, self.tables[j].as_ref());
            }
            if views[j].fell_back() {
                self.fallbacks[j] += 1;
            }
        }
        lap(&mut report.timings.poses);

        // 2–3. Particles move ballistically, then catch (Eq. 5), in one pass over the arrays.
        // The catch test needs each path's start; it is recovered from the end exactly enough
        // for a geometric test (x₀ = x₁ − v₁·dt − ½g·dt²·ŷ). Particles not caught and below the
        // drain height are drained here too (step 7 for them; emitted ones are checked at 7).
        let drop = 0.5 * s.gravity * dt * dt;
        let max_move = self.max_speed_sq.sqrt() * dt + drop.abs();
        let sweeps: Vec<interaction::Sweep> = self
            .catch_order
            .iter()
            .map(|&j| {
                let st = &self.vessels[j];
                interaction::Sweep::new(&s.vessels[j].vessel, st.prev_pose, st.pose, max_move)
            })
            .collect();
        // Fixed chunks of the arrays, stepped in parallel (rayon) when there are many; each
        // particle's arithmetic is the same however they are scheduled, and the chunks' results
        // are merged in chunk order, so a run is bit-identical on any number of threads.
        let pass = ParticlePass {
            dt,
            drop,
            dv: s.gravity * dt,
            drain: s.drain_height,
            sweeps: &sweeps,
            order: &self.catch_order,
            session: s,
        };
        let p = &mut self.particles;
        let chunks: Vec<ChunkOut> = if p.len() >= 2 * PARALLEL_CHUNK {
            use rayon::prelude::*;
            let c = PARALLEL_CHUNK;
            (
                p.x.par_chunks_mut(c),
                p.y.par_chunks_mut(c),
                p.z.par_chunks_mut(c),
                p.vy.par_chunks_mut(c),
                p.vx.par_chunks(c),
                p.vz.par_chunks(c),
                p.skip.par_chunks(c),
            )
                .into_par_iter()
                .enumerate()
                .map(|(k, (x, y, z, vy, vx, vz, skip))| pass.run(k * c, x, y, z, vy, vx, vz, skip, nv))
                .collect()
        } else {
            vec![pass.run(0, &mut p.x, &mut p.y, &mut p.z, &mut p.vy, &p.vx, &p.vz, &p.skip, nv)]
        };
        let mut gone: Vec<usize> = Vec::new();
        let mut speed_sq: f64 = 0.0;
        for c in chunks {
            gone.extend(c.gone);
            speed_sq = speed_sq.max(c.speed_sq);
            report.drained += c.drained;
            for j in 0..nv {
                report.caught[j] += c.caught[j];
                report.swept[j] += c.swept[j];
            }
        }
        self.max_speed_sq = speed_sq;
        lap(&mut report.timings.particles);
        self.particles.swap_remove(&gone);
        // A spilled particle cannot rejoin the vessel it left until it is out of that vessel's
        // enclosing sphere: falling from F down a vertical outer wall it grazes the cavity's
        // boundary, and must not be caught back frame after frame.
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
            self.vessels[j].volume += c as f64 / n;
            self.totals.caught += c;
        }
        lap(&mut report.timings.catch);

        let moved = self.particles.len();

        // 4. Interference (Eq. 7), then uphold (Eq. 9–10) or flow-in / skim (Eq. 11–15).
        let (dipped_into, cuts) = self.find_dipped(&views);
        for (j, &c) in cuts.iter().enumerate() {
            if let Some(container) = c
                && self.vessels[j].cuts_into != c
            {
                report.events.push(Event::CutsThrough { vessel: j, container });
            }
            self.vessels[j].cuts_into = c;
        }
        self.interact(&views, &dipped_into, &mut report);
        lap(&mut report.timings.interaction);

        // 5. Spill (Eq. 16–17). Spilled and emitted particles are tested for a catch along their
        // part of the step too (at a long step they would otherwise pass a mouth unseen).
        let mut fresh_catches: Vec<(usize, interaction::Catch)> = Vec::new();
        for j in 0..nv {
            let st = &self.vessels[j];
            let vm = views[j].max_volume();
            let excess = st.volume + st.displaced - vm;
            // Whole particles only (the fraction stays for the next frame); the 1e-9 absorbs the
            // rounding of volumes that are whole numbers of particles.
            let count = if excess > 0.0 { (excess * n + 1e-9).floor() as u64 } else { 0 };
            let spilling = count > 0;
            if spilling {
                let f_local = views[j].overflow_local();
                let f = st.pose.to_world(f_local);
                let vel = DVec3::from(st.velocity) + DVec3::from(st.omega).cross(f - st.pose.center);
                let source = (s.faucets.len() + j) as u32;
                for k in 0..count {
                    let tau = (k as f64 + 0.5) / count as f64 * dt;
                    let (p, v) = advance(f, vel, tau, s.gravity);
                    match catcher(&sweeps, &self.catch_order, s, (f, vel, p), 1.0 - tau / dt, j as u32) {
                        Some(c) => fresh_catches.push(c),
                        None => self.particles.push(p, v, source, j as u32),
                    }
                }
                self.vessels[j].volume -= count as f64 / n;
                report.spilled[j] = count;
                self.totals.spilled += count;
            }
            if spilling != self.vessels[j].spilling {
                report.events.push(if spilling {
                    Event::SpillStart { vessel: j }
                } else {
                    Event::SpillStop { vessel: j }
                });
                self.vessels[j].spilling = spilling;
            }
        }
        lap(&mut report.timings.spill);

        // 6. Faucets, spread along the step.
        for (k, f) in s.faucets.iter().enumerate() {
            let (a, b) = (t0.max(f.start), t1.min(f.stop));
            if b <= a || f.rate == 0.0 {
                continue;
            }
            let count = liquid::whole_particles(f.rate * (b - a), n, &mut self.faucet_carry[k]);
            for m in 0..count {
                let emitted_at = a + (m as f64 + 0.5) / count as f64 * (b - a);
                let (p, v) = advance(f.position, f.velocity, t1 - emitted_at, s.gravity);
                let from = (emitted_at - t0) / dt;
                match catcher(&sweeps, &self.catch_order, s, (f.position, f.velocity, p), from, NO_SKIP) {
                    Some(c) => fresh_catches.push(c),
                    None => self.particles.push(p, v, k as u32, NO_SKIP),
                }
            }
            report.emitted += count;
        }
        self.totals.emitted += report.emitted;
        for &(j, how) in &fresh_catches {
            report.caught[j] += 1;
            report.swept[j] += (how == interaction::Catch::Inside) as u64;
            self.vessels[j].volume += 1.0 / n;
            self.totals.caught += 1;
        }
        for j in 0..nv {
            let now = report.caught[j] > 0;
            if now != self.vessels[j].catching {
                report.events.push(if now { Event::CatchStart { vessel: j } } else { Event::CatchStop { vessel: j } });
                self.vessels[j].catching = now;
            }
        }
        lap(&mut report.timings.emit);

        // 7. Drain what was emitted this step, then levels (Eq. 6) for the vessels that are not
        // containers of dipped ones.
        let fresh: Vec<usize> =
            (moved..self.particles.len()).filter(|&i| self.particles.y[i] < s.drain_height).collect();
        report.drained += fresh.len() as u64;
        self.particles.swap_remove(&fresh);
        for i in moved..self.particles.len() {
            self.max_speed_sq = self.max_speed_sq.max(self.particles.velocity(i).length_squared());
        }
        self.totals.drained += report.drained;
        let containers: Vec<usize> = report.upholds.iter().map(|u| u.container).collect();
        for j in 0..nv {
            let st = &mut self.vessels[j];
            let at = &views[j];
            st.max_volume = at.max_volume();
            st.overflow = st.pose.to_world(at.overflow_local()).to_array();
            if st.flooded {
                st.height = at.overflow_height();
            } else if !containers.contains(&j) {
                // Warm start one Newton step ahead of the last level, along its slope.
                let (v0, a0) = self.levels[j];
                let guess = if a0 > 0.0 { st.height + (st.volume - v0) / a0 } else { st.height };
                let solve = at.height_near(st.volume, Some(guess));
                st.height = solve.height;
                self.levels[j] = (st.volume, solve.area);
            }
        }
        lap(&mut report.timings.finish);
        self.views = views;
        self.frame += 1;
        report
    }

    /// For each vessel, the container whose liquid it is dipped into (Eq. 7 plus a containment
    /// test), and the container whose walls it cuts through instead (its centre inside the
    /// cavity, its lowest point outside).
    fn find_dipped(&self, views: &[View]) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
        let s = self.session;
        let nv = s.vessels.len();
        let mut into = vec![None; nv];
        let mut cuts = vec![None; nv];
        if nv < 2 {
            return (into, cuts);
        }
        // Each container's surface height for Eq. 7 (world, cm), solved once for all vessels.
        let surface: Vec<f64> = (0..nv)
            .map(|c| {
                let sc = &self.vessels[c];
                if sc.volume > 0.0 { sc.pose.center.y + sc.height.max(views[c].height(sc.volume)) } else { f64::NAN }
            })
            .collect();
        for j in 0..nv {
            let (vj, sj) = (&s.vessels[j].vessel, &self.vessels[j]);
            // The lowest point of vessel j's outer hull, in the world (found when first needed).
            let mut lowest: Option<DVec3> = None;
            let mut low = || {
                *lowest.get_or_insert_with(|| {
                    let up = views[j].up();
                    let x = vj.outer.vertices.iter().copied().min_by(|a, b| up.dot(*a).total_cmp(&up.dot(*b)));
                    sj.pose.to_world(x.unwrap_or_default())
                })
            };
            let mut best: Option<usize> = None;
            for c in 0..nv {
                let (vc, sc) = (&s.vessels[c].vessel, &self.vessels[c]);
                if c == j || sc.volume <= 0.0 || !self.may_interfere(j, c) {
                    continue;
                }
                // Eq. 7: C₁y − r₁ < C₂y + h₂(V₂).
                if sj.pose.center.y - vj.radius >= surface[c] {
                    continue;
                }
                let low = low();
                let local = sc.pose.to_local(low);
                if !vc.cavity_contains(local, 1e-9 * vc.radius) {
                    if cuts[j].is_none() && vc.cavity_contains(sc.pose.to_local(sj.pose.center), 0.0) {
                        cuts[j] = Some(c);
                    }
                    continue;
                }
                if low.y >= sc.pose.center.y + views[c].overflow_height().max(sc.height) {
                    continue;
                }
                // Prefer the innermost container (smallest cavity) when nested.
                if best.is_none_or(|b| vc.cavity.volume < s.vessels[b].vessel.cavity.volume) {
                    best = Some(c);
                }
            }
            into[j] = best;
        }
        // A pair dipped into each other: the larger cavity is the container.
        for j in 0..nv {
            if let Some(c) = into[j]
                && into[c] == Some(j)
            {
                let small = if s.vessels[j].vessel.cavity.volume <= s.vessels[c].vessel.cavity.volume { j } else { c };
                let big = if small == j { c } else { j };
                into[big] = None;
                into[small] = Some(big);
            }
        }
        (into, cuts)
    }

    fn interact(&mut self, views: &[View], into: &[Option<usize>], report: &mut StepReport) {
        let s = self.session;
        let nv = s.vessels.len();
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
        for c in 0..nv {
            self.vessels[c].displaced = 0.0;
            let mut dipped: Vec<usize> = (0..nv).filter(|&j| into[j] == Some(c)).collect();
            if dipped.is_empty() {
                continue;
            }
            let cy = self.vessels[c].pose.center.y;
            let rc = s.vessels[c].vessel.radius;
            let mut guess = Some(cy + self.vessels[c].height);
            let mut solve;
            let mut rounds = 0;
            loop {
                rounds += 1;
                let dips: Vec<uphold::Dipped> = dipped
                    .iter()
                    .map(|&j| uphold::Dipped { at: &views[j], center_y: self.vessels[j].pose.center.y })
                    .collect();
                solve = uphold::solve(self.options.uphold, &views[c], cy, self.vessels[c].volume, &dips, rc, guess);
                if solve.ending == uphold::Ending::DoesNotFit {
                    // Report it and leave the misfits out rather than iterate to a clamp.
                    let misfits: Vec<usize> = dipped
                        .iter()
                        .copied()
                        .filter(|&j| {
                            let (_, a) = views[j].outer_volume_and_area(solve.surface - self.vessels[j].pose.center.y);
                            a >= views[c].area(solve.surface - cy)
                        })
                        .collect();
                    let misfits = if misfits.is_empty() { dipped.clone() } else { misfits };
                    for &j in &misfits {
                        report.events.push(Event::DoesNotFit { vessel: j, container: c });
                    }
                    dipped.retain(|j| !misfits.contains(j));
                    if dipped.is_empty() || rounds > nv + 1 {
                        break;
                    }
                    continue;
                }
                // Flow-in: the level reaches a dipped vessel's overflow point (Eq. 9 fails).
                let flood = dipped
                    .iter()
                    .copied()
                    .filter(|&j| !self.vessels[j].flooded)
                    .map(|j| (j, self.vessels[j].pose.center.y + views[j].overflow_height()))
                    .filter(|&(_, fy)| solve.surface >= fy)
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                let Some((j, fy)) = flood else { break };
                if rounds > nv + 1 {
                    break;
                }
                let h2 = fy - cy;
                let (u, _) = dips.iter().fold((0.0, 0.0), |acc, d| {
                    let (v, a) = d.at.outer_volume_and_area(fy - d.center_y);
                    (acc.0 + v, acc.1 + a)
                });
                let v2 = self.vessels[c].volume;
                let avail = v2 + u - views[c].volume(h2); // Eq. 11, left side
                let room = (views[j].max_volume() - self.vessels[j].volume).max(0.0);
                let moved = if avail < room {
                    // Eq. 12–14: the container's level drops to vessel j's overflow point.
                    (v2 - (views[c].volume(h2) - u)).max(0.0)
                } else {
                    // Eq. 14–15: vessel j fills; the container's surface stays above its mouth.
                    self.vessels[j].flooded = true;
                    room
                };
                let moved = moved.min(v2);
                self.vessels[c].volume -= moved;
                self.vessels[j].volume += moved;
                if moved > 0.0 {
                    report.events.push(Event::FlowIn { vessel: j, container: c, volume: moved });
                }
                if avail < room {
                    // Level sits at vessel j's mouth: solve again with the new volumes next round,
                    // which lands exactly there.
                    guess = Some(fy);
                    self.vessels[j].flooded = false;
                    let dips2: Vec<uphold::Dipped> = dipped
                        .iter()
                        .map(|&k| uphold::Dipped { at: &views[k], center_y: self.vessels[k].pose.center.y })
                        .collect();
                    solve =
                        uphold::solve(self.options.uphold, &views[c], cy, self.vessels[c].volume, &dips2, rc, guess);
                    break;
                }
            }
            for &j in &dipped {
                let fy = self.vessels[j].pose.center.y + views[j].overflow_height();
                if solve.surface < fy - 1e-9 * rc {
                    self.vessels[j].flooded = false;
                }
            }
            if !dipped.is_empty() && solve.ending != uphold::Ending::DoesNotFit {
                self.vessels[c].height = solve.surface - cy;
                self.vessels[c].displaced = solve.displaced;
            } else {
                self.vessels[c].height = views[c].height(self.vessels[c].volume);
            }
            report.upholds.push(UpholdReport { container: c, dipped, solve });
        }
    }

    /// Step `frames` frames, calling `each` after every step (e.g. to log it), and keep what
    /// reports and checks read: per-frame state, events, solver figures, non-finite values.
    pub fn trace<E>(
        &mut self,
        frames: u64,
        mut each: impl FnMut(&World, &StepReport) -> Result<(), E>,
    ) -> Result<Trace, E> {
        let mut run = Trace { worst_conservation: self.conservation_error().abs(), ..Default::default() };
        let start = Instant::now();
        for _ in 0..frames {
            let report = self.step();
            each(self, &report)?;
            run.worst_conservation = run.worst_conservation.max(self.conservation_error().abs());
            run.non_finite += self.non_finite();
            run.states.push(self.vessels.iter().map(|v| (v.volume, v.height)).collect());
            run.regimes.push(self.vessels.iter().map(|v| (v.dipped_into, v.flooded)).collect());
            run.airborne.push(self.particles.len());
            run.peak_airborne = run.peak_airborne.max(self.particles.len());
            let mut solves = Vec::new();
            for u in &report.upholds {
                let its = u.solve.iterates.len();
                if u.solve.method == uphold::Method::Newton {
                    run.newton_iterations = run.newton_iterations.max(its);
                }
                let residual = u.solve.iterates.last().map_or(0.0, |i| i.residual);
                solves.push((u.container, its, u.solve.ending, u.solve.surface, residual));
            }
            run.upholds.push(solves);
            run.spilled.push(report.spilled);
            run.caught.push(report.caught);
            run.swept.push(report.swept);
            run.events.push(report.events);
        }
        run.ms = start.elapsed().as_secs_f64() * 1e3;
        run.totals = self.totals;
        run.hash = self.state_hash();
        run.max_volumes = self.vessels.iter().map(|v| v.max_volume).collect();
        Ok(run)
    }

    /// Non-finite numbers in the state (volumes, levels, overflow points, particle positions).
    pub fn non_finite(&self) -> u64 {
        let mut bad = 0u64;
        for v in &self.vessels {
            for x in [v.volume, v.height, v.max_volume, v.displaced].into_iter().chain(v.overflow) {
                bad += !x.is_finite() as u64;
            }
        }
        let p = &self.particles;
        for axis in [&p.x, &p.y, &p.z] {
            if !axis.iter().all(|x| x.is_finite()) {
                bad += axis.iter().filter(|x| !x.is_finite()).count() as u64;
            }
        }
        bad
    }

    /// A hash of the whole state (bit patterns of every number), for determinism checks.
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for b in x.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.frame);
        for v in &self.vessels {
            for x in [v.volume, v.height, v.max_volume, v.displaced] {
                eat(x.to_bits());
            }
        }
        let p = &self.particles;
        for col in [&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz] {
            for x in col.iter() {
                eat(x.to_bits());
            }
        }
        for x in p.source.iter() {
            eat(*x as u64);
        }
        for x in [self.totals.emitted, self.totals.caught, self.totals.spilled, self.totals.drained] {
            eat(x);
        }
        h
    }
}

/// One uphold solve: (container, iterations, ending, surface world cm, last residual cc).
pub type SolveFacts = (usize, usize, uphold::Ending, f64, f64);

/// A whole run, frame by frame, as reports and checks read it (plain data, no logging).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Per frame (after each step), each vessel's (volume cc, level cm).
    pub states: Vec<Vec<(f64, f64)>>,
    /// Per frame, particles in flight.
    pub airborne: Vec<usize>,
    /// Per frame, particles spilled per vessel.
    pub spilled: Vec<Vec<u64>>,
    /// Per frame, particles caught per vessel.
    pub caught: Vec<Vec<u64>>,
    /// Per frame, of those, particles swept in by a moving wall (not through the mouth).
    pub swept: Vec<Vec<u64>>,
    /// Per frame, the events.
    pub events: Vec<Vec<Event>>,
    /// Per frame, the uphold solves.
    pub upholds: Vec<Vec<SolveFacts>>,
    /// Per frame, each vessel's (dipped into, flooded).
    pub regimes: Vec<Vec<(Option<usize>, bool)>>,
    /// Worst conservation error, cc.
    pub worst_conservation: f64,
    /// Most solver iterations in a frame.
    pub newton_iterations: usize,
    /// Non-finite values seen.
    pub non_finite: u64,
    /// Totals at the end.
    pub totals: Totals,
    /// Most particles in flight.
    pub peak_airborne: usize,
    /// The state hash at the end.
    pub hash: u64,
    /// Max volume per vessel at the end, cc.
    pub max_volumes: Vec<f64>,
    /// Wall time of the stepping, ms.
    pub ms: f64,
}

/// State after `tau` s of free flight from `p` with velocity `v` under gravity `g` (−y).
/// Particles per chunk of the parallel particle pass (fixed, so results never depend on threads).
pub const PARALLEL_CHUNK: usize = 32_768;

/// What one chunk of the particle pass found: indices (global) of particles that left, per
/// vessel catches (and of those, wall sweeps), drained count, and the fastest speed² kept.
struct ChunkOut {
    gone: Vec<usize>,
    caught: Vec<u64>,
    swept: Vec<u64>,
    drained: u64,
    speed_sq: f64,
}

/// The step's particle pass: move ballistically, then catch (Eq. 5) or drain.
struct ParticlePass<'a> {
    dt: f64,
    drop: f64,
    dv: f64,
    drain: f64,
    sweeps: &'a [interaction::Sweep],
    order: &'a [usize],
    session: &'a Session,
}

impl ParticlePass<'_> {
    /// One chunk of the arrays, starting at particle `base`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        base: usize,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
        vy: &mut [f64],
        vx: &[f64],
        vz: &[f64],
        skip: &[u32],
        nv: usize,
    ) -> ChunkOut {
        let (dt, drop, dv) = (self.dt, self.drop, self.dv);
        let mut out = ChunkOut { gone: Vec::new(), caught: vec![0; nv], swept: vec![0; nv], drained: 0, speed_sq: 0.0 };
        for i in 0..x.len() {
            x[i] += vx[i] * dt;
            y[i] += vy[i] * dt - drop;
            vy[i] -= dv;
            z[i] += vz[i] * dt;
            let (x1, v1) = (DVec3::new(x[i], y[i], z[i]), DVec3::new(vx[i], vy[i], vz[i]));
            if !self.sweeps.iter().all(|sw| sw.out_of_reach(x1)) {
                let x0 = x1 - v1 * dt - DVec3::Y * drop;
                let v0 = v1 + DVec3::Y * dv;
                let hit = catcher(self.sweeps, self.order, self.session, (x0, v0, x1), 0.0, skip[i]);
                if let Some((j, how)) = hit {
                    out.caught[j] += 1;
                    out.swept[j] += (how == interaction::Catch::Inside) as u64;
                    out.gone.push(base + i);
                    continue;
                }
            }
            if y[i] < self.drain {
                out.drained += 1;
                out.gone.push(base + i);
                continue;
            }
            out.speed_sq = out.speed_sq.max(v1.length_squared());
        }
        out
    }
}

/// The vessel (index, other than `skip`) that catches a particle on its path this step, and how:
/// `path` is (where and how fast it started, where it ends), `from` the fraction of the step at
/// which it started (0 for one in flight since the step began, later for one emitted during it).
fn catcher(
    sweeps: &[interaction::Sweep],
    order: &[usize],
    s: &Session,
    path: (DVec3, DVec3, DVec3),
    from: f64,
    skip: u32,
) -> Option<(usize, interaction::Catch)> {
    let (x0, v0, x1) = path;
    order.iter().enumerate().find_map(|(k, &j)| {
        if j as u32 == skip {
            return None;
        }
        sweeps[k].catches(&s.vessels[j].vessel, x0, v0, x1, from, s.dt(), s.gravity).map(|c| (j, c))
    })
}

fn advance(p: DVec3, v: DVec3, tau: f64, g: f64) -> (DVec3, DVec3) {
    (p + v * tau - DVec3::Y * (0.5 * g * tau * tau), v - DVec3::Y * (g * tau))
}
