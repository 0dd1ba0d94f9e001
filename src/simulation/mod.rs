//! The model of the paper, one step at a time, with exact volume accounting.
//!
//! [`World::step`] follows the paper's order: poses, particles, catch (Eq. 5), interference and
//! uphold or flow-in (Eq. 7–15), spill (Eq. 16–17), faucets, drain. It returns plain data (a
//! [`StepReport`]); nothing here knows about Rerun. [`World::run`] is the one loop every command
//! steps through, handing each step to its [`Observer`]s (the recorder, the trace, the summary,
//! the progress bar, Ctrl-C). Where the paper is ambiguous, what decant does is written down in
//! `src/interaction/README.md`.

mod compound;
mod observer;
mod particles;
mod step;
mod surface_normal;
mod trace;

use std::sync::Arc;

use serde::Serialize;

pub use observer::{Each, Flow, Observer, Ran};
pub use particles::PARALLEL_CHUNK;
pub use trace::{SolveFacts, Trace};

use crate::interaction::uphold;
use crate::particles::Particles;
use crate::pose::Pose;
use crate::session::Session;
use crate::tables::{VesselTables, View};

/// Options of a run.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The uphold solver.
    pub uphold: uphold::Method,
    /// Catch tests through the broad phase (`interaction::broad`); off only to measure and test
    /// that it changes nothing.
    pub broad_phase: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { uphold: uphold::Method::Newton, broad_phase: true }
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
    /// A compound vessel's bodies of liquid (levels along up in its frame, relative to C): then
    /// `volume` is their sum plus what is due to spill, and `height` the highest body's level.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<crate::vessel::pockets::Body>,
    /// A compound container's upheld body this step: (its index in `bodies`, the upheld surface
    /// relative to C, cm); the body's own `level` is that of its liquid alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upheld: Option<(usize, f64)>,
    /// The acceleration of C from the pose stream, cm/s² (a swinging or quasi-static surface).
    pub acceleration: [f64; 3],
    /// The free surface's normal (world, unit): world up for a level surface; then `height` is
    /// along it.
    pub normal: [f64; 3],
    /// A weir vessel's head over its overflow point after the step, cm (along the normal; 0 for
    /// the instant spill, which holds none).
    pub head: f64,
    /// What left over the lip this step, cc/s (a weir's before it is rounded to whole
    /// particles; the instant spill's particles).
    pub outflow_rate: f64,
}

impl VesselState {
    /// The level its free surface stands at (relative to C, along the normal): the level, and a
    /// weir's head above F.
    pub fn surface_level(&self) -> f64 {
        self.height + self.head
    }

    /// Whether it has a free surface: it holds liquid and is not flooded.
    pub fn has_surface(&self) -> bool {
        self.volume > 0.0 && !self.flooded
    }
}

/// Something that happened during a step, for the event log.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// A vessel started catching particles.
    CatchStart {
        /// The vessel (index).
        vessel: usize,
    },
    /// A vessel stopped catching particles.
    CatchStop {
        /// The vessel (index).
        vessel: usize,
    },
    /// A vessel started spilling.
    SpillStart {
        /// The vessel (index).
        vessel: usize,
    },
    /// A vessel stopped spilling.
    SpillStop {
        /// The vessel (index).
        vessel: usize,
    },
    /// Liquid flowed from a container into a dipped vessel (Eq. 11–15), cc.
    FlowIn {
        /// The vessel (index).
        vessel: usize,
        /// The container (index).
        container: usize,
        /// Volume moved, cc.
        volume: f64,
    },
    /// A vessel began upholding a container's level.
    UpholdBegin {
        /// The vessel (index).
        vessel: usize,
        /// The container (index).
        container: usize,
    },
    /// A vessel stopped upholding a container's level.
    UpholdEnd {
        /// The vessel (index).
        vessel: usize,
        /// The container (index).
        container: usize,
    },
    /// A vessel dipped into a container does not fit (its cross-section exceeds the container's).
    DoesNotFit {
        /// The vessel (index).
        vessel: usize,
        /// The container (index).
        container: usize,
    },
    /// A body of liquid formed in a compound vessel where none was (the first catch, or an
    /// overflow at a saddle into an empty basin).
    BodyForms {
        /// The vessel (index).
        vessel: usize,
        /// The body's lowest part (index).
        part: usize,
    },
    /// Bodies of a compound vessel met and became one.
    BodiesMerge {
        /// The vessel (index).
        vessel: usize,
        /// The merged body's lowest part (index).
        part: usize,
    },
    /// A body of a compound vessel became several (a turn lifted a ridge through it).
    BodySplits {
        /// The vessel (index).
        vessel: usize,
        /// The body's lowest part before (index).
        part: usize,
    },
    /// A body of a compound vessel is gone (spilled, or run into another).
    BodyEmpties {
        /// The vessel (index).
        vessel: usize,
        /// Its lowest part (index).
        part: usize,
    },
    /// A vessel's liquid is in free fall (g − a ≈ 0): its surface keeps its last normal.
    FreeFall {
        /// The vessel (index).
        vessel: usize,
    },
    /// A sample of a vessel's pose recording jumps off its neighbours' trend (a glitch): it is
    /// left out of the acceleration the surface feels.
    PoseGlitch {
        /// The vessel (index).
        vessel: usize,
        /// The sample's time, s.
        time: f64,
        /// How far off, cm.
        jump_cm: f64,
    },
    /// A vessel started spilling because its surface swings with its motion: with a level
    /// surface at the same orientation it would not spill.
    SpillBySwing {
        /// The vessel (index).
        vessel: usize,
    },
    /// A vessel started to cut through a container's walls or bottom (it is larger than the
    /// container, or was pushed through it): it is not dipped while it does.
    CutsThrough {
        /// The vessel (index).
        vessel: usize,
        /// The container (index).
        container: usize,
    },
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
    /// The container's volume the solve held, cc (a container that catches particles later in
    /// the step is solved again with what it then holds).
    pub volume: f64,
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

