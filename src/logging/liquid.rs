//! The liquid solids and the free surfaces (a convex vessel's, a compound vessel's bodies') drawn
//! off the stepping thread: the recorder decides when a vessel's solids or surface are due and
//! what they are cut from ([`crate::surface::Cut`], [`crate::surface::Sheet`],
//! [`crate::surface::BodySheets`]: no clipping, no section), and a drawing
//! thread cuts them and logs the meshes (and the clears) at that frame's times, in the order they
//! were asked for. The meshes are the same as cut in place; only the wall time moves to the
//! other core. The rows leave as columns ([`super::columns`]). A frame's jobs go over together
//! ([`Drawer::end_frame`], at most [`BATCH`] a message: one wake of the thread a frame rather
//! than one a job, which were a sixth of a 300-cup scene's recording on the stepping thread),
//! and the queue holds at most [`QUEUE`] messages (the stepping thread waits beyond). `finish`
//! (and every read of a memory recording) waits for the queue to drain and sends what is held.

use std::sync::Arc;
use std::sync::mpsc;

use glam::DVec3;
use rerun::RecordingStream;

use super::columns::{Columns, Kind};
use super::{LogError, mesh, rr, v3};
use crate::surface::{BodySheets, Cut, Sheet};
use crate::vessel::Vessel;

/// Messages queued at most before the stepping thread waits for the drawing one.
pub const QUEUE: usize = 32;
/// Jobs a message holds at most (so at most `QUEUE × BATCH` jobs wait).
pub const BATCH: usize = 64;

/// One vessel's solids or surface to draw at one frame.
struct Job {
    frame: i64,
    time: f64,
    vessel: usize,
    what: What,
}

/// What a job draws.
enum What {
    /// The liquid solids.
    Solids(Cut),
    /// The free surface (`None`: it has none now).
    Surface(Option<Sheet>),
    /// A compound vessel's bodies' free surfaces.
    Bodies(BodySheets),
}

enum Message {
    /// Jobs in the order they were asked for.
    Draw(Vec<Job>),
    /// Answer once every job before this one is logged.
    Sync(mpsc::Sender<()>),
}

/// What the drawing thread needs of each vessel: its geometry, where its solids and surface go,
/// its colour.
pub(super) struct Drawn {
    /// The vessel (shared with the session, so the thread holds what it cuts).
    pub vessel: std::sync::Arc<Vessel>,
    /// `world/vessels/{id}/liquid`.
    pub path: rerun::EntityPath,
    /// `world/vessels/{id}/surface`.
    pub surface: rerun::EntityPath,
    /// Its colour.
    pub colour: [u8; 3],
}

