//! Benchmarks as plain data: each returns medians measured in the same run as its baseline.
//! Implementation of `decant bench`, not part of the library API.

use std::hint::black_box;
use std::time::Instant;

use glam::DVec3;

use crate::plan::choice::Choice;
use crate::rng::SplitMix64;
use crate::run::{Prepared, Record, Setup, prepare};
use crate::session::Session;
use crate::simulation::{Observer, StepReport, World};
use crate::tilt::Tilt;
use crate::vessel::Vessel;

/// How long to measure: batches × calls per batch.
#[derive(Clone, Copy, Debug)]
pub struct Effort {
    /// Timed batches; the median over them is reported.
    pub batches: usize,
    /// Calls per batch (each on a different fixed-seed sample).
    pub calls: usize,
}

impl Effort {
    /// The default: 31 batches of 2 000 calls.
    pub const FULL: Effort = Effort { batches: 31, calls: 2000 };
    /// A quick pass for smoke tests: 5 batches of 200 calls.
    pub const QUICK: Effort = Effort { batches: 5, calls: 200 };
}

/// Exact vessel-function speed on one vessel (ns are medians over batches).
#[derive(Clone, Debug, serde::Serialize)]
pub struct GeometryBench {
    /// Vessel name.
    pub vessel: String,
    /// Triangles of the cavity hull.
    pub triangles: usize,
    /// Planar faces of the cavity hull.
    pub faces: usize,
    /// v(θ, φ, H) at a new tilt per call (tilt set-up included), ns.
    pub v_ns: f64,
    /// v(H) at a tilt already set up (one clipping pass), ns.
    pub v_same_tilt_ns: f64,
    /// Baseline: one pass over the same triangles summing whole tetrahedra (no clipping), ns.
    pub baseline_ns: f64,
    /// `v_same_tilt_ns / baseline_ns`.
    pub v_vs_baseline: f64,
    /// h(V) warm-started from a level 1% of r away, ns.
    pub h_warm_ns: f64,
    /// Mean v evaluations per warm-started h.
    pub h_warm_evaluations: f64,
    /// Mean v evaluations per h started cold (mid-height).
    pub h_cold_evaluations: f64,
}

/// This process's peak resident memory so far, MB (`VmHWM`; `None` where /proc is not there).
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = status.lines().find(|l| l.starts_with("VmHWM:"))?.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn time_batches(effort: Effort, mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut per_call = Vec::with_capacity(effort.batches);
    for _ in 0..effort.batches {
        let start = Instant::now();
        let mut acc = 0.0;
        for i in 0..effort.calls {
            acc += f(i);
        }
        black_box(acc);
        per_call.push(start.elapsed().as_nanos() as f64 / effort.calls as f64);
    }
    median(per_call)
}

/// Measure the exact functions on `vessel` with fixed-seed tilts (|θ|, |φ| ≤ 60°) and levels.
pub fn geometry(vessel: &Vessel, effort: Effort) -> GeometryBench {
    let mut rng = SplitMix64::new(2);
    let samples: Vec<(Tilt, f64, f64)> = (0..effort.calls)
        .map(|_| {
            let tilt = Tilt::from_degrees(rng.range(-60.0, 60.0), rng.range(-60.0, 60.0));
            let at = vessel.at(tilt);
            let h = rng.range(at.bottom(), at.overflow_height());
            (tilt, h, at.volume(h))
        })
        .collect();
    let views: Vec<_> = samples.iter().map(|s| vessel.at(s.0)).collect();
    let v_ns = time_batches(effort, |i| vessel.at(samples[i].0).volume(black_box(samples[i].1)));
    let v_same_tilt_ns = time_batches(effort, |i| views[i].volume(black_box(samples[i].1)));
    let cavity = &vessel.cavity;
    let baseline_ns = time_batches(effort, |i| {
        let o = black_box(samples[i].1) * views[i].up();
        let mut six = 0.0;
        for t in &cavity.triangles {
            let [a, b, c] = t.map(|k| cavity.vertices[k as usize] - o);
            six += a.dot(b.cross(c));
        }
        six
    });
    let nearby = 0.01 * vessel.radius;
    let h_warm_ns =
        time_batches(effort, |i| views[i].height_near(black_box(samples[i].2), Some(samples[i].1 + nearby)).height);
    let evals = |guess: &dyn Fn(usize) -> Option<f64>| {
        let total: u32 = (0..samples.len()).map(|i| views[i].height_near(samples[i].2, guess(i)).evaluations).sum();
        total as f64 / samples.len() as f64
    };
    GeometryBench {
        vessel: vessel.name.clone(),
        triangles: cavity.triangles.len(),
        faces: vessel.faces,
        v_ns,
        v_same_tilt_ns,
        baseline_ns,
        v_vs_baseline: v_same_tilt_ns / baseline_ns,
        h_warm_ns,
        h_warm_evaluations: evals(&|i| Some(samples[i].1 + nearby)),
        h_cold_evaluations: evals(&|_| None),
    }
}

/// Frames per second of a whole session without logging (median over repetitions).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SessionBench {
    /// Session name.
    pub session: String,
    /// Frames per run.
    pub frames: u64,
    /// Most particles in flight at once.
    pub peak_particles: usize,
    /// Median frames per second.
    pub fps: f64,
    /// Median ms per frame.
    pub ms_per_frame: f64,
}

/// A session's whole frames with the functions the run chooses, and with every vessel exact and
/// with every vessel's hull tables (per part for compound vessels), bare, medians.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MethodFrames {
    /// Session name.
    pub session: String,
    /// Frames per run.
    pub frames: u64,
    /// Most particles in flight at once.
    pub peak_particles: usize,
    /// ms per frame, the functions chosen.
    pub ms_per_frame: f64,
    /// ms per frame, every vessel exact.
    pub ms_per_frame_exact: f64,
    /// ms per frame, every vessel's hull tables.
    pub ms_per_frame_hull_lut: f64,
}

/// [`MethodFrames`] of `session`.
pub fn method_frames(session: &Session, reps: usize) -> Result<MethodFrames, crate::Error> {
    let exact = session_fps_method(session, reps, crate::tables::Method::Exact)?;
    let tables = session_fps_method(session, reps, crate::tables::Method::HullLut)?;
    let auto = session_fps(session, reps)?;
    Ok(MethodFrames {
        session: auto.session,
        frames: auto.frames,
        peak_particles: auto.peak_particles,
        ms_per_frame: auto.ms_per_frame,
        ms_per_frame_exact: exact.ms_per_frame,
        ms_per_frame_hull_lut: tables.ms_per_frame,
    })
}

/// The most particles in flight after any step.
struct Peak(usize);

impl<E> Observer<E> for Peak {
    fn after_step(&mut self, world: &World, _: &StepReport) -> Result<(), E> {
        self.0 = self.0.max(world.particles.len());
        Ok(())
    }
}