/// What the step keeps of one vessel from frame to frame, besides its observed [`VesselState`].
#[derive(Clone, Debug)]
struct Kept {
    /// The tables that answer its functions (`None`: exact).
    tables: Option<Arc<VesselTables>>,
    /// Frames where its tilt was outside its table's range (exact answered).
    fallbacks: u64,
    /// The orientation and surface normal its view is for.
    view_key: (glam::DQuat, glam::DVec3),
    /// The rate of its swinging surface normal (world, 1/s).
    normal_rate: glam::DVec3,
    /// Whether its liquid is in free fall.
    free_fall: bool,
    /// Where along its tied rim the next spilled particle leaves (a level mouth).
    spill_cursor: usize,
    /// With a weir, where along its wetted rim's flow the next frame's particles start (a share
    /// in [0, 1), turned a golden step each frame).
    weir_phase: f64,
    /// With a weir, the fraction of a particle its outflow is owed (carried).
    weir_carry: f64,
    /// With a swinging surface and a recorded pose stream, its glitches (sample, cm): left out of
    /// the acceleration, and reported when passed.
    glitches: Vec<(usize, f64)>,
    /// (volume, A) at its last solved level: the slope for the next warm start.
    level: (f64, f64),
    /// A compound vessel's liquid that reached its mouth and is to leave as whole particles
    /// (counted in its volume until it does), cc.
    due: f64,
    /// A compound container's part the first vessel dipped into it stood in at its last uphold
    /// (where a pocket the surface leaves behind lets go of the rest when the dip ends).
    dip_part: Option<usize>,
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
    /// Per vessel, the functions at its current orientation (kept while it does not turn): every
    /// stage reads them while the world changes, so the step holds them apart from the rest.
    views: Vec<View<'s>>,
    /// Per vessel, what the step keeps of it from frame to frame besides its observed state.
    kept: Vec<Kept>,
    /// Vessels in catch priority order (smallest cavity first: the innermost of nested vessels).
    catch_order: Vec<usize>,
    /// Which vessel pairs are tested for interference (`None`: all), from the run's plan.
    pairs: Option<Vec<Vec<bool>>>,
    /// The same as lists: per vessel, its partners (ascending).
    partners: Option<Vec<Vec<usize>>>,
    /// Per vessel, the vessels dipped into it (ascending): `vessels[k].dipped_into` turned
    /// round, set with it by the step, so that asking each vessel for its guests is not a pass
    /// over every vessel (at 1 000 cups, a million checks a frame).
    guests: Vec<Vec<usize>>,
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
            session.vessels[a].vessel.capacity().total_cmp(&session.vessels[b].vessel.capacity()).then(a.cmp(&b))
        });
        let mut due = vec![0.0; session.vessels.len()];
        let normals: Vec<glam::DVec3> = session.vessels.iter().map(|sv| initial_normal(session, sv)).collect();
        let views: Vec<View<'s>> = (session.vessels.iter().zip(&tables).zip(&normals))
            .map(|((sv, t), n)| View::along(&sv.vessel, sv.track.at(0.0).rotation, *n, t.as_ref()))
            .collect();
        let vessels = session
            .vessels
            .iter()
            .enumerate()
            .map(|(j, sv)| {
                let pose = sv.track.at(0.0);
                let at = &views[j];
                let acceleration = match sv.surface {
                    crate::swing::SurfaceMode::Level => [0.0; 3],
                    _ => crate::swing::acceleration(&sv.track, 0.0, session.dt(), sv.smoothing_s).to_array(),
                };
                if let Some(c) = sv.vessel.compound() {
                    // Along the surface normal (world up for a level surface).
                    let up = pose.rotation.inverse() * normals[j];
                    let lut = compound::part_table(&tables[j]);
                    let (bodies, spilled) = compound::filled(c, up, sv.volume, lut);
                    let (height, max_volume, f) = compound::summary(c, up, &bodies, lut);
                    due[j] = spilled;
                    return VesselState {
                        pose,
                        prev_pose: pose,
                        velocity: [0.0; 3],
                        omega: [0.0; 3],
                        volume: sv.volume,
                        height,
                        max_volume,
                        displaced: 0.0,
                        overflow: pose.to_world(f).to_array(),
                        flooded: false,
                        dipped_into: None,
                        spilling: false,
                        catching: false,
                        cuts_into: None,
                        bodies,
                        upheld: None,
                        acceleration,
                        normal: normals[j].to_array(),
                        head: 0.0,
                        outflow_rate: 0.0,
                    };
                }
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
                    bodies: Vec::new(),
                    upheld: None,
                    acceleration,
                    normal: normals[j].to_array(),
                    head: 0.0,
                    outflow_rate: 0.0,
                }
            })
            .collect();
        let kept = (session.vessels.iter().zip(tables).zip(&normals).zip(due))
            .map(|(((sv, tables), n), due)| Kept {
                tables,
                fallbacks: 0,
                view_key: (sv.track.at(0.0).rotation, *n),
                normal_rate: glam::DVec3::ZERO,
                free_fall: false,
                spill_cursor: 0,
                weir_phase: 0.0,
                weir_carry: 0.0,
                glitches: match sv.surface {
                    crate::swing::SurfaceMode::Level => Vec::new(),
                    _ => crate::swing::glitches(&sv.track, sv.smoothing_s),
                },
                level: (sv.volume, 0.0),
                due,
                dip_part: None,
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
            views,
            pairs: None,
            partners: None,
            guests: vec![Vec::new(); session.vessels.len()],
            kept,
            catch_order,
        }
    }

    /// The same world back at t = 0: the same session, options, tables and pairs.
    pub fn restart(&self) -> World<'s> {
        let mut w =
            World::with_tables(self.session, self.options, self.kept.iter().map(|k| k.tables.clone()).collect());
        w.pairs = self.pairs.clone();
        w.partners = self.partners.clone();
        w
    }

    /// Test for interference only the pairs `m[i][j]` allows (a run's plan); by default every pair.
    pub fn limit_pairs(&mut self, m: Vec<Vec<bool>>) {
        self.partners = Some(m.iter().map(|row| (0..row.len()).filter(|&c| row[c]).collect()).collect());
        self.pairs = Some(m);
    }

    /// Per vessel, the vessels the plan pairs it with (ascending), if the plan limits them.
    pub(super) fn partners(&self) -> Option<&[Vec<usize>]> {
        self.partners.as_deref()
    }

    /// Whether vessel `j` is tested for being dipped into container `c`: the plan allows the pair.
    fn may_interfere(&self, j: usize, c: usize) -> bool {
        self.pairs.as_ref().is_none_or(|m| m[j][c])
    }

    /// The tables answering vessel `j`'s functions, if any.
    pub fn tables(&self, j: usize) -> Option<&Arc<VesselTables>> {
        self.kept[j].tables.as_ref()
    }

    /// Frames where vessel `j`'s tilt was outside its table's range (answered exactly).
    pub fn fallbacks(&self, j: usize) -> u64 {
        self.kept[j].fallbacks
    }

    /// The vessels dipped into vessel `c`, with their indices, in index order.
    pub fn dipped_into(&self, c: usize) -> impl Iterator<Item = (usize, &VesselState)> + '_ {
        self.guests[c].iter().map(|&k| (k, &self.vessels[k]))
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
            if v.normal != [0.0, 1.0, 0.0] {
                for x in v.normal {
                    eat(x.to_bits());
                }
            }
            for b in &v.bodies {
                for x in [b.level, b.volume] {
                    eat(x.to_bits());
                }
                for &k in &b.parts {
                    eat(k as u64);
                }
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

/// A vessel's surface normal at t = 0: world up for a level surface (or in free fall), else
/// perpendicular to g − a at the first pose (a swinging surface starts at rest there).
fn initial_normal(session: &Session, sv: &crate::session::SessionVessel) -> glam::DVec3 {
    match sv.surface {
        crate::swing::SurfaceMode::Level => crate::tilt::UP,
        _ => {
            let a = crate::swing::acceleration(&sv.track, 0.0, session.dt(), sv.smoothing_s);
            crate::swing::target(a, session.gravity).unwrap_or(crate::tilt::UP)
        }
    }
}