/// The drawing thread and its queue.
pub(super) struct Drawer {
    tx: Option<mpsc::SyncSender<Message>>,
    /// This frame's jobs, not sent yet.
    pending: std::cell::RefCell<Vec<Job>>,
    handle: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl Drawer {
    /// Start the thread, logging into `rec` (`live`: a viewer is attached).
    pub fn start(rec: RecordingStream, vessels: Vec<Drawn>, live: bool) -> Result<Drawer, LogError> {
        let (tx, rx) = mpsc::sync_channel::<Message>(QUEUE);
        let vessels = Arc::new(vessels);
        let handle = std::thread::Builder::new()
            .name("decant-liquid".into())
            .spawn(move || draw(&rec, &vessels, rx, live))
            .map_err(|e| LogError::Drawing(format!("cannot start the thread drawing the liquid: {e}")))?;
        Ok(Drawer { tx: Some(tx), pending: Default::default(), handle: Some(handle) })
    }

    /// Queue vessel `vessel`'s solids `cut` at this frame (`frame`, `time` s).
    pub fn draw(&self, frame: i64, time: f64, vessel: usize, cut: Cut) -> Result<(), LogError> {
        self.send(Job { frame, time, vessel, what: What::Solids(cut) })
    }

    /// Queue vessel `vessel`'s free surface `sheet` at this frame (`None`: cleared if shown).
    pub fn surface(&self, frame: i64, time: f64, vessel: usize, sheet: Option<Sheet>) -> Result<(), LogError> {
        self.send(Job { frame, time, vessel, what: What::Surface(sheet) })
    }

    /// Queue compound vessel `vessel`'s bodies' surfaces `sheets` at this frame (a body's
    /// entity `…/surface/{k}`, cleared when it has none or is gone).
    pub fn bodies(&self, frame: i64, time: f64, vessel: usize, sheets: BodySheets) -> Result<(), LogError> {
        self.send(Job { frame, time, vessel, what: What::Bodies(sheets) })
    }

    fn send(&self, job: Job) -> Result<(), LogError> {
        if self.tx.is_none() {
            return Err(LogError::Drawing("the liquid drawing has finished".into()));
        }
        let full = {
            let mut pending = self.pending.borrow_mut();
            pending.push(job);
            pending.len() >= BATCH
        };
        if full { self.end_frame() } else { Ok(()) }
    }

    /// Send the jobs asked for since the last call (the end of a frame).
    pub fn end_frame(&self) -> Result<(), LogError> {
        let jobs = std::mem::take(&mut *self.pending.borrow_mut());
        if jobs.is_empty() {
            return Ok(());
        }
        let tx = self.tx.as_ref().ok_or_else(|| LogError::Drawing("the liquid drawing has finished".into()))?;
        if tx.send(Message::Draw(jobs)).is_err() {
            return Err(self.failure());
        }
        Ok(())
    }

    /// Wait until everything asked for is logged.
    pub fn sync(&self) -> Result<(), LogError> {
        self.end_frame()?;
        let Some(tx) = self.tx.as_ref() else { return Ok(()) };
        let (done, wait) = mpsc::channel();
        if tx.send(Message::Sync(done)).is_err() || wait.recv().is_err() {
            return Err(self.failure());
        }
        Ok(())
    }

    /// Drain the queue and stop the thread (again: nothing).
    pub fn finish(&mut self) -> Result<(), LogError> {
        // Nothing is pending once the queue is closed (`send` refuses then).
        let sent = self.end_frame();
        self.tx = None;
        match self.handle.take().map(|h| h.join()) {
            None | Some(Ok(Ok(()))) => Ok(()),
            Some(Ok(Err(e))) => Err(rr(e)),
            Some(Err(_)) => Err(LogError::Drawing("the thread drawing the liquid panicked".into())),
        }
        .and(sent)
    }

    fn failure(&self) -> LogError {
        LogError::Drawing("the thread drawing the liquid stopped".into())
    }
}

impl Drop for Drawer {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// The drawing thread: each job's solids, cut and logged at the job's frame (meshes, and clears
/// of the solids no longer there), as `Recorder::log_liquid_body` describes, and each job's
/// surface (outline and fill in one row, or a clear), as `Recorder::log_surface` does.
fn draw(rec: &RecordingStream, vessels: &[Drawn], rx: mpsc::Receiver<Message>, live: bool) -> Result<(), String> {
    let mut shown = vec![0usize; vessels.len()];
    let mut surface_shown = vec![false; vessels.len()];
    // Per compound vessel, the bodies whose surfaces were last drawn (those beyond are cleared).
    let mut bodies_shown = vec![0usize; vessels.len()];
    // Per vessel, its exact functions at the last surface's up (a section needs the hull's
    // heights along up: the paper scene's bowl draws its level rising at one tilt).
    let mut at: Vec<Option<crate::vessel::functions::VesselAt>> = (0..vessels.len()).map(|_| None).collect();
    let mut cols = Columns::new(live);
    // With a viewer attached, what is held goes out once no job has come for LIVE_LAG_S (the
    // last surface of a motion is not held until the next one); without, it waits on.
    use std::time::Duration;
    let wait = if live { Duration::from_secs_f64(super::columns::LIVE_LAG_S) } else { Duration::MAX };
    loop {
        let message = match rx.recv_timeout(wait) {
            Ok(m) => m,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                cols.flush(rec).map_err(|e| e.to_string())?;
                continue;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        let jobs = match message {
            Message::Draw(jobs) => jobs,
            Message::Sync(done) => {
                cols.flush(rec).map_err(|e| e.to_string())?;
                let _ = done.send(());
                continue;
            }
        };
        for job in jobs {
            cols.begin(rec, job.frame, job.time).map_err(|e| e.to_string())?;
            let v = &vessels[job.vessel];
            let mut row = |path: &rerun::EntityPath, batches: Vec<rerun::SerializedComponentBatch>| {
                let slot = cols.slot(path, Kind::Rows);
                cols.row(slot, batches);
            };
            let clear = || rerun::AsComponents::as_serialized_batches(&rerun::Clear::flat());
            match job.what {
                What::Solids(cut) => {
                    let bodies = cut.bodies(|k| &vessels[k].vessel);
                    let compound = v.vessel.is_compound();
                    let path = |k: usize| {
                        if compound { v.path.join(&rerun::EntityPath::from(k.to_string())) } else { v.path.clone() }
                    };
                    let mut drawn = 0;
                    for (k, b) in bodies.iter().enumerate() {
                        if b.triangles.is_empty() {
                            row(&path(k), clear());
                            continue;
                        }
                        row(&path(k), mesh(&b.positions, &b.triangles, v.colour, 90));
                        drawn = k + 1;
                    }
                    for k in bodies.len().max(drawn)..shown[job.vessel] {
                        row(&path(k), clear());
                    }
                    if bodies.is_empty() && shown[job.vessel] > 0 && !compound {
                        row(&v.path, clear());
                    }
                    shown[job.vessel] = bodies.len();
                }
                What::Surface(sheet) => {
                    let shown = &mut surface_shown[job.vessel];
                    let surface = sheet.and_then(|s| {
                        let at = match &mut at[job.vessel] {
                            Some(a) if a.up() == s.up() => a,
                            slot => slot.insert(v.vessel.at_up(s.up())),
                        };
                        s.surface(at, |k| &vessels[k].vessel)
                    });
                    match surface {
                        Some(s) => {
                            let rings = std::iter::once(&s.outline).chain(&s.holes);
                            row(&v.surface, surface_row(rings, &s.positions, &s.triangles, v.colour));
                            *shown = true;
                        }
                        None if *shown => {
                            row(&v.surface, clear());
                            *shown = false;
                        }
                        None => {}
                    }
                }
                What::Bodies(sheets) => {
                    let Some(c) = v.vessel.compound() else { continue };
                    let surfaces = sheets.surfaces(c, |k| &vessels[k].vessel);
                    let path = |k: usize| v.surface.join(&rerun::EntityPath::from(k.to_string()));
                    for (k, s) in surfaces.iter().enumerate() {
                        match s {
                            Some(s) => row(&path(k), surface_row(s.rings.iter(), &s.positions, &s.triangles, v.colour)),
                            None => row(&path(k), clear()),
                        }
                    }
                    for k in surfaces.len()..bodies_shown[job.vessel] {
                        row(&path(k), clear());
                    }
                    bodies_shown[job.vessel] = surfaces.len();
                }
            }
        }
    }
    cols.flush(rec).map_err(|e| e.to_string())
}

/// A free surface's row: its rings (outlines and holes) as closed strips in the darker shade of
/// `colour`, and its fill (`positions`, `triangles`) in `colour`.
fn surface_row<'a>(
    rings: impl Iterator<Item = &'a Vec<DVec3>>,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    colour: [u8; 3],
) -> Vec<rerun::SerializedComponentBatch> {
    let strips: Vec<Vec<[f32; 3]>> =
        rings.map(|ring| ring.iter().chain(ring.first()).map(|p| v3(*p)).collect()).collect();
    let outline = rerun::LineStrips3D::new(strips).with_colors([darker(colour)]).with_radii([0.04f32]);
    let mut row = rerun::AsComponents::as_serialized_batches(&outline);
    row.extend(mesh(positions, triangles, colour, 150));
    row
}

/// A colour three quarters as bright (a surface's outline against its fill).
fn darker(c: [u8; 3]) -> [u8; 3] {
    c.map(|x| (x as u16 * 3 / 4) as u8)
}
