//! The stability suite: named extreme cases, each a small session kept in
//! `recordings/stability/` or a direct check of the vessel functions, with the invariants it
//! must keep and the figures it reports (`decant check stability`; the tests run it too).

mod cases;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::Error;
use crate::logging::{self, Level, MemoryRecording, Sink};
use crate::plan::choice::Choice;
use crate::run::{Prepared, Record, Setup};
use crate::session::Session;
use crate::simulation::Options;
use crate::tables::{Method, Steps};

/// How the suite runs.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Fewer frames and coarser tables where a case allows it (the test suite's setting).
    pub quick: bool,
    /// Keep a recording of every case (for `--save`).
    pub record: bool,
    /// The repository root: cases read `recordings/stability/` and `vessels/` under it.
    pub root: PathBuf,
    /// Every vessel of every case with this outflow instead of its own (`--weir`: the weir
    /// model on every spilling vessel; the cases' own checks assume the instant spill).
    pub outflow: Option<crate::interaction::weir::Outflow>,
}

/// One invariant of a case and whether it held.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Check {
    /// What must hold.
    pub what: String,
    /// Whether it held.
    pub pass: bool,
    /// The numbers behind it.
    pub detail: String,
}

/// What one case found.
#[derive(Debug, serde::Serialize)]
pub struct Outcome {
    /// Case name.
    pub name: String,
    /// What it stresses.
    pub stresses: String,
    /// The outcome it expects.
    pub expected: String,
    /// Every invariant held.
    pub pass: bool,
    /// The invariants checked.
    pub checks: Vec<Check>,
    /// Worst |supplied − held − airborne − drained| over every frame of every run, cc.
    pub worst_conservation_error: f64,
    /// Most uphold solver iterations in any frame (Newton unless a figure says otherwise).
    pub solver_iterations: usize,
    /// Per table method, the worst |ΔV| of any vessel in any frame against the exact run, cc.
    pub worst_dv: BTreeMap<String, f64>,
    /// Non-finite numbers seen in the state (volumes, levels, particle positions).
    pub non_finite: u64,
    /// Case-specific figures.
    pub figures: BTreeMap<String, f64>,
    /// Wall time of the case, ms.
    pub ms: f64,
    /// Recordings of the case (with `Settings::record`).
    #[serde(skip)]
    pub recordings: Vec<MemoryRecording>,
}

impl Outcome {
    /// Record whether `what` held, with the numbers behind it.
    pub fn check(&mut self, what: &str, pass: bool, detail: impl Into<String>) {
        self.checks.push(Check { what: what.into(), pass, detail: detail.into() });
    }

    /// Note a figure.
    pub fn figure(&mut self, name: &str, value: f64) {
        self.figures.insert(name.into(), value);
    }

    /// Fold a run's accounting into the case's figures.
    pub(crate) fn absorb(&mut self, run: &SessionRun) {
        self.worst_conservation_error = self.worst_conservation_error.max(run.worst_conservation);
        self.solver_iterations = self.solver_iterations.max(run.newton_iterations);
        self.non_finite += run.non_finite;
    }
}

/// A case of the suite.
pub struct Case {
    /// Short name (`decant check stability --case NAME`).
    pub name: &'static str,
    /// What it stresses.
    pub stresses: &'static str,
    /// The outcome it expects.
    pub expected: &'static str,
    run: fn(&Ctx, &mut Outcome) -> Result<(), Error>,
}

/// Every case, in the order.
pub fn suite() -> Vec<Case> {
    cases::all()
}

/// Run the cases named in `only` (all when empty), in order.
pub fn run(settings: &Settings, only: &[String]) -> Result<Vec<Outcome>, Error> {
    let all = suite();
    for name in only {
        if !all.iter().any(|c| c.name == name) {
            let names: Vec<&str> = all.iter().map(|c| c.name).collect();
            return Err(crate::InputError::new(
                None,
                "--case",
                format!("there is no case `{name}`"),
                format!("give one of: {}", names.join(", ")),
            )
            .into());
        }
    }
    let dir = settings.root.join("recordings/stability");
    if !dir.is_dir() {
        return Err(crate::InputError::new(
            Some(&dir),
            "",
            "the stability cases are not here",
            "run from the repository root, or pass --root DIR (the folder holding recordings/ and vessels/)",
        )
        .into());
    }
    let ctx = Ctx { settings: settings.clone(), dir };
    let mut out = Vec::new();
    for case in all.iter().filter(|c| only.is_empty() || only.iter().any(|n| n == c.name)) {
        eprintln!("case {} ...", case.name);
        let mut o = Outcome {
            name: case.name.into(),
            stresses: case.stresses.into(),
            expected: case.expected.into(),
            pass: false,
            checks: Vec::new(),
            worst_conservation_error: 0.0,
            solver_iterations: 0,
            worst_dv: BTreeMap::new(),
            non_finite: 0,
            figures: BTreeMap::new(),
            ms: 0.0,
            recordings: Vec::new(),
        };
        let start = Instant::now();
        if let Err(e) = (case.run)(&ctx, &mut o) {
            o.check("the case runs", false, e.to_string());
        }
        o.check("no NaN or infinity in the state", o.non_finite == 0, format!("{} non-finite values", o.non_finite));
        o.pass = o.checks.iter().all(|c| c.pass);
        o.ms = start.elapsed().as_secs_f64() * 1e3;
        out.push(o);
    }
    Ok(out)
}

