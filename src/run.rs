//! A run of a session, as every command makes one: [`prepare`] (the plan, the tables it asks
//! for, the world limited to the plan's interfering pairs, and the recorder), then
//! [`Prepared::run`] through the one stepping loop ([`World::run`]) with the observers a
//! command wants: the [`Summary`], a [`Progress`] bar, [`Interrupt`] (Ctrl-C), a test's hook.

use std::io::IsTerminal;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::error::Error;
use crate::interaction::uphold;
use crate::logging::bundle::Bundle;
use crate::logging::{Level, Recorder, Sink};
use crate::plan::Plan;
use crate::plan::choice::{self, Choice};
use crate::session::Session;
use crate::simulation::{Each, Flow, Observer, Options, Ran, StageTimes, StepReport, Trace, World};

/// How a run is set up.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Frames to step.
    pub frames: u64,
    /// The uphold solver.
    pub uphold: uphold::Method,
    /// How the vessel functions are chosen.
    pub choice: Choice,
    /// Turn the plan off: every pair tested, every stream logged (`--no-plan`).
    pub everything: bool,
    /// The catch tests' broad phase (`--no-broad-phase` turns it off, to measure it).
    pub broad_phase: bool,
    /// Certify the hull tables' stated bound from the geometry, cells split in quarters up to
    /// this many times (`--certify`; [`crate::tables::certify`]); `None`: as the plan says.
    pub certify: Option<u32>,
}

impl Setup {
    /// The plan of `session` this set-up makes: its choice of functions, and `certify` on every
    /// hull table (what the run builds and `--plan` prints).
    pub fn plan(&self, session: &Session) -> Plan {
        let mut plan = Plan::make(session, self.frames, &self.choice, self.everything);
        if let Some(depth) = self.certify {
            for f in plan.functions.iter_mut().filter(|f| f.method == crate::tables::Method::HullLut) {
                f.certify = Some(depth);
            }
        }
        plan
    }

    /// `frames` frames with the defaults of `decant run`: Newton, functions by the cost model,
    /// the plan on.
    pub fn frames(frames: u64) -> Setup {
        Setup {
            frames,
            uphold: uphold::Method::Newton,
            choice: Choice::Auto(None),
            everything: false,
            broad_phase: true,
            certify: None,
        }
    }
}

/// Where and how a run is recorded.
#[derive(Clone, Debug)]
pub struct Record {
    /// Where the recording goes.
    pub sink: Sink,
    /// The command line that made it (kept in the bundle).
    pub command: Vec<String>,
    /// The recording's name in the viewer (default: the session's).
    pub name: Option<String>,
    /// What it draws and holds beyond the plan: the particle budget, the liquid solids, the
    /// file's footer.
    pub drawing: crate::logging::Drawing,
}

impl Record {
    /// A recording into `sink` made by `command`, named after the session, drawn as
    /// [`crate::logging::Drawing::default`] says.
    pub fn to(sink: Sink, command: Vec<String>) -> Record {
        Record { sink, command, name: None, drawing: crate::logging::Drawing::default() }
    }
}

/// A run ready to step.
pub struct Prepared<'s> {
    /// The session.
    pub session: &'s Session,
    /// How it was set up.
    pub setup: Setup,
    /// Its plan.
    pub plan: Plan,
    /// The world at t = 0, with the plan's tables and interfering pairs.
    pub world: World<'s>,
    /// Time to build the tables, ms.
    pub build_ms: f64,
    /// The recording, if the run is recorded.
    pub recorder: Option<Recorder>,
}

/// Plan `session` as `setup` says, build the plan's tables, make the world and limit it to the
/// plan's interfering pairs.
pub fn prepare<'s>(session: &'s Session, setup: &Setup) -> Result<Prepared<'s>, Error> {
    let plan = setup.plan(session);
    let start = Instant::now();
    let tables = choice::build(session, &plan.functions)?;
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut world =
        World::with_tables(session, Options { uphold: setup.uphold, broad_phase: setup.broad_phase }, tables);
    world.limit_pairs(plan.pair_matrix(session.vessels.len()));
    Ok(Prepared { session, setup: setup.clone(), plan, world, build_ms, recorder: None })
}

impl<'s> Prepared<'s> {
    /// Record the run from the world's current state on: open the recording, with the bundle
    /// that reproduces it.
    pub fn record(&mut self, record: &Record) -> Result<(), Error> {
        let mut bundle = Bundle::of(self.session, record.command.clone(), self.setup.frames, self.setup.uphold)?;
        bundle.functions = self.plan.functions.clone();
        bundle.everything = self.setup.everything;
        let name = record.name.as_deref().unwrap_or(&self.session.name);
        let r = Recorder::open(&record.sink, self.session, name, &self.world, &bundle, &self.plan, record.drawing)?;
        self.recorder = Some(r);
        Ok(())
    }