/// An observer timed: the wall time of each of its `after_step` calls, s.
struct Timed<'a>(&'a mut dyn Observer<crate::Error>, Vec<f64>);

impl Observer<crate::Error> for Timed<'_> {
    fn after_step(&mut self, world: &World, report: &StepReport) -> Result<(), crate::Error> {
        let t = Instant::now();
        self.0.after_step(world, report)?;
        self.1.push(t.elapsed().as_secs_f64());
        Ok(())
    }
}

/// Run `session` `reps` times as `decant run --no-log` does and report the median speed.
pub fn session_fps(session: &Session, reps: usize) -> Result<SessionBench, crate::Error> {
    session_fps_with(session, reps, true)
}

/// [`session_fps`] with the catch tests' broad phase on or off.
pub fn session_fps_with(session: &Session, reps: usize, broad_phase: bool) -> Result<SessionBench, crate::Error> {
    session_fps_by(session, reps, &Setup { broad_phase, ..Setup::frames(session.frames) })
}

/// [`session_fps`] with every vessel's functions `method` (tables built before the clock starts).
pub fn session_fps_method(
    session: &Session,
    reps: usize,
    method: crate::tables::Method,
) -> Result<SessionBench, crate::Error> {
    let choice = crate::plan::choice::Choice::Forced(method, None);
    session_fps_by(session, reps, &Setup { choice, ..Setup::frames(session.frames) })
}

fn session_fps_by(session: &Session, reps: usize, setup: &Setup) -> Result<SessionBench, crate::Error> {
    let mut secs = Vec::new();
    let mut peak = Peak(0);
    let mut run = prepare(session, setup)?;
    for _ in 0..reps.max(1) {
        run.restart();
        secs.push(run.run(&mut [&mut peak])?.seconds);
    }
    let s = median(secs);
    Ok(SessionBench {
        session: session.name.clone(),
        frames: session.frames,
        peak_particles: peak.0,
        fps: session.frames as f64 / s,
        ms_per_frame: s * 1e3 / session.frames as f64,
    })
}

/// Particle stepping at scale, next to a plain copy of the same arrays (ns per particle, medians).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ParticleBench {
    /// Particles in flight.
    pub particles: usize,
    /// Baseline: copying the particle arrays (positions, velocities, source, skip) once, ns.
    pub memcpy_ns: f64,
    /// The ballistic move alone, ns.
    pub move_ns: f64,
    /// A whole world step (move, catch tests against the session's vessels, drain), ns.
    pub world_step_ns: f64,
    /// `move_ns / memcpy_ns`.
    pub move_vs_memcpy: f64,
    /// `world_step_ns / memcpy_ns`.
    pub world_step_vs_memcpy: f64,
}

/// `session` prepared as `decant run` does, with `count` particles spread over a 60 cm cube
/// above its first vessel.
fn crowded<'s>(session: &'s Session, count: usize, frames: u64) -> Result<Prepared<'s>, crate::Error> {
    let mut rng = SplitMix64::new(3);
    let mut run = prepare(session, &Setup::frames(frames))?;
    let base = session.vessels.first().map(|v| v.track.at(0.0).center).unwrap_or_default();
    for _ in 0..count {
        let p = base + DVec3::new(rng.range(-30.0, 30.0), rng.range(5.0, 65.0), rng.range(-30.0, 30.0));
        let v = DVec3::new(rng.range(-10.0, 10.0), rng.range(-50.0, 50.0), rng.range(-10.0, 10.0));
        run.world.particles.push(p, v, 0, crate::particles::NO_SKIP);
    }
    Ok(run)
}

/// Logging a crowded world to a file: per frame, with the particle budget and with every
/// particle drawn (medians over the frames).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ParticleLogBench {
    /// Particles in flight.
    pub particles: usize,
    /// Frames logged.
    pub frames: u64,
    /// The budget (particles drawn per frame).
    pub budget: usize,
    /// Logging one frame within the budget, ms (median).
    pub ms_per_frame_budget: f64,
    /// Bytes per frame within the budget.
    pub bytes_per_frame_budget: f64,
    /// Logging one frame with every particle drawn, ms (median).
    pub ms_per_frame_all: f64,
    /// Bytes per frame with every particle drawn.
    pub bytes_per_frame_all: f64,
}

/// Step and log `frames` frames of `session` crowded with `count` particles, with the default
/// particle budget and with every particle drawn.
pub fn particle_logging(session: &Session, count: usize, frames: u64) -> Result<ParticleLogBench, crate::Error> {
    use crate::logging::{PARTICLE_BUDGET, Sink};
    let path = std::env::temp_dir().join(format!("decant-particles-{}.rrd", std::process::id()));
    let mut out = [(0.0, 0.0); 2];
    for (k, budget) in [PARTICLE_BUDGET, count.max(1)].into_iter().enumerate() {
        let mut run = crowded(session, count, frames)?;
        let mut record = Record::to(Sink::File(path.clone()), bench_command());
        record.drawing.particle_budget = budget;
        run.record(&record)?;
        let (secs, _) = timed_recorder(&mut run)?;
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) as f64;
        out[k] = (median(secs) * 1e3, bytes / frames.max(1) as f64);
    }
    let _ = std::fs::remove_file(&path);
    Ok(ParticleLogBench {
        particles: count,
        frames,
        budget: PARTICLE_BUDGET,
        ms_per_frame_budget: out[0].0,
        bytes_per_frame_budget: out[0].1,
        ms_per_frame_all: out[1].0,
        bytes_per_frame_all: out[1].1,
    })
}

/// Measure with `count` particles spread over a 60 cm cube above `session`'s first vessel.
pub fn particles(session: &Session, count: usize, reps: usize) -> Result<ParticleBench, crate::Error> {
    let world = crowded(session, count, 1)?.world;
    let per = |secs: Vec<f64>| median(secs) * 1e9 / count as f64;
    let src = world.particles.clone();
    let mut dst = src.clone();
    let memcpy_ns = per((0..reps)
        .map(|_| {
            let start = Instant::now();
            dst.copy_from(&src);
            black_box(&dst);
            start.elapsed().as_secs_f64()
        })
        .collect());
    let dt = session.dt();
    let move_ns = per((0..reps)
        .map(|_| {
            let start = Instant::now();
            dst.step(dt, session.gravity);
            black_box(&dst);
            start.elapsed().as_secs_f64()
        })
        .collect());
    let mut w = world.clone();
    let world_step_ns = per((0..reps)
        .map(|_| {
            // Same start every time, in the same (already touched) memory.
            w.particles.copy_from(&world.particles);
            w.frame = world.frame;
            let start = Instant::now();
            let ran = w.run::<std::convert::Infallible>(1, &mut []);
            black_box((&w.particles, ran.is_ok()));
            start.elapsed().as_secs_f64()
        })
        .collect());
    Ok(ParticleBench {
        particles: count,
        memcpy_ns,
        move_ns,
        world_step_ns,
        move_vs_memcpy: move_ns / memcpy_ns,
        world_step_vs_memcpy: world_step_ns / memcpy_ns,
    })
}

