//! The one stepping loop, [`World::run`], and what it hands each step to: [`Observer`]s, with
//! no-op defaults (as rapier's pipeline takes its hooks and event handlers).

use std::time::Instant;

use super::{StepReport, World};

/// What an observer says before a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Take the step.
    Go,
    /// End the run here, before the step (Ctrl-C).
    Stop,
}

/// Something that watches a run: the recorder, the trace, the summary, the progress bar,
/// Ctrl-C, a test's hook. Every method has a no-op default. `E` is what ends a run early: each
/// observer's own error converts into it (the recorder's, a `LogError`, into the program's
/// `decant::Error`); an observer that cannot fail takes any `E`.
pub trait Observer<E = std::convert::Infallible> {
    /// Before each step: [`Flow::Stop`] ends the run there.
    fn before_step(&mut self, _world: &World) -> Flow {
        Flow::Go
    }

    /// After each step, with what it did; an error ends the run.
    fn after_step(&mut self, _world: &World, _report: &StepReport) -> Result<(), E> {
        Ok(())
    }
}

/// How a run went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ran {
    /// Frames asked for.
    pub requested: u64,
    /// Frames stepped.
    pub stepped: u64,
    /// An observer stopped the run early.
    pub interrupted: bool,
    /// Wall time of the loop, s.
    pub seconds: f64,
}

/// Several observers as one, in order (to add observers to a caller's list).
pub struct Each<'a, 'b, E>(pub &'a mut [&'b mut dyn Observer<E>]);

impl<E> Observer<E> for Each<'_, '_, E> {
    fn before_step(&mut self, world: &World) -> Flow {
        if self.0.iter_mut().any(|o| o.before_step(world) == Flow::Stop) { Flow::Stop } else { Flow::Go }
    }

    fn after_step(&mut self, world: &World, report: &StepReport) -> Result<(), E> {
        self.0.iter_mut().try_for_each(|o| o.after_step(world, report))
    }
}

impl World<'_> {
    /// Step `frames` frames, handing each step to `observers` in order.
    pub fn run<E>(&mut self, frames: u64, observers: &mut [&mut dyn Observer<E>]) -> Result<Ran, E> {
        let start = Instant::now();
        let mut ran = Ran { requested: frames, ..Ran::default() };
        for _ in 0..frames {
            if observers.iter_mut().any(|o| o.before_step(self) == Flow::Stop) {
                ran.interrupted = true;
                break;
            }
            let report = self.step();
            debug_assert!(
                self.conservation_error().abs() <= 1e-9 * self.supplied().max(1.0),
                "frame {}: conservation error {} cc",
                report.frame,
                self.conservation_error()
            );
            ran.stepped += 1;
            for o in observers.iter_mut() {
                o.after_step(self, &report)?;
            }
        }
        ran.seconds = start.elapsed().as_secs_f64();
        Ok(ran)
    }
}