    /// [`prepare`], then [`Prepared::record`] when `record` is given.
    pub fn new(session: &'s Session, setup: &Setup, record: Option<&Record>) -> Result<Prepared<'s>, Error> {
        let mut p = prepare(session, setup)?;
        if let Some(r) = record {
            p.record(r)?;
        }
        Ok(p)
    }

    /// Back to t = 0 for another run with the same plan and tables (not recorded).
    pub fn restart(&mut self) {
        self.world = self.world.restart();
        self.recorder = None;
    }

    /// [`Prepared::run`] keeping the [`Trace`] (what reports and checks read), with `others`
    /// watching too.
    pub fn trace(&mut self, others: &mut [&mut dyn Observer<Error>]) -> Result<Trace, Error> {
        let mut trace = Trace::new(&self.world);
        let ran = self.run(&mut [&mut trace, &mut Each(others)])?;
        trace.finish(&self.world, &ran);
        Ok(trace)
    }

    /// Step the setup's frames with `observers` watching (after the recorder, if any). The
    /// recording is finished however the run ends: interrupted (a warning line says at which
    /// frame), failed, or panicked mid-way (an error line says where and why), so it stays
    /// readable up to the failure.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer<Error>]) -> Result<Ran, Error> {
        let frames = self.setup.frames;
        let (world, recorder) = (&mut self.world, &mut self.recorder);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let mut each = Each(observers);
            match recorder.as_mut() {
                Some(r) => world.run(frames, &mut [r, &mut each]),
                None => world.run(frames, &mut [&mut each]),
            }
        }));
        let failed = match outcome {
            Ok(Ok(ran)) => {
                if let Some(r) = &self.recorder {
                    if ran.interrupted {
                        r.event(Level::Warn, &interrupted(&ran))?;
                    }
                    r.finish()?;
                }
                return Ok(ran);
            }
            Ok(Err(e)) => (format!("run failed at frame {}: {e}", self.world.frame), e),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown".into());
                let msg = format!("internal error at frame {}: {what}", self.world.frame + 1);
                (msg.clone(), Error::Other(msg))
            }
        };
        if let Some(r) = &self.recorder {
            let _ = r.event(Level::Error, &failed.0);
            let _ = r.finish();
        }
        Err(failed.1)
    }
}

/// "interrupted at frame 140 512 of 1 000 000".
pub fn interrupted(ran: &Ran) -> String {
    format!("interrupted at frame {} of {}", grouped(ran.stepped), grouped(ran.requested))
}

/// `1000000` as `1 000 000`.
pub fn grouped(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// What a whole run measured, gathered step by step (plain data; the CLI prints it).
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Worst |conservation error| over all frames, cc.
    pub worst_conservation_error: f64,
    /// Frames on which an uphold solve ran.
    pub uphold_frames: u64,
    /// Most iterations of one uphold solve.
    pub uphold_iterations_max: usize,
    /// Total uphold iterations.
    pub uphold_iterations_total: u64,
    /// Events, as JSON lines with their frame.
    pub events: Vec<(u64, String)>,
    /// Summed stage times, s.
    pub stages: StageTimes,
}

impl Summary {
    /// An empty summary of a run starting from `world`.
    pub fn new(world: &World) -> Summary {
        Summary { worst_conservation_error: world.conservation_error().abs(), ..Default::default() }
    }
}

impl<E> Observer<E> for Summary {
    fn after_step(&mut self, world: &World, report: &StepReport) -> Result<(), E> {
        self.worst_conservation_error = self.worst_conservation_error.max(world.conservation_error().abs());
        if !report.upholds.is_empty() {
            self.uphold_frames += 1;
        }
        for u in &report.upholds {
            self.uphold_iterations_max = self.uphold_iterations_max.max(u.solve.iterates.len());
            self.uphold_iterations_total += u.solve.iterates.len() as u64;
        }
        for e in &report.events {
            self.events.push((report.frame, serde_json::to_string(e).unwrap_or_default()));
        }
        let (t, s) = (&report.timings, &mut self.stages);
        s.poses += t.poses;
        s.particles += t.particles;
        s.catch += t.catch;
        s.interaction += t.interaction;
        s.spill += t.spill;
        s.emit += t.emit;
        s.finish += t.finish;
        Ok(())
    }
}

/// A progress bar on standard error, for long runs on a terminal.
pub struct Progress(Option<indicatif::ProgressBar>);

impl Progress {
    /// A bar for `frames` frames when there are at least 2000 and standard error is a terminal.
    pub fn new(frames: u64) -> Progress {
        Progress((frames >= 2000 && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(frames);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {pos}/{len} frames {wide_bar} {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        }))
    }

    /// A spinner saying `message` while a long step runs (a table's build), when standard error
    /// is a terminal; cleared when dropped.
    pub fn spinner(message: String) -> Progress {
        Progress(std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new_spinner().with_message(message);
            bar.enable_steady_tick(std::time::Duration::from_millis(120));
            bar
        }))
    }
}

impl<E> Observer<E> for Progress {
    fn after_step(&mut self, _: &World, _: &StepReport) -> Result<(), E> {
        if let Some(bar) = &self.0 {
            bar.inc(1);
        }
        Ok(())
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.0.take() {
            bar.finish_and_clear();
        }
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Ctrl-C stops the run at the next frame boundary, so the recording is finished.
pub struct Interrupt;

impl Interrupt {
    /// Catch Ctrl-C from now on (the handler is installed once per process).
    pub fn catch() -> Interrupt {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
        });
        Interrupt
    }
}

impl<E> Observer<E> for Interrupt {
    fn before_step(&mut self, _: &World) -> Flow {
        if INTERRUPTED.load(Ordering::SeqCst) { Flow::Stop } else { Flow::Go }
    }
}