/// Frames the paper scene is stepped for the logging measurement ([`logged_fps`]): its own 336
/// are a tenth of a second bare, where opening and finishing a file are most of the run; 20 000
/// are the reference run of the logging aims (1.5× bare).
pub const LOGGED_FRAMES: u64 = 20_000;

/// The same session with logging to a `.rrd` file, next to the bare run measured in the same call.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LoggedBench {
    /// Frames stepped (at least [`LOGGED_FRAMES`]; past its last key a pose holds).
    pub frames: u64,
    /// Median frames per second without logging.
    pub fps_bare: f64,
    /// Median frames per second logging to a file.
    pub fps_logged: f64,
    /// `fps_bare / fps_logged`: what logging costs.
    pub logging_cost: f64,
    /// Size of the recording per frame, bytes.
    pub bytes_per_frame: f64,
    /// Opening the recording and logging the static scene, ms (median).
    pub open_ms: f64,
    /// Inside the per-frame logging calls, all frames together, ms (median).
    pub frames_ms: f64,
    /// Finishing (flushing, footer), ms (median).
    pub finish_ms: f64,
    /// Median frames per second logged without the liquid solids (`world/vessels/{id}/liquid`).
    pub fps_logged_without_body: f64,
    /// `fps_logged_without_body / fps_logged`: what drawing the liquid as a solid costs the
    /// logged run (aim: at most 1.2).
    pub liquid_body_cost: f64,
    /// What the liquid solids add per frame: µs (median logged run with them less without,
    /// over the frames) and bytes of recording.
    pub liquid_body_us_per_frame: f64,
    /// Recording bytes per frame added by the liquid solids.
    pub liquid_body_bytes_per_frame: f64,
    /// The same scene and frames run as a user runs it, each run its own process
    /// ([`logged_process`]; `None` until measured).
    pub process: Option<ProcessLogged>,
}

/// A session run by `decant run --frames N` in its own process, bare (`--no-log`) and saving
/// its recording (`--save`), alternating, medians: what logging costs a user's run (loading,
/// choosing the functions and exiting included), as the logging aims were first measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ProcessLogged {
    /// Frames stepped.
    pub frames: u64,
    /// Wall seconds of the bare process (median).
    pub bare_s: f64,
    /// Wall seconds of the process saving its recording (median).
    pub logged_s: f64,
    /// `logged_s / bare_s` (aim: at most 1.5).
    pub ratio: f64,
}

/// [`ProcessLogged`] for the session file `session` stepped `frames` frames, `reps` runs of each.
pub fn logged_process(session: &std::path::Path, frames: u64, reps: usize) -> Result<ProcessLogged, crate::Error> {
    let rrd = std::env::temp_dir().join(format!("decant-bench-process-{}.rrd", std::process::id()));
    let (frames_arg, rrd_arg) = (frames.to_string(), rrd.to_string_lossy().to_string());
    let (mut bare, mut logged) = (Vec::new(), Vec::new());
    let result = (|| -> Result<(), crate::Error> {
        for _ in 0..reps.max(1) {
            bare.push(child_run(session, &["--frames", &frames_arg, "--no-log"])?.0);
            logged.push(child_run(session, &["--frames", &frames_arg, "--save", &rrd_arg])?.0);
        }
        Ok(())
    })();
    let _ = std::fs::remove_file(&rrd);
    result?;
    let (bare_s, logged_s) = (median(bare), median(logged));
    Ok(ProcessLogged { frames, bare_s, logged_s, ratio: logged_s / bare_s })
}

/// Run `session` `reps` times bare and `reps` times logged to a temporary file.
pub fn logged_fps(session: &Session, reps: usize) -> Result<LoggedBench, crate::Error> {
    use crate::logging::Sink;
    let long = Session { frames: session.frames.max(LOGGED_FRAMES), ..session.clone() };
    let session = &long;
    let bare = session_fps(session, reps)?.fps;
    let path = std::env::temp_dir().join(format!("decant-bench-{}.rrd", std::process::id()));
    let with_body = Record::to(Sink::File(path.clone()), bench_command());
    let mut without_body = with_body.clone();
    without_body.drawing.liquid_body = false;
    let (mut secs, mut secs_without) = (Vec::new(), Vec::new());
    let mut parts = Vec::new();
    let (mut bytes, mut bytes_without) = (0.0, 0.0);
    let mut run = prepare(session, &Setup::frames(session.frames))?;
    // With and without the liquid solids in turn, so that drifts of the machine fall on both.
    for _ in 0..reps.max(1) {
        for (record, with) in [(&with_body, true), (&without_body, false)] {
            run.restart();
            let start = Instant::now();
            run.record(record)?;
            let opened = start.elapsed().as_secs_f64();
            let (frames, finishing) = timed_recorder(&mut run)?;
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) as f64;
            if with {
                secs.push(start.elapsed().as_secs_f64());
                parts.push((opened, frames.iter().sum(), finishing));
                bytes = size;
            } else {
                secs_without.push(start.elapsed().as_secs_f64());
                bytes_without = size;
            }
        }
    }
    let _ = std::fs::remove_file(&path);
    let (t_with, t_without) = (median(secs), median(secs_without));
    let logged = session.frames as f64 / t_with;
    let ms = |k: usize| median(parts.iter().map(|p: &(f64, f64, f64)| [p.0, p.1, p.2][k] * 1e3).collect());
    Ok(LoggedBench {
        frames: session.frames,
        fps_bare: bare,
        fps_logged: logged,
        logging_cost: bare / logged,
        bytes_per_frame: bytes / session.frames as f64,
        open_ms: ms(0),
        frames_ms: ms(1),
        finish_ms: ms(2),
        fps_logged_without_body: session.frames as f64 / t_without,
        liquid_body_cost: t_with / t_without,
        liquid_body_us_per_frame: (t_with - t_without) * 1e6 / session.frames as f64,
        liquid_body_bytes_per_frame: (bytes - bytes_without) / session.frames as f64,
        process: None,
    })
}

/// The command line a bench's recordings are made by.
fn bench_command() -> Vec<String> {
    vec!["decant".into(), "bench".into()]
}

/// Step `run` with its recorder timed: the seconds of each frame's logging, and of finishing
/// (flush and footer).
fn timed_recorder(run: &mut Prepared) -> Result<(Vec<f64>, f64), crate::Error> {
    let mut rec = run.recorder.take().expect("the run is recorded");
    let mut timed = Timed(&mut rec, Vec::new());
    run.run(&mut [&mut timed])?;
    let frames = timed.1;
    let t = Instant::now();
    rec.finish()?;
    drop(rec);
    Ok((frames, t.elapsed().as_secs_f64()))
}