/// What the cases share: settings and where their files are.
pub(crate) struct Ctx {
    settings: Settings,
    dir: PathBuf,
}

/// A session run as the cases see it.
pub(crate) type SessionRun = crate::simulation::Trace;

impl Ctx {
    /// Whether the suite runs with its fast settings.
    pub fn quick(&self) -> bool {
        self.settings.quick
    }

    /// Load `recordings/stability/{name}.json`.
    pub fn session(&self, name: &str) -> Result<Session, Error> {
        Ok(self.with_outflow(crate::session::file::load(&self.dir.join(format!("{name}.json")))?))
    }

    /// `s` with [`Settings::outflow`] on every vessel, if set.
    fn with_outflow(&self, mut s: Session) -> Session {
        if let Some(o) = self.settings.outflow {
            s.vessels.iter_mut().for_each(|v| v.outflow = o);
        }
        s
    }

    /// Load a shipped session, `recordings/{name}.json`.
    pub fn shipped_session(&self, name: &str) -> Result<Session, Error> {
        Ok(self.with_outflow(crate::session::file::load(
            &self.settings.root.join("recordings").join(format!("{name}.json")),
        )?))
    }

    /// Load a vessel file under `vessels/`.
    pub fn vessel(&self, rel: &str) -> Result<crate::Vessel, Error> {
        Ok(crate::vessel::file::load(&self.settings.root.join("vessels").join(rel))?.vessel)
    }

    /// Table steps for the comparisons: coarse when quick, else the run's own default.
    pub fn steps(&self) -> Option<Steps> {
        self.quick().then_some(Steps { dtheta: 10.0, dphi: 10.0, dh: 4.0 })
    }

    /// Run `session` exactly for `frames` frames (recorded as `label` when the suite records).
    pub fn run(
        &self,
        o: &mut Outcome,
        session: &Session,
        frames: u64,
        options: Options,
        label: &str,
    ) -> Result<SessionRun, Error> {
        let run = run_session(session, &exact(frames, options), self.settings.record.then_some(label), o)?;
        o.absorb(&run);
        Ok(run)
    }

    /// Run `session` with each table method and note the worst |ΔV| against `exact`.
    pub fn compare_tables(&self, o: &mut Outcome, session: &Session, exact: &SessionRun) -> Result<(), Error> {
        let frames = exact.states.len() as u64;
        for method in [Method::PaperLut, Method::HullLut] {
            let setup = Setup { choice: Choice::Forced(method, self.steps()), ..Setup::frames(frames) };
            let run = run_session(session, &setup, None, o)?;
            o.absorb(&run);
            let mut worst: f64 = 0.0;
            for (a, b) in run.states.iter().zip(&exact.states) {
                for (x, y) in a.iter().zip(b) {
                    worst = worst.max((x.0 - y.0).abs());
                }
            }
            o.worst_dv.insert(method.name().into(), worst);
        }
        Ok(())
    }
}

/// `frames` exact frames with `options`.
fn exact(frames: u64, options: Options) -> Setup {
    Setup { uphold: options.uphold, choice: Choice::Forced(Method::Exact, None), ..Setup::frames(frames) }
}

/// Step `session` as `setup` says (the same plan as `decant run` makes: its pairs and its
/// streams), recorded as `record` when given, and gather what the cases check.
fn run_session(session: &Session, setup: &Setup, record: Option<&str>, o: &mut Outcome) -> Result<SessionRun, Error> {
    let record = record.map(|label| {
        let command = vec!["decant".into(), "check".into(), "stability".into(), "--case".into(), o.name.clone()];
        // The recording is named after the case and the run, so the viewer lists them apart.
        Record { name: Some(format!("{}: {label}", o.name)), ..Record::to(Sink::Memory, command) }
    });
    let mut run = Prepared::new(session, setup, record.as_ref())?;
    if let (Some(r), Some(label)) = (&run.recorder, record.as_ref().and_then(|r| r.name.as_ref())) {
        r.event(Level::Info, &format!("stability case {label}"))?;
    }
    let trace = run.trace(&mut [])?;
    if let Some(m) = run.recorder.take().and_then(|r| r.into_memory()) {
        o.recordings.push(m);
    }
    Ok(trace)
}

/// Log the outcome's checks into its first recording's event log, or into a recording of their
/// own for a case that recorded nothing else.
pub fn finish_recordings(o: &mut Outcome) -> Result<(), Error> {
    let about = format!("# stability case {}\n\nStresses: {}\n\nExpected: {}\n", o.name, o.stresses, o.expected);
    let log = logging::CaseLog::new(&format!("{} (checks)", o.name), &about)?;
    for c in &o.checks {
        let level = if c.pass { Level::Info } else { Level::Error };
        log.text(level, &format!("{} {}: {}", if c.pass { "PASS" } else { "FAIL" }, c.what, c.detail))?;
    }
    o.recordings.push(log.finish()?);
    Ok(())
}

/// Save every case's recordings into one `.rrd` file.
pub fn save(path: &Path, outcomes: &mut [Outcome]) -> Result<(), Error> {
    let mut all = Vec::new();
    for o in outcomes.iter_mut() {
        finish_recordings(o)?;
        all.append(&mut o.recordings);
    }
    Ok(logging::save_recordings(path, &all)?)
}
