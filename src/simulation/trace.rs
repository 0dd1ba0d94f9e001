//! [`Trace`]: a whole run kept frame by frame, the observer reports and checks read.

use super::{Event, Observer, Ran, StepReport, Totals, World};
use crate::interaction::uphold;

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
    /// Per frame, each vessel's bodies (compound vessels; empty for convex ones).
    pub bodies: Vec<Vec<Vec<crate::vessel::pockets::Body>>>,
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

impl Trace {
    /// An empty trace of a run starting from `world`.
    pub fn new(world: &World) -> Trace {
        Trace { worst_conservation: world.conservation_error().abs(), ..Default::default() }
    }

    /// Close the trace at the end of the run: totals, hash, Vm and the loop's time.
    pub fn finish(&mut self, world: &World, ran: &Ran) {
        self.ms = ran.seconds * 1e3;
        self.totals = world.totals;
        self.hash = world.state_hash();
        self.max_volumes = world.vessels.iter().map(|v| v.max_volume).collect();
    }
}

impl<E> Observer<E> for Trace {
    fn after_step(&mut self, world: &World, report: &StepReport) -> Result<(), E> {
        self.worst_conservation = self.worst_conservation.max(world.conservation_error().abs());
        self.non_finite += world.non_finite();
        self.states.push(world.vessels.iter().map(|v| (v.volume, v.height)).collect());
        self.regimes.push(world.vessels.iter().map(|v| (v.dipped_into, v.flooded)).collect());
        self.airborne.push(world.particles.len());
        self.peak_airborne = self.peak_airborne.max(world.particles.len());
        let mut solves = Vec::new();
        for u in &report.upholds {
            let its = u.solve.iterates.len();
            if u.solve.method == uphold::Method::Newton {
                self.newton_iterations = self.newton_iterations.max(its);
            }
            let residual = u.solve.iterates.last().map_or(0.0, |i| i.residual);
            solves.push((u.container, its, u.solve.ending, u.solve.surface, residual));
        }
        self.upholds.push(solves);
        self.spilled.push(report.spilled.clone());
        self.caught.push(report.caught.clone());
        self.swept.push(report.swept.clone());
        self.events.push(report.events.clone());
        self.bodies.push(world.vessels.iter().map(|v| v.bodies.clone()).collect());
        Ok(())
    }
}