/// One row of the accuracy report: a way of evaluating v and h, its cost and its error against exact.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AccuracyRow {
    /// Vessel name.
    pub vessel: String,
    /// `exact`, or the table kind with its steps.
    pub method: String,
    /// Build time, ms.
    pub build_ms: f64,
    /// Memory, bytes.
    pub bytes: usize,
    /// Median ns per v query at a new tilt (the tilt's set-up included).
    pub v_ns: f64,
    /// Median ns per h query at a new tilt.
    pub h_ns: f64,
    /// Median ns per v query through a simulation view set up once at the tilt (the table's cell
    /// and F located, stiff cells answered by the view's own exact functions), as a frame does.
    pub v_ns_view: f64,
    /// Median ns per h query through such a view.
    pub h_ns_view: f64,
    /// Worst |ΔV| against exact, cc.
    pub worst_dv: f64,
    /// Mean |ΔV| against exact, cc.
    pub mean_dv: f64,
    /// Worst |ΔV| relative to the cavity's volume.
    pub worst_dv_relative: f64,
    /// Worst |ΔH| of h against exact, cm.
    pub worst_dh: f64,
    /// The table's own stated bound on |ΔV|, cc (0 for exact).
    pub stated_bound: f64,
    /// Fraction of tilt cells the table answers by exact evaluation (1 for exact).
    pub exact_cells: f64,
}

/// Fixed-seed sample of (tilt, level, exact volume, exact level of a volume) over all tilts.
fn accuracy_samples(vessel: &Vessel, n: usize) -> Vec<(Tilt, f64, f64, f64, f64)> {
    let mut rng = SplitMix64::new(5);
    (0..n)
        .map(|_| {
            let tilt = Tilt::from_degrees(rng.range(-90.0, 90.0), rng.range(-180.0, 180.0));
            let at = vessel.at(tilt);
            let h = rng.range(at.bottom(), at.overflow_height());
            let vol = rng.range(0.0, at.max_volume());
            (tilt, h, at.volume(h), vol, at.height(vol))
        })
        .collect()
}

/// A table to measure.
#[derive(Clone, Copy, Debug)]
pub enum TableSpec {
    /// The paper's trilinear table.
    Paper(crate::tables::PaperLutSpec),
    /// The depth-indexed Hermite table.
    Depth(crate::tables::DepthLutSpec),
    /// The closed hull's Hermite table, clamped at the exact overflow point.
    Hull(crate::tables::HullLutSpec),
}

/// Exact evaluation and each table in `specs`, on `vessel`.
pub fn accuracy(vessel: &Vessel, specs: &[TableSpec], effort: Effort) -> Vec<AccuracyRow> {
    let samples = accuracy_samples(vessel, effort.calls);
    let n = samples.len();
    let total = vessel.cavity.volume;
    let rotations: Vec<_> = samples.iter().map(|s| crate::tilt::rotation(s.0, 0.0)).collect();
    let view_ns = |tables: Option<&std::sync::Arc<crate::tables::VesselTables>>| {
        let views: Vec<_> = rotations.iter().map(|&q| crate::tables::View::new(vessel, q, tables)).collect();
        (
            time_batches(effort, |i| views[i % n].volume(black_box(samples[i % n].1))),
            time_batches(effort, |i| views[i % n].height(black_box(samples[i % n].3))),
        )
    };
    let (v_ns_view, h_ns_view) = view_ns(None);
    let mut rows = vec![AccuracyRow {
        vessel: vessel.name.clone(),
        method: "exact".into(),
        build_ms: 0.0,
        bytes: 0,
        v_ns: time_batches(effort, |i| vessel.at(samples[i % n].0).volume(black_box(samples[i % n].1))),
        h_ns: time_batches(effort, |i| vessel.at(samples[i % n].0).height(black_box(samples[i % n].3))),
        v_ns_view,
        h_ns_view,
        worst_dv: 0.0,
        mean_dv: 0.0,
        worst_dv_relative: 0.0,
        worst_dh: 0.0,
        stated_bound: 0.0,
        exact_cells: 1.0,
    }];
    for spec in specs {
        let start = Instant::now();
        let built: Result<Box<dyn crate::tables::Table>, crate::tables::TableError> = match *spec {
            TableSpec::Paper(p) => crate::tables::PaperLut::build(vessel, p).map(|t| Box::new(t) as _),
            TableSpec::Depth(d) => crate::tables::DepthLut::build(vessel, d).map(|t| Box::new(t) as _),
            TableSpec::Hull(d) => {
                crate::tables::HullLut::build(vessel, d, crate::tables::TiltRange::ALL).map(|t| Box::new(t) as _)
            }
        };
        let Ok(table) = built else { continue };
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        let (v, h) = (|t, x| table.volume(t, x), |t, x| table.height(t, x));
        let (v_ns, h_ns) = (
            time_batches(effort, |i| v(samples[i % n].0, black_box(samples[i % n].1))),
            time_batches(effort, |i| h(samples[i % n].0, black_box(samples[i % n].3))),
        );
        let (method, stated_bound) = (table.name(), table.error_bound().unwrap_or(f64::NAN));
        let (bytes, exact_cells) = (table.bytes(), table.exact_fraction());
        let (mut worst, mut sum, mut worst_h) = (0.0f64, 0.0, 0.0f64);
        for s in &samples {
            let dv = (v(s.0, s.1) - s.2).abs();
            worst = worst.max(dv);
            sum += dv;
            worst_h = worst_h.max((h(s.0, s.3) - s.4).abs());
        }
        // Through a view, as the simulation asks (the depth table is not offered to runs).
        let kind = match spec {
            TableSpec::Paper(_) => Some(crate::tables::Method::PaperLut),
            TableSpec::Hull(_) => Some(crate::tables::Method::HullLut),
            TableSpec::Depth(_) => None,
        };
        let (v_ns_view, h_ns_view) = match kind {
            Some(method) => {
                let range = crate::tables::TiltRange::ALL;
                let tables = crate::tables::VesselTables {
                    method,
                    cavity: table,
                    outer: None,
                    range,
                    build_ms,
                    parts: None,
                    certified: None,
                };
                view_ns(Some(&std::sync::Arc::new(tables)))
            }
            None => (f64::NAN, f64::NAN),
        };
        rows.push(AccuracyRow {
            vessel: vessel.name.clone(),
            method,
            build_ms,
            bytes,
            v_ns,
            h_ns,
            v_ns_view,
            h_ns_view,
            worst_dv: worst,
            mean_dv: sum / n as f64,
            worst_dv_relative: worst / total,
            worst_dh: worst_h,
            stated_bound,
            exact_cells,
        });
    }
    rows
}

/// What the run's plan saves on one session: logged to a file with the plan, and with it off.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PlanSaving {
    /// Session name.
    pub session: String,
    /// Making the plan, ms (included in `ms_planned`).
    pub plan_ms: f64,
    /// Median ms for the whole logged run with the plan (plan, tables, steps, file).
    pub ms_planned: f64,
    /// The same with the plan off (every pair tested, every stream logged).
    pub ms_everything: f64,
    /// Recording size with the plan, bytes.
    pub bytes_planned: u64,
    /// Recording size with the plan off, bytes.
    pub bytes_everything: u64,
}

/// Run `session` logged to a temporary file `reps` times with its plan and with the plan off.
pub fn plan_saving(session: &Session, reps: usize) -> Result<PlanSaving, crate::Error> {
    use crate::logging::Sink;
    let path = std::env::temp_dir().join(format!("decant-plan-{}.rrd", std::process::id()));
    let record = Record::to(Sink::File(path.clone()), bench_command());
    let mut out = [(0.0, 0.0, 0u64); 2];
    for (k, everything) in [false, true].into_iter().enumerate() {
        let mut secs = Vec::new();
        let mut plan_secs = Vec::new();
        for _ in 0..reps.max(1) {
            let t = Instant::now();
            black_box(crate::plan::Plan::make(session, session.frames, &Choice::Auto(None), everything));
            plan_secs.push(t.elapsed().as_secs_f64());
            let start = Instant::now();
            let setup = Setup { everything, ..Setup::frames(session.frames) };
            let mut run = Prepared::new(session, &setup, Some(&record))?;
            run.run(&mut [])?;
            drop(run);
            secs.push(start.elapsed().as_secs_f64());
        }
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        out[k] = (median(secs) * 1e3, median(plan_secs) * 1e3, bytes);
    }
    let _ = std::fs::remove_file(&path);
    Ok(PlanSaving {
        session: session.name.clone(),
        plan_ms: out[0].1,
        ms_planned: out[0].0,
        ms_everything: out[1].0,
        bytes_planned: out[0].2,
        bytes_everything: out[1].2,
    })
}

/// A compound vessel's exact functions next to a convex vessel of about the same face count
/// (the convex hull of all its parts' points), at the same fixed-seed tilts and levels.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CompoundBench {
    /// Vessel name.
    pub vessel: String,
    /// Parts.
    pub parts: usize,
    /// Triangles of all parts together.
    pub triangles: usize,
    /// Triangles of the convex hull of all the points.
    pub convex_triangles: usize,
    /// v(H) of the liquid filling from the lowest point (reach through the portals, then the
    /// reached parts' clipped volumes), ns.
    pub fill_ns: f64,
    /// v(H) of the convex hull at the same tilt and level (a new tilt each call), ns.
    pub convex_ns: f64,
    /// `fill_ns / convex_ns`.
    pub fill_vs_convex: f64,
    /// The sum of every part's clipped volume alone (no reach through the portals), ns: the
    /// bookkeeping of the pockets is `fill_ns − parts_ns`.
    pub parts_ns: f64,
    /// `fill_ns / parts_ns`.
    pub fill_vs_parts: f64,
    /// Where a volume settles (bodies, saddles, bisected levels), µs.
    pub settle_us: f64,
    /// What a frame of a turning compound vessel adds (the turning rule re-settling its bodies,
    /// half full, after a turn of 1°, and Vm at the new tilt), µs.
    pub turn_us: f64,
    /// `turn_us` in units of `parts_ns` (one v of every part): the bookkeeping's cost in part
    /// evaluations.
    pub turn_in_parts: f64,
    /// The per-part tables at the same tilts and levels (built over the samples' tilts).
    pub tables: CompoundTables,
}

/// A compound vessel's per-part hull tables ([`crate::tables::PartsLut`], 1° × 1° × r/100, or
/// 2.5° with a quick effort; one particle at 10 per cc) at the samples of [`CompoundBench`]; at
/// a tilt in a stiff cell (a face level, or an error that could pass one particle) the exact
/// parts answer, as in a run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CompoundTables {
    /// Δθ = Δφ, degrees.
    pub step_deg: f64,
    /// Build time, ms.
    pub build_ms: f64,
    /// Bytes held.
    pub bytes: usize,
    /// The stated bound for any body, cc.
    pub stated_bound: f64,
    /// Fraction of cells answered exactly.
    pub exact_cells: f64,
    /// Fraction of the sample tilts the tables answer.
    pub answered: f64,
    /// v(H) of every part summed (a body of all parts) from the tables, ns (against `parts_ns`).
    pub parts_ns: f64,
    /// The same filling from the lowest point (reach through the portals, then the tables), ns.
    pub fill_ns: f64,
    /// A body's level for its volume (every part below the top), exact, ns.
    pub level_exact_ns: f64,
    /// The same from the tables, ns.
    pub level_ns: f64,
    /// The turning rule and Vm, as `turn_us`, from the tables, µs.
    pub turn_us: f64,
    /// `turn_us` (exact) over this.
    pub turn_speedup: f64,
}

/// Measure compound vessel `v` (its parts in the vessel frame) against its convex hull, and its
/// per-part tables against its exact parts.
pub fn compound(name: &str, v: &crate::Vessel, c: &crate::vessel::compound::Compound, effort: Effort) -> CompoundBench {
    use crate::vessel::pockets::{self, PartTable, Pockets};
    let all: Vec<DVec3> = c.parts.iter().flat_map(|h| h.vertices.iter().copied()).collect();
    let (hull, _) = crate::vessel::hull::convex_hull(&all).expect("the parts' points span a solid");
    let mut rng = SplitMix64::new(5);
    let samples: Vec<(DVec3, f64, f64)> = (0..effort.calls)
        .map(|_| {
            let up = Tilt::from_degrees(rng.range(-60.0, 60.0), rng.range(-60.0, 60.0)).up_in_vessel();
            let (lo, hi) = c.extent(up);
            (up, rng.range(lo, hi), rng.range(0.0, c.volume))
        })
        .collect();
    let n = samples.len();
    let fill_ns = time_batches(effort, |i| c.fill_volume(samples[i % n].0, black_box(samples[i % n].1)));
    let convex_ns = time_batches(effort, |i| {
        crate::vessel::functions::hull_below(&hull, samples[i % n].0, black_box(samples[i % n].1)).0
    });
    let parts_ns = time_batches(effort, |i| {
        let (up, h) = (samples[i % n].0, black_box(samples[i % n].1));
        c.parts.iter().map(|p| crate::vessel::functions::hull_below(p, up, h).0).sum()
    });
    let few = Effort { batches: effort.batches, calls: (effort.calls / 20).max(5) };
    let settle_us = time_batches(few, |i| c.settle(samples[i % n].0, black_box(samples[i % n].2)).held()) * 1e-3;
    // Half full at each sample tilt, then turned by 1° about z.
    let turns: Vec<(Vec<crate::vessel::pockets::Body>, DVec3, DVec3)> = samples
        .iter()
        .take(few.calls)
        .map(|&(up, _, _)| {
            let next = glam::DQuat::from_rotation_z(1f64.to_radians()) * up;
            (c.settle(up, 0.5 * c.max_volume(up)).bodies, up, next)
        })
        .collect();
    let m = turns.len();
    let turn_us = time_batches(few, |i| {
        let (bodies, up, next) = &turns[i % m];
        let (p, spilled) = Pockets::turned(c, bodies, *up, black_box(*next), None);
        spilled + p.bodies().count() as f64 + c.max_volume(*next)
    }) * 1e-3;
    // The per-part tables over the samples' tilts.
    let start = std::time::Instant::now();
    let step_deg = if effort.calls < Effort::FULL.calls { 2.5 } else { 1.0 };
    let spec = crate::tables::HullLutSpec { dtheta: step_deg, dphi: step_deg, dh: 1.0, tolerance: Some(0.1) };
    let range = crate::tables::TiltRange::covering(samples.iter().map(|s| Tilt::from_up_in_vessel(s.0)), 1.0);
    let lut = crate::tables::PartsLut::build(v, spec, range, false).expect("steps that divide the ranges");
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    let table: Option<&dyn PartTable> = Some(&lut);
    let every = vec![true; c.parts.len()];
    let answered = samples.iter().filter(|s| lut.at(s.0).is_some()).count() as f64 / n as f64;
    let table_parts_ns = time_batches(effort, |i| {
        pockets::volume_and_area(c, samples[i % n].0, &every, black_box(samples[i % n].1), table).0
    });
    let table_fill_ns = time_batches(effort, |i| {
        let (up, h) = (samples[i % n].0, black_box(samples[i % n].1));
        pockets::fill_below(c, up, h, table).0
    });
    let level = |i: usize, lut: Option<&dyn PartTable>| {
        let (up, _, volume) = samples[i % n];
        pockets::level_in(c, up, &every, black_box(volume), c.extent(up).1, lut)
    };
    let level_exact_ns = time_batches(few, |i| level(i, None));
    let level_ns = time_batches(few, |i| level(i, table));
    let table_turn_us = time_batches(few, |i| {
        let (bodies, up, next) = &turns[i % m];
        let (p, spilled) = Pockets::turned(c, bodies, *up, black_box(*next), table);
        spilled + p.bodies().count() as f64 + c.max_volume_by(*next, table)
    }) * 1e-3;
    let (cells, stiff) = lut.stiff_cells();
    let tables = CompoundTables {
        step_deg,
        build_ms,
        bytes: lut.bytes(),
        stated_bound: lut.error_bound(),
        exact_cells: stiff as f64 / cells.max(1) as f64,
        answered,
        parts_ns: table_parts_ns,
        fill_ns: table_fill_ns,
        level_exact_ns,
        level_ns,
        turn_us: table_turn_us,
        turn_speedup: turn_us / table_turn_us,
    };
    CompoundBench {
        vessel: name.to_string(),
        parts: c.parts.len(),
        triangles: c.parts.iter().map(|h| h.triangles.len()).sum(),
        convex_triangles: hull.triangles.len(),
        fill_ns,
        convex_ns,
        fill_vs_convex: fill_ns / convex_ns,
        parts_ns,
        fill_vs_parts: fill_ns / parts_ns,
        settle_us,
        turn_us,
        turn_in_parts: turn_us * 1e3 / parts_ns,
        tables,
    }
}

/// One row of the scaling benchmark: a grid of n cylinder cups, 15 cm apart, each under its own
/// faucet (20 cc/s) and tilting to 70° from 4 s to 8 s, 192 frames at 24 fps, bare.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScalingRow {
    /// Cups.
    pub cups: usize,
    /// ms per frame (median), broad phase on.
    pub ms_per_frame: f64,
    /// The same with every particle tested against every vessel (measured up to 100 cups).
    pub ms_per_frame_without_broad_phase: Option<f64>,
    /// The same with each cup's geometry a copy of its own, as if every cup came from its own
    /// shape file (measured at the largest n only): vessels from one file share theirs.
    pub ms_per_frame_own_shapes: Option<f64>,
    /// Particles in flight at most.
    pub airborne: usize,
    /// ms per frame per cup.
    pub ms_per_cup: f64,
    /// `ms_per_cup` over that at the smallest n of the run.
    pub vs_smallest: f64,
}

/// The generated grid scene of `n` cups (`cup`: the vessel file), as a session file's JSON.
pub fn grid_json(cup: &std::path::Path, n: usize) -> Result<serde_json::Value, crate::Error> {
    let cup = std::path::absolute(cup).map_err(|e| crate::Error::Other(e.to_string()))?;
    let side = (n as f64).sqrt().ceil() as usize;
    let (mut vessels, mut faucets) = (Vec::new(), Vec::new());
    for k in 0..n {
        let (x, z) = ((k % side) as f64 * 15.0, (k / side) as f64 * 15.0);
        vessels.push(serde_json::json!({ "id": format!("cup{k}"), "shape": cup, "volume": 0,
            "pose": [ { "t": 0, "center": [x, 10, z] }, { "t": 4, "center": [x, 10, z] }, { "t": 8, "center": [x, 10, z], "theta": 70 } ] }));
        faucets.push(serde_json::json!({ "id": format!("tap{k}"), "position": [x, 30, z], "velocity": [0, 0, 0], "rate_cc_per_s": 20 }));
    }
    Ok(
        serde_json::json!({ "name": format!("grid_{n}"), "frame_rate": 24, "frames": 192, "vessels": vessels, "faucets": faucets }),
    )
}

/// [`grid_json`] written to a file in the temporary folder (the caller removes it).
fn grid_file(cup: &std::path::Path, n: usize) -> Result<std::path::PathBuf, crate::Error> {
    let path = std::env::temp_dir().join(format!("decant-bench-grid-{}-{n}.json", std::process::id()));
    std::fs::write(&path, grid_json(cup, n)?.to_string()).map_err(|e| crate::Error::Other(e.to_string()))?;
    Ok(path)
}

/// The generated grid scene of `n` cups (`cup`: the vessel file), as a session.
pub fn grid_scene(cup: &std::path::Path, n: usize) -> Result<Session, crate::Error> {
    let path = grid_file(cup, n)?;
    let session = crate::session::file::load(&path);
    let _ = std::fs::remove_file(&path);
    Ok(session?)
}

/// One row of the logging benchmark: the grid scene of n cups ([`grid_json`]) run by `decant
/// run` in its own process, bare (`--no-log`) and logged to a file as a user gets it (the
/// default drawing, particles within 1 000 a frame as the reference run), and logged
/// without the file's footer (`--no-footer`), the three alternating, medians.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LoggingRow {
    /// Cups.
    pub cups: usize,
    /// ms per frame of the whole process, bare.
    pub bare_ms_per_frame: f64,
    /// ms per frame of the whole process, logged (the recording finished).
    pub logged_ms_per_frame: f64,
    /// `logged / bare`.
    pub ratio: f64,
    /// The recording's bytes over cups × frames (the frames logged: the steps and frame 0).
    pub bytes_per_vessel_frame: f64,
    /// Peak resident memory of the logged process, MB (its own VmHWM).
    pub peak_mb: f64,
    /// The same, bare.
    pub bare_peak_mb: f64,
    /// `decant run --no-footer` (the file without the SDK's footer): its ms per frame over bare.
    pub no_footer_ratio: f64,
    /// Its bytes per vessel-frame.
    pub no_footer_bytes_per_vessel_frame: f64,
    /// Its peak resident memory, MB.
    pub no_footer_peak_mb: f64,
}

/// `decant run` on `session` in a child process with `args`: (wall s, peak MB from the JSON
/// summary).
fn child_run(session: &std::path::Path, args: &[&str]) -> Result<(f64, f64), crate::Error> {
    let exe = std::env::current_exe().map_err(|e| crate::Error::Other(e.to_string()))?;
    let start = std::time::Instant::now();
    let out = std::process::Command::new(exe)
        .arg("run")
        .arg(session)
        .args(args)
        .arg("--json")
        .output()
        .map_err(|e| crate::Error::Other(format!("cannot run decant: {e}")))?;
    let wall = start.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(crate::Error::Other(format!("decant run failed: {}", String::from_utf8_lossy(&out.stderr))));
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| crate::Error::Other(format!("decant run's summary: {e}")))?;
    Ok((wall, summary["timing"]["peak_memory_mb"].as_f64().unwrap_or(f64::NAN)))
}

/// The logging benchmark over `ns` cups ([`LoggingRow`]), medians of `reps`.
pub fn logging_scaling(cup: &std::path::Path, ns: &[usize], reps: usize) -> Result<Vec<LoggingRow>, crate::Error> {
    let mut rows = Vec::new();
    for &n in ns {
        eprintln!("logging_scaling: {n} cups ...");
        let session = grid_file(cup, n)?;
        let rrd = session.with_extension("rrd");
        let rrd_arg = rrd.to_string_lossy().to_string();
        let (mut bare, mut logged, mut peak, mut bare_peak) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut plain, mut plain_peak) = (Vec::new(), Vec::new());
        let (mut bytes, mut plain_bytes) = (0.0, 0.0);
        let size = |p: &std::path::Path| std::fs::metadata(p).map(|m| m.len() as f64).unwrap_or(f64::NAN);
        let result = (|| -> Result<(), crate::Error> {
            for _ in 0..reps.max(1) {
                let (t, m) = child_run(&session, &["--no-log"])?;
                bare.push(t);
                bare_peak.push(m);
                let (t, m) = child_run(&session, &["--save", &rrd_arg, "--particle-budget", "1000"])?;
                logged.push(t);
                peak.push(m);
                bytes = size(&rrd);
                let (t, m) = child_run(&session, &["--save", &rrd_arg, "--particle-budget", "1000", "--no-footer"])?;
                plain.push(t);
                plain_peak.push(m);
                plain_bytes = size(&rrd);
            }
            Ok(())
        })();
        let _ = std::fs::remove_file(&session);
        let _ = std::fs::remove_file(&rrd);
        result?;
        let frames = 192.0;
        let (b, l) = (median(bare) * 1e3 / frames, median(logged) * 1e3 / frames);
        let per_vessel_frame = |bytes: f64| bytes / (n as f64 * (frames + 1.0));
        rows.push(LoggingRow {
            cups: n,
            bare_ms_per_frame: b,
            logged_ms_per_frame: l,
            ratio: l / b,
            bytes_per_vessel_frame: per_vessel_frame(bytes),
            peak_mb: median(peak),
            bare_peak_mb: median(bare_peak),
            no_footer_ratio: median(plain) * 1e3 / frames / b,
            no_footer_bytes_per_vessel_frame: per_vessel_frame(plain_bytes),
            no_footer_peak_mb: median(plain_peak),
        });
    }
    Ok(rows)
}

/// The scaling benchmark over `ns` cups ([`ScalingRow`]).
pub fn scaling(cup: &std::path::Path, ns: &[usize], reps: usize) -> Result<Vec<ScalingRow>, crate::Error> {
    let mut rows: Vec<ScalingRow> = Vec::new();
    for &n in ns {
        eprintln!("scaling: {n} cups ...");
        let s = grid_scene(cup, n)?;
        let on = session_fps_with(&s, reps, true)?;
        let off = if n <= 100 { Some(session_fps_with(&s, reps.min(3), false)?.ms_per_frame) } else { None };
        let own = if Some(&n) == ns.iter().max() && n > 10 {
            let mut own = s.clone();
            for v in &mut own.vessels {
                v.vessel = std::sync::Arc::new((*v.vessel).clone());
            }
            Some(session_fps_with(&own, reps.min(3), true)?.ms_per_frame)
        } else {
            None
        };
        let ms_per_cup = on.ms_per_frame / n as f64;
        let first = rows.first().map_or(ms_per_cup, |r| r.ms_per_cup);
        rows.push(ScalingRow {
            cups: n,
            ms_per_frame: on.ms_per_frame,
            ms_per_frame_without_broad_phase: off,
            ms_per_frame_own_shapes: own,
            airborne: on.peak_particles,
            ms_per_cup,
            vs_smallest: ms_per_cup / first,
        });
    }
    Ok(rows)
}

/// Loading a mesh vessel: a walled cup of about `triangles` triangles (its inner and outer walls
/// paraboloids turned about y, a floor between them), written as an OBJ in metres with z up and
/// read through the mesh form with a cut below its rim: read, repaired, cut and classified.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MeshLoadBench {
    /// Triangles in the file.
    pub triangles: usize,
    /// Reading the file alone (the format crate), ms (median).
    pub read_ms: f64,
    /// The whole load: read, repair, cut, cavity and the vessel built, ms (median).
    pub load_ms: f64,
    /// The cavity's volume, cc.
    pub volume: f64,
}

/// The mesh loading benchmark ([`MeshLoadBench`]), median of `reps`.
pub fn mesh_loading(triangles: usize, reps: usize) -> Result<MeshLoadBench, crate::Error> {
    let segments = ((triangles as f64 / 4.0).sqrt() * 2.0).round().max(8.0) as usize;
    let rings = (triangles / (4 * segments)).max(2);
    let dir = std::env::temp_dir().join(format!("decant-bench-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| crate::Error::Other(e.to_string()))?;
    let obj = dir.join("cup.obj");
    // Inner wall r = 3√y cm from y = 0.5 to 10, outer r = 3√y + 0.4 from y = 0 to 10, in metres
    // with z up; a rim joins them at y = 10.
    let mut text = String::new();
    let ring = |r: f64, y: f64, text: &mut String| {
        for k in 0..segments {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            text.push_str(&format!("v {} {} {}\n", r * a.cos() / 100.0, -r * a.sin() / 100.0, y / 100.0));
        }
    };
    for j in 0..=rings {
        let y = 0.5 + 9.5 * j as f64 / rings as f64;
        ring(3.0 * y.sqrt(), y, &mut text);
    }
    for j in 0..=rings {
        let y = 10.0 * j as f64 / rings as f64;
        ring(3.0 * y.sqrt() + 0.4, y, &mut text);
    }
    let n = segments;
    let (inner, outer) = (1, 1 + (rings + 1) * n);
    // The floor's and the bottom's centres.
    text.push_str("v 0 0 0.005\nv 0 0 0\n");
    let (floor, bottom) = (1 + 2 * (rings + 1) * n, 2 + 2 * (rings + 1) * n);
    let mut faces = 0;
    let quad = |a: usize, b: usize, c: usize, d: usize, text: &mut String, faces: &mut usize| {
        text.push_str(&format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        *faces += 2;
    };
    for j in 0..rings {
        for k in 0..n {
            let k1 = (k + 1) % n;
            quad(
                inner + j * n + k,
                inner + j * n + k1,
                inner + (j + 1) * n + k1,
                inner + (j + 1) * n + k,
                &mut text,
                &mut faces,
            );
            quad(
                outer + j * n + k,
                outer + (j + 1) * n + k,
                outer + (j + 1) * n + k1,
                outer + j * n + k1,
                &mut text,
                &mut faces,
            );
        }
    }
    for k in 0..n {
        let k1 = (k + 1) % n;
        // The rim, and fans closing the inner floor and the outer bottom (r = 0.4 ring at y = 0).
        quad(
            inner + rings * n + k,
            inner + rings * n + k1,
            outer + rings * n + k1,
            outer + rings * n + k,
            &mut text,
            &mut faces,
        );
        text.push_str(&format!("f {} {} {floor}\n", inner + k1, inner + k));
        text.push_str(&format!("f {} {} {bottom}\n", outer + k, outer + k1));
        faces += 2;
    }
    std::fs::write(&obj, &text).map_err(|e| crate::Error::Other(e.to_string()))?;
    let spec = crate::vessel::mesh::MeshSpec {
        mouth: crate::vessel::mesh::MouthSpec { cut: Some(0.095) },
        frame: crate::vessel::mesh::Frame { units: crate::vessel::mesh::Units::M, up: crate::vessel::mesh::Up::Z },
        ..crate::vessel::mesh::MeshSpec::bare(&obj)
    };
    let (mut read, mut load, mut volume) = (Vec::new(), Vec::new(), 0.0);
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        black_box(crate::vessel::mesh::formats::read(&obj)?);
        read.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let c = crate::vessel::mesh::cavity::from_spec(&spec)?;
        volume = match &c.shape {
            crate::vessel::mesh::cavity::Shape::Convex { points, mouth, hull } => {
                let thickness = c.wall.map_or(0.0, |w| w[0]);
                let made = hull.as_ref().map(|h| (**h).clone());
                let (v, _) = Vessel::build_on("cup", points, mouth, thickness, c.outer.as_ref(), made)
                    .map_err(|e| crate::Error::Other(e.problem))?;
                v.cavity.volume
            }
            crate::vessel::mesh::cavity::Shape::Compound { parts, mouth_part, mouth, .. } => {
                crate::vessel::compound::Compound::build(parts, *mouth_part, mouth)
                    .map_err(|e| crate::Error::Other(e.problem))?
                    .volume
            }
        };
        load.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(MeshLoadBench { triangles: faces, read_ms: median(read), load_ms: median(load), volume })
}

/// The weir outflow's cost (issue 28): `session` (a pour with a weir vessel) run as given and with
/// every vessel's outflow instant, the frames where a vessel spills in both; medians over `reps`
/// runs of their step and of their spill stage.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WeirBench {
    /// The session.
    pub session: String,
    /// Frames where a vessel spills in both runs.
    pub frames: usize,
    /// ms per such frame, the whole step: weir.
    pub weir_step_ms: f64,
    /// The same, instant.
    pub instant_step_ms: f64,
    /// µs per such frame in the spill stage: weir.
    pub weir_spill_us: f64,
    /// The same, instant.
    pub instant_spill_us: f64,
    /// `weir_step_ms / instant_step_ms`.
    pub step_ratio: f64,
}

/// [`WeirBench`] of `session`.
pub fn weir_frames(session: &Session, reps: usize) -> Result<WeirBench, crate::Error> {
    use crate::interaction::weir::Outflow;
    let mut instant = session.clone();
    instant.vessels.iter_mut().for_each(|v| v.outflow = Outflow::Instant);
    // Per frame: (spilling, step s, spill stage s), the fastest of the reps.
    let run = |s: &Session| -> Vec<(bool, f64, f64)> {
        let mut best: Vec<(bool, f64, f64)> = Vec::new();
        for _ in 0..reps.max(1) {
            let mut w = crate::simulation::World::new(s, crate::simulation::Options::default());
            for f in 0..s.frames as usize {
                let t = std::time::Instant::now();
                let r = w.step();
                let step = t.elapsed().as_secs_f64();
                let row = (r.spilled.iter().any(|&c| c > 0), step, r.timings.spill);
                match best.get_mut(f) {
                    Some(b) => *b = (row.0, b.1.min(row.1), b.2.min(row.2)),
                    None => best.push(row),
                }
            }
        }
        best
    };
    let (a, b) = (run(session), run(&instant));
    let both: Vec<usize> = (0..a.len().min(b.len())).filter(|&f| a[f].0 && b[f].0).collect();
    // The medians over those frames of the step and of the spill stage, s.
    let over_both = |x: &[(bool, f64, f64)]| {
        (median(both.iter().map(|&f| x[f].1).collect()), median(both.iter().map(|&f| x[f].2).collect()))
    };
    let ((weir_step, weir_spill), (instant_step, instant_spill)) = (over_both(&a), over_both(&b));
    Ok(WeirBench {
        session: session.name.clone(),
        frames: both.len(),
        weir_step_ms: weir_step * 1e3,
        instant_step_ms: instant_step * 1e3,
        weir_spill_us: weir_spill * 1e6,
        instant_spill_us: instant_spill * 1e6,
        step_ratio: weir_step / instant_step,
    })
}
