//! The recorder: a read-only pass over the world and each step's report, turned into Rerun calls (entity paths are a contract, see README.md).

use super::columns::{Columns, Kind, Slot};
use super::*;
use crate::logging::bundle::Bundle;
use crate::plan::{Plan, Streams};
use crate::session::Session;
use crate::simulation::{Event, Observer, StepReport, World};
use glam::DVec3;
use rerun::RecordingStream;
use std::cell::RefCell;
use std::path::PathBuf;

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Sink {
    /// A `.rrd` file.
    File(PathBuf),
    /// A viewer spawned from PATH (`rerun`).
    Spawn,
    /// A running viewer at a gRPC proxy URL (`rerun+http://127.0.0.1:9876/proxy`).
    Connect(String),
    /// In memory (tests): read back with [`Recorder::take`].
    Memory,
}

/// Level of an event line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Normal events.
    Info,
    /// Something a user should look at.
    Warn,
    /// A failure.
    Error,
}

/// A pose as logged: centre and quaternion components (for change detection).
pub(super) type PoseKey = ([f64; 3], [f64; 4]);

pub(super) fn pose_key(p: crate::pose::Pose) -> PoseKey {
    (p.center.to_array(), p.rotation.to_array())
}

/// When a mark was taken (sim_time, s): not part of what it marks, so two marks are equal when
/// what they mark is, whenever they were taken (compared in place, where a copy with the time
/// replaced cost an allocation a vessel a frame).
#[derive(Clone, Copy, Debug)]
pub(super) struct At(f64);

impl PartialEq for At {
    fn eq(&self, _: &At) -> bool {
        true
    }
}

/// What a vessel's logged surface was drawn at: it is drawn again when the change since is
/// visible ([`SurfaceMark::due`]).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SurfaceMark {
    /// When it was taken.
    time: At,
    /// Whether it has a free surface.
    holds: bool,
    /// Up (the surface normal) in the vessel frame.
    up: DVec3,
    /// Per body (a convex vessel: one): its level, cm.
    levels: Vec<f64>,
    /// A compound vessel's bodies' parts, in the order of `levels` (a convex vessel: none). Kept
    /// apart from the levels so a convex vessel's mark holds no empty part list: comparing an
    /// empty `Vec<usize>` calls `memcmp` on its dangling pointer, whose masked load there cost
    /// about 100 ns a call on this machine, a fifth of a frame's logging at rest.
    parts: Vec<Vec<usize>>,
    /// The upheld body and its level.
    upheld: Option<(usize, f64)>,
    /// The vessels dipped in: index, centre and rotation in the vessel's frame.
    dips: Vec<(usize, DVec3, glam::DQuat)>,
}

impl SurfaceMark {
    /// Vessel `j`'s mark now.
    fn of(world: &World, j: usize) -> SurfaceMark {
        let st = &world.vessels[j];
        SurfaceMark {
            time: At(world.time()),
            holds: st.has_surface(),
            up: world.view(j).up(),
            levels: Self::levels(world, j).collect(),
            parts: Self::parts(world, j).cloned().collect(),
            upheld: st.upheld,
            dips: Self::dips(world, j).collect(),
        }
    }

    /// Whether vessel `j`'s mark now ([`SurfaceMark::of`]) would equal `self`, made without
    /// one (a vessel at rest costs no allocation a frame).
    fn matches(&self, world: &World, j: usize) -> bool {
        let st = &world.vessels[j];
        self.holds == st.has_surface()
            && self.up == world.view(j).up()
            && self.upheld == st.upheld
            && self.levels.iter().copied().eq(Self::levels(world, j))
            && self.parts.iter().eq(Self::parts(world, j))
            && self.dips.iter().copied().eq(Self::dips(world, j))
    }

    /// Vessel `j`'s levels: per body of a compound vessel, or a convex one's surface level.
    fn levels<'w>(world: &'w World, j: usize) -> impl Iterator<Item = f64> + 'w {
        let st = &world.vessels[j];
        let compound = world.session.vessels[j].vessel.is_compound();
        let bodies = st.bodies.iter().filter(move |_| compound).map(|b| b.level);
        bodies.chain((!compound).then(|| st.surface_level()))
    }

    /// A compound vessel `j`'s bodies' parts (a convex one: none).
    fn parts<'w>(world: &'w World, j: usize) -> impl Iterator<Item = &'w Vec<usize>> + 'w {
        let compound = world.session.vessels[j].vessel.is_compound();
        world.vessels[j].bodies.iter().filter(move |_| compound).map(|b| &b.parts)
    }

    /// The vessels dipped into vessel `j`: index, centre and rotation in its frame.
    fn dips<'w>(world: &'w World, j: usize) -> impl Iterator<Item = (usize, DVec3, glam::DQuat)> + 'w {
        let st = &world.vessels[j];
        let inv = st.pose.rotation.inverse();
        world.dipped_into(j).map(move |(k, o)| (k, inv * (o.pose.center - st.pose.center), inv * o.pose.rotation))
    }

    /// Whether a surface drawn at `self` should be drawn again at `now`, for a vessel of radius
    /// `r`, when a change of `visible` cm shows: at once when it gains or loses its surface, its
    /// bodies or the vessels dipped in change, and on the last frame (`last`) if anything
    /// changed; otherwise when a level, the surface's rim (a turn × r) or a dipped vessel has
    /// moved by `visible`, or [`LIQUID_WAIT_S`] has passed with any change.
    fn due(&self, now: &SurfaceMark, r: f64, visible: f64, last: bool) -> bool {
        if self == now {
            return false;
        }
        let same = self.holds == now.holds
            && self.levels.len() == now.levels.len()
            && self.parts == now.parts
            && self.upheld.map(|u| u.0) == now.upheld.map(|u| u.0)
            && self.dips.len() == now.dips.len()
            && self.dips.iter().zip(&now.dips).all(|(a, b)| a.0 == b.0);
        if !same || last {
            return true;
        }
        let level = self.levels.iter().zip(&now.levels).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let upheld = match (self.upheld, now.upheld) {
            (Some(a), Some(b)) => (a.1 - b.1).abs(),
            _ => 0.0,
        };
        let dips = self
            .dips
            .iter()
            .zip(&now.dips)
            .map(|(a, b)| (a.1 - b.1).length() + a.2.angle_between(b.2) * r)
            .fold(0.0, f64::max);
        level.max(upheld).max(dips).max(self.up.angle_between(now.up) * r) >= visible
            || now.time.0 - self.time.0 >= LIQUID_WAIT_S
    }
}

/// What was last logged for a vessel, to log only what changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Last {
    pose: Option<PoseKey>,
    overflow: Option<[f32; 3]>,
    surface: Option<SurfaceMark>,
}

/// A vessel's entity paths, parsed once, and its series' slots (resolved once: a lookup a
/// scalar was a fifth of a frame's logging at rest, and one a transform a sixteenth of a 300-cup
/// scene's).
pub(super) struct Paths {
    /// `world/vessels/{id}`: its transform (and overflow point).
    pose: Slot,
    surface: rerun::EntityPath,
    liquid: rerun::EntityPath,
    volume: Slot,
    fill: Slot,
    parts: Vec<Slot>,
    height: Slot,
    max_volume: Slot,
    displaced: Slot,
    head: Slot,
    outflow_rate: Slot,
    wetted: rerun::EntityPath,
    iterations: Slot,
    residual: Slot,
    convergence: rerun::EntityPath,
    lut_slice: rerun::EntityPath,
    lut_level: rerun::EntityPath,
    lut_error: Slot,
}

impl Paths {
    /// Vessel `id`'s (with `parts` parts), its scalar series made in `cols`.
    fn new(id: &str, parts: usize, cols: &mut Columns) -> Paths {
        let p = |s: String| rerun::EntityPath::from(s);
        let pose = cols.slot(&p(format!("world/vessels/{id}")), Kind::Transforms);
        let mut slot = |s: String| cols.slot(&rerun::EntityPath::from(s), Kind::Scalars);
        Paths {
            pose,
            fill: slot(format!("plots/vessels/{id}/fill")),
            parts: (0..parts).map(|k| slot(format!("plots/vessels/{id}/parts/{k}/volume"))).collect(),
            volume: slot(format!("plots/vessels/{id}/volume")),
            height: slot(format!("plots/vessels/{id}/height")),
            max_volume: slot(format!("plots/vessels/{id}/max_volume")),
            displaced: slot(format!("plots/vessels/{id}/displaced")),
            head: slot(format!("plots/vessels/{id}/head")),
            outflow_rate: slot(format!("plots/vessels/{id}/outflow_rate")),
            iterations: slot(format!("solver/uphold/{id}/iterations")),
            residual: slot(format!("solver/uphold/{id}/residual")),
            lut_error: slot(format!("lut/{id}/error")),
            surface: p(format!("world/vessels/{id}/surface")),
            liquid: p(format!("world/vessels/{id}/liquid")),
            wetted: p(format!("world/vessels/{id}/wetted")),
            convergence: p(format!("solver/uphold/{id}/convergence")),
            lut_slice: p(format!("lut/{id}/slice")),
            lut_level: p(format!("lut/{id}/level")),
        }
    }
}

/// A Rerun recording of one run.
pub struct Recorder {
    rec: RecordingStream,
    memory: Option<rerun::sink::MemorySinkStorage>,
    ids: Vec<String>,
    streams: Streams,
    last: Vec<Last>,
    /// Per convex vessel, whether the last surface sent to the drawing thread had a sheet (a
    /// later one without is sent too, to clear it).
    surface_shown: Vec<bool>,
    /// Per vessel, its parts (a convex vessel: 0): `plots/vessels/{id}/parts/{k}/volume`.
    parts: Vec<usize>,
    /// Per vessel, the cc that moved in and out of it (what picks the vessels a large scene's
    /// plots show), and its volume at the last frame.
    activity: RefCell<Vec<(f64, f64)>>,
    /// Every scalar series' value at [`LEGEND_SAMPLES`] times over the run, by entity path (what
    /// places the plots' legends).
    samples: RefCell<std::collections::HashMap<rerun::EntityPath, Vec<(f64, f64)>>>,
    /// Frames between those samples.
    sample_every: u64,
    /// This frame is one of them.
    sampling: std::cell::Cell<bool>,
    /// Per compound vessel, the body series styled so far.
    bodies_styled: Vec<usize>,
    /// Per vessel, whether its surface swings or follows g − a (its streams are logged).
    swinging: Vec<bool>,
    paths: Vec<Paths>,
    liquid: [Slot; 5],
    particles_logged: bool,
    /// Per vessel, the orientation its table slice was last logged at.
    lut_turn: RefCell<Vec<Option<[f64; 4]>>>,
    /// Most particles drawn per frame; beyond it every k-th is (the true count is still logged).
    particle_budget: usize,
    sampling_said: bool,
    particle_count: Slot,
    particles_path: rerun::EntityPath,
    /// The per-frame rows held back, sent as columns ([`super::columns`]).
    cols: RefCell<Columns>,
    /// Where the recording is saved, if it is a file.
    pub path: Option<PathBuf>,
    /// The 3-D view's eye (kept for the layout sent at the end).
    eye: rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D,
    /// Some uphold solve was logged.
    solver_logged: std::cell::Cell<bool>,
    /// How many faucets the session has (vessel j's colour follows theirs).
    faucets: usize,
    /// Whether the held liquid is drawn as a solid (`world/vessels/{id}/liquid`).
    liquid_body: bool,
    /// The thread drawing the liquid solids and the free surfaces (started at open).
    drawer: RefCell<Option<liquid::Drawer>>,
    /// Per vessel, whether its series' names and colours are logged ([`Recorder::style_series`]).
    styled: RefCell<Vec<bool>>,
    /// Per vessel, whether its outflow is a weir (its head, rate and wetted rim are logged).
    weir: Vec<bool>,
    /// Per vessel, whether its wetted rim is drawn.
    wetted_shown: Vec<bool>,
    /// Per vessel, what its liquid solids were drawn at.
    liquid_mark: Vec<Option<LiquidMark>>,
    /// A change this large (cm) is visible in the default view: a four-hundredth of the scene's
    /// half diagonal (a pixel or two across a 3-D view of the whole scene).
    visible: f64,
}

/// What a vessel's liquid solids were last drawn at: they are drawn again when the change since
/// is visible ([`LiquidMark::due`]).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct LiquidMark {
    /// When it was taken.
    time: At,
    /// The (highest) level, cm, and the volume held, cc.
    height: f64,
    volume: f64,
    /// Up (the surface normal) in the vessel frame.
    up: DVec3,
    /// A compound vessel's bodies: their parts and volumes.
    bodies: Vec<(Vec<usize>, f64)>,
    /// The vessels dipped in, with their centres (world, cm).
    dips: Vec<(usize, DVec3)>,
}

/// Faucets up to this many show their ids beside them (more would cover the scene; a faucet's id
/// is on hover).
pub const FAUCET_LABELS: usize = 8;

/// Samples of each scalar series over a run, for placing the plots' legends.
pub const LEGEND_SAMPLES: u64 = 48;

/// The liquid solids are drawn again once the level has moved by this much of the vessel's
/// radius, the volume by this much of its capacity, or a dipped vessel by this much of the radius…
pub(super) const LIQUID_STEP: f64 = 0.04;
/// …or the vessel has turned by this many degrees…
pub(super) const LIQUID_TURN_DEG: f64 = 4.0;
/// …or this long (sim_time, s) has passed with any change.
pub(super) const LIQUID_WAIT_S: f64 = 2.0;

impl LiquidMark {
    /// Vessel `j`'s mark now.
    fn of(world: &World, j: usize) -> LiquidMark {
        let st = &world.vessels[j];
        let height = match st.upheld {
            Some((_, h)) => h.max(st.height),
            None => st.surface_level(),
        };
        LiquidMark {
            time: At(world.time()),
            height,
            volume: st.volume,
            up: world.view(j).up(),
            bodies: st.bodies.iter().map(|b| (b.parts.clone(), b.volume)).collect(),
            dips: world.dipped_into(j).map(|(k, o)| (k, o.pose.center)).collect(),
        }
    }

    /// Whether solids drawn at `self` should be drawn again at `now`, for a vessel of radius `r`
    /// and capacity `capacity`: at once when the number of bodies or the set of dipped vessels
    /// changes, otherwise when the change is visible or has waited long enough.
    ///
    /// In a scene so large that [`Recorder::visible`] exceeds [`LIQUID_STEP`] × r, every step
    /// is that many times larger (`scale`).
    fn due(&self, now: &LiquidMark, r: f64, capacity: f64, scale: f64) -> bool {
        let (r, capacity) = (r * scale, capacity * scale);
        let same_dips = self.dips.len() == now.dips.len() && self.dips.iter().zip(&now.dips).all(|(a, b)| a.0 == b.0);
        let same_parts =
            self.bodies.len() == now.bodies.len() && self.bodies.iter().zip(&now.bodies).all(|(a, b)| a.0 == b.0);
        if !same_parts || !same_dips {
            return true;
        }
        let body_change = self.bodies.iter().zip(&now.bodies).map(|(a, b)| (a.1 - b.1).abs()).fold(0.0, f64::max);
        let moved = self.dips.iter().zip(&now.dips).map(|(a, b)| (a.1 - b.1).length()).fold(0.0, f64::max);
        let changed = self.height != now.height
            || self.volume != now.volume
            || self.up != now.up
            || moved > 0.0
            || body_change > 0.0;
        changed
            && ((self.height - now.height).abs() >= LIQUID_STEP * r
                || (self.volume - now.volume).abs() >= LIQUID_STEP * capacity
                || body_change >= LIQUID_STEP * capacity
                || moved >= LIQUID_STEP * r
                || self.up.angle_between(now.up).to_degrees() >= LIQUID_TURN_DEG * scale
                || now.time.0 - self.time.0 >= LIQUID_WAIT_S)
    }
}

/// What a recording draws and holds beyond what the plan decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Drawing {
    /// Most particles drawn per frame ([`PARTICLE_BUDGET`] by default).
    pub particle_budget: usize,
    /// Draw the held liquid as a solid (on by default).
    pub liquid_body: bool,
    /// End a file with the SDK's footer, a manifest of every chunk for random access (on by
    /// default; it costs about 1.4 kB of file per chunk, held in memory until the end).
    pub footer: bool,
}

impl Default for Drawing {
    fn default() -> Drawing {
        Drawing { particle_budget: PARTICLE_BUDGET, liquid_body: true, footer: true }
    }
}

/// Most particles drawn in `world/particles` per frame by default (about 1.2 MB a frame).
pub const PARTICLE_BUDGET: usize = 100_000;

pub(super) use crate::session::expect::LIQUID_SERIES as LIQUID;

pub(super) const PALETTE: [[u8; 3]; 8] = [
    [60, 140, 255],
    [255, 140, 40],
    [80, 200, 120],
    [230, 80, 160],
    [250, 210, 60],
    [150, 110, 230],
    [90, 210, 220],
    [200, 200, 200],
];

/// Part `k` of `n`'s shade of a vessel's colour `c`: from three fifths as bright (the first part)
/// to halfway to white (the last).
pub(super) fn shade(c: [u8; 3], k: usize, n: usize) -> [u8; 3] {
    let t = if n > 1 { k as f64 / (n - 1) as f64 } else { 0.5 };
    c.map(|x| {
        let (dark, light) = (x as f64 * 0.6, x as f64 + (255.0 - x as f64) * 0.5);
        (dark + (light - dark) * t).round() as u8
    })
}

/// Send the default layout of `streams` showing `shown`, with the 3-D view's `eye` and the
/// plots' legends.
fn send_layout(
    rec: &RecordingStream,
    streams: &Streams,
    shown: &Shown,
    samples: Samples,
    eye: &rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D,
) -> Result<(), LogError> {
    let (layout, world_view, legends) = blueprint(streams, shown, samples);
    let mut properties: Vec<(rerun::EntityPath, &'static str, &dyn rerun::AsComponents)> =
        vec![(world_view, "EyeControls3D", eye)];
    for (view, (legend, axis)) in &legends {
        properties.push((view.clone(), "PlotLegend", legend));
        if let Some(axis) = axis {
            properties.push((view.clone(), "ScalarAxis", axis));
        }
    }
    send_blueprint(rec, "decant", &layout, &properties)
}

/// A vessel's feature `edges` (radius `radius`) and its closed mouth ring `rim` (thicker), in
/// `colour`: one batch of strips, so that they are one entity with the hull.
fn edges_and_rim(
    edges: impl Iterator<Item = [DVec3; 2]>,
    radius: f32,
    rim: Vec<[f32; 3]>,
    colour: [u8; 3],
) -> rerun::LineStrips3D {
    let mut strips: Vec<Vec<[f32; 3]>> = edges.map(|e| e.map(v3).to_vec()).collect();
    let mut radii = vec![radius; strips.len()];
    strips.push(rim);
    radii.push(0.05);
    rerun::LineStrips3D::new(strips).with_colors([colour]).with_radii(radii)
}

pub(super) fn v3(p: DVec3) -> [f32; 3] {
    p.as_vec3().to_array()
}

/// A translucent mesh of `vertices` (f64, cm) and `triangles` in `colour` with opacity `alpha`:
/// a `Mesh3D`'s vertex positions, triangle indices and albedo factor. The two large columns are
/// built as Arrow arrays straight from flat buffers (the archetype's builder serialises element
/// by element: 140 µs for a liquid solid of 4 900 triangles, against 10–11 µs this way).
pub(super) fn mesh(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    colour: [u8; 3],
    alpha: u8,
) -> Vec<rerun::SerializedComponentBatch> {
    use rerun::{AsComponents, Loggable};
    let flat: Vec<f32> = vertices.iter().flat_map(|p| v3(*p)).collect();
    let indices: Vec<u32> = triangles.iter().flatten().copied().collect();
    let mut batches = vec![
        positions(flat, rerun::Mesh3D::descriptor_vertex_positions()),
        rerun::SerializedComponentBatch::new(
            triples(
                rerun::components::TriangleIndices::arrow_datatype(),
                std::sync::Arc::new(rerun::external::arrow::array::UInt32Array::from(indices)),
            ),
            rerun::Mesh3D::descriptor_triangle_indices(),
        ),
    ];
    batches.extend(
        rerun::Mesh3D::update_fields()
            .with_albedo_factor([colour[0], colour[1], colour[2], alpha])
            .as_serialized_batches(),
    );
    batches
}

/// A flat buffer `values` as triples of a 3-vector component's own list type `datatype` (so the
/// recording holds what the archetype's builder makes, which serialises element by element).
fn triples(
    datatype: rerun::external::arrow::datatypes::DataType,
    values: rerun::external::arrow::array::ArrayRef,
) -> rerun::external::arrow::array::ArrayRef {
    use rerun::external::arrow::array::FixedSizeListArray;
    use rerun::external::arrow::datatypes::DataType;
    match datatype {
        DataType::FixedSizeList(field, 3) => std::sync::Arc::new(FixedSizeListArray::new(field, 3, values, None)),
        other => unreachable!("a 3-vector component is a list of 3, not {other:?}"),
    }
}

/// Points (x, y, z flat, f32) as the `Position3D` column of `descriptor` (a mesh's vertices, the
/// particles), built straight from the buffer.
pub(super) fn positions(flat: Vec<f32>, descriptor: rerun::ComponentDescriptor) -> rerun::SerializedComponentBatch {
    use rerun::Loggable;
    use rerun::external::arrow::array::Float32Array;
    let values = std::sync::Arc::new(Float32Array::from(flat));
    rerun::SerializedComponentBatch::new(triples(rerun::components::Position3D::arrow_datatype(), values), descriptor)
}

/// The smallest change (cm) a recording draws again in the scene `bounds`: a four-hundredth of
/// its half diagonal, a pixel or two across a 3-D view of the whole scene (the default eye).
pub fn visible_change(bounds: &[DVec3; 2]) -> f64 {
    (0.5 * (bounds[1] - bounds[0]).length()).max(1.0) / 400.0
}

/// [`visible_change`] of a session's scene over its frames.
pub fn session_visible_change(session: &Session) -> f64 {
    visible_change(&scene_bounds(session, session.frames))
}

impl Recorder {
    /// Open a recording of `session` (named `name` in the viewer) into `sink`: the static
    /// scene, the blueprint, the bundle that reproduces the run, the plan's lines in the event
    /// log at frame 0, and the initial state; it logs the streams of `plan`, drawn as `drawing`
    /// says.
    pub fn open(
        sink: &Sink,
        session: &Session,
        name: &str,
        world: &World,
        bundle: &Bundle,
        plan: &Plan,
        drawing: Drawing,
    ) -> Result<Recorder, LogError> {
        let streams = plan.streams.clone();
        let live = !matches!(sink, Sink::File(_) | Sink::Memory);
        let builder = rerun::RecordingStreamBuilder::new("decant")
            .recording_name(name.to_string())
            .batcher_config(super::columns::batcher(live));
        let (rec, memory, path) = match sink {
            Sink::File(path) => {
                create_parent(path)?;
                // The footer (a manifest of every chunk) unless told otherwise: the SDK holds it
                // in memory until the end.
                let options = rerun::sink::FileSinkOptions { write_footer: drawing.footer };
                let sink = rerun::sink::FileSink::with_options(path, options).map_err(rr)?;
                (builder.set_sinks((sink,)).map_err(rr)?, None, Some(path.clone()))
            }
            Sink::Spawn => (builder.spawn().map_err(rr)?, None, None),
            Sink::Connect(url) => (builder.connect_grpc_opts(url.clone()).map_err(rr)?, None, None),
            Sink::Memory => {
                let (rec, storage) = builder.memory().map_err(rr)?;
                (rec, Some(storage), None)
            }
        };
        rec.set_log_time_enabled(false);
        let ids: Vec<String> = session.vessels.iter().map(|v| v.id.clone()).collect();
        let parts: Vec<usize> =
            session.vessels.iter().map(|v| v.vessel.compound().map_or(0, |c| c.parts.len())).collect();
        let swinging = streams.swinging.clone();
        let shown = most_active(&vec![0.0; ids.len()]);
        let bounds = scene_bounds(session, bundle.frames);
        let eye = eye(&bounds);
        let weir: Vec<bool> =
            session.vessels.iter().map(|v| v.outflow != crate::interaction::weir::Outflow::Instant).collect();
        // A viewer attached gets the layout at once; a file (or memory) gets it once, at finish,
        // which the run reaches however it ends: a first layout there was replaced by the last
        // and cost the paper scene's open 1–2 ms of its 2.5–3.5 and the writer some 30 chunks.
        if live {
            send_layout(
                &rec,
                &streams,
                &Shown { ids: &ids, parts: &parts, vessels: &shown, weir: &weir },
                &|_| None,
                &eye,
            )?;
        }
        let mut cols = Columns::new(live);
        let paths = ids.iter().zip(&parts).map(|(id, &n)| Paths::new(id, n, &mut cols)).collect();
        let liquid = LIQUID.map(|n| cols.slot(&rerun::EntityPath::from(format!("plots/liquid/{n}")), Kind::Scalars));
        let particle_count = cols.slot(&rerun::EntityPath::from("plots/particles/airborne"), Kind::Scalars);
        let mut r = Recorder {
            rec,
            memory,
            ids,
            streams,
            last: vec![Last::default(); session.vessels.len()],
            surface_shown: vec![false; session.vessels.len()],
            bodies_styled: vec![0; session.vessels.len()],
            swinging: swinging.clone(),
            parts,
            activity: RefCell::new(world.vessels.iter().map(|v| (0.0, v.volume)).collect()),
            samples: RefCell::new(std::collections::HashMap::new()),
            sample_every: (bundle.frames / LEGEND_SAMPLES).max(1),
            sampling: std::cell::Cell::new(false),
            paths,
            liquid,
            particles_logged: false,
            lut_turn: RefCell::new(vec![None; session.vessels.len()]),
            particle_budget: drawing.particle_budget.max(1),
            sampling_said: false,
            particle_count,
            particles_path: rerun::EntityPath::from("world/particles"),
            cols: RefCell::new(cols),
            path,
            eye,
            solver_logged: std::cell::Cell::new(false),
            faucets: session.faucets.len(),
            liquid_body: drawing.liquid_body,
            drawer: RefCell::new(None),
            styled: RefCell::new(vec![false; session.vessels.len()]),
            weir,
            wetted_shown: vec![false; session.vessels.len()],
            liquid_mark: vec![None; session.vessels.len()],
            visible: visible_change(&bounds),
        };
        // The drawing thread cuts the liquid solids and the free surfaces.
        let drawn = (session.vessels.iter().enumerate())
            .map(|(j, sv)| liquid::Drawn {
                vessel: sv.vessel.clone(),
                path: r.paths[j].liquid.clone(),
                surface: r.paths[j].surface.clone(),
                colour: r.vessel_colour(j),
            })
            .collect();
        *r.drawer.borrow_mut() = Some(liquid::Drawer::start(r.rec.clone(), drawn, live)?);
        r.statics(session, name, bundle)?;
        r.style_series(&shown)?;
        r.table_statics(world)?;
        r.cols.borrow_mut().begin(&r.rec, world.frame as i64, world.time())?;
        for note in plan.lines(session).into_iter().chain(shown_line(session.vessels.len())) {
            r.event(Level::Info, &note)?;
        }
        r.frame(world, None)?;
        r.rec.flush_async().map_err(rr)?;
        Ok(r)
    }

    fn statics(&self, session: &Session, name: &str, bundle: &Bundle) -> Result<(), LogError> {
        let rec = &self.rec;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP()).map_err(rr)?;
        for (k, sv) in session.vessels.iter().enumerate() {
            let base = format!("world/vessels/{}", sv.id);
            let outer = &sv.vessel.outer;
            let colour = self.vessel_colour(k);
            // The mouth ring goes with the feature edges (one entity, one chunk: a scene of many
            // vessels pays per entity).
            let mut rim: Vec<[f32; 3]> = sv.vessel.mouth_points().into_iter().map(v3).collect();
            rim.push(rim[0]);
            if let Some(c) = sv.vessel.compound() {
                self.compound_statics(&base, c, colour, rim)?;
            } else {
                // The hull's mesh, its feature edges and the mouth in one entity.
                let edges = outer.feature_edges().into_iter().map(|[a, b]| [outer.vertices[a], outer.vertices[b]]);
                let mut row = mesh(&outer.vertices, &outer.triangles, colour, 24);
                row.extend(rerun::AsComponents::as_serialized_batches(&edges_and_rim(edges, 0.02, rim, colour)));
                rec.log_serialized_batches(format!("{base}/hull"), true, row).map_err(rr)?;
            }
        }
        if !session.faucets.is_empty() {
            // Every faucet in one static entity, its id as its point's label: a chunk per faucet
            // (a scene of many pays per entity, in the file and in its footer) bought nothing.
            let f = &session.faucets;
            let colours: Vec<[u8; 3]> = (0..f.len()).map(|k| PALETTE[k % PALETTE.len()]).collect();
            let dir = |v: DVec3| if v.length() > 0.0 { v.normalize() } else { -DVec3::Y };
            let points = rerun::Points3D::new(f.iter().map(|f| v3(f.position)))
                .with_colors(colours.clone())
                .with_radii([0.4f32])
                .with_labels(f.iter().map(|f| f.id.clone()))
                .with_show_labels(f.len() <= FAUCET_LABELS);
            let streams = rerun::Arrows3D::from_vectors(f.iter().map(|f| v3(dir(f.velocity) * 3.0)))
                .with_origins(f.iter().map(|f| v3(f.position)))
                .with_colors(colours);
            rec.log_static("world/faucets", &[&points as &dyn rerun::AsComponents, &streams]).map_err(rr)?;
        }
        // The colours of LIQUID's series, in its order.
        let colours = [[200, 200, 200], [80, 200, 120], [60, 140, 255], [255, 140, 40], [230, 60, 60]];
        for (name, colour) in LIQUID.into_iter().zip(colours) {
            rec.log_static(
                format!("plots/liquid/{name}"),
                &rerun::SeriesLines::new().with_names([format!("{name} (cc)")]).with_colors([colour]),
            )
            .map_err(rr)?;
        }
        let json = serde_json::to_string_pretty(bundle).map_err(LogError::from)?;
        rec.log_static("meta/bundle", &rerun::TextDocument::new(json).with_media_type(rerun::MediaType::TEXT))
            .map_err(rr)?;
        let about = format!(
            "# {}\n\nRecorded by decant {} with `{}`.\n\nThe session and every file it reads are embedded at `meta/bundle`; \
             `decant reproduce FILE.rrd` runs it again and compares.\n",
            name,
            bundle.version,
            bundle.command.join(" ")
        );
        rec.log_static("meta/about", &rerun::TextDocument::from_markdown(about)).map_err(rr)?;
        Ok(())
    }

    /// Each table in use as a static `Tensor` at `lut/{vessel}` with named dimensions, and a
    /// note of what its axes mean. Tables over 2²² values are described but not logged.
    fn table_statics(&self, world: &World) -> Result<(), LogError> {
        for (j, id) in self.ids.iter().enumerate() {
            let Some(t) = world.tables(j) else { continue };
            let Some(d) = t.cavity.dense() else { continue };
            let note = format!(
                "{id}: {} over θ from {}° by {}°, φ from {}° by {}°, H from {:.4} cm by {:.4} cm (relative to C);                  {} values, stated bound {:.3e} cc, built in {:.0} ms",
                t.cavity.name(),
                d.tilt0[0],
                d.tilt_step[0],
                d.tilt0[1],
                d.tilt_step[1],
                d.height[0],
                d.height[1],
                d.values.len(),
                t.cavity.error_bound().unwrap_or(f64::NAN),
                t.build_ms
            );
            if d.values.len() <= 1 << 22 {
                let shape: Vec<u64> = d.shape.iter().map(|&n| n as u64).collect();
                let data =
                    rerun::datatypes::TensorData::new(shape, rerun::datatypes::TensorBuffer::F32(d.values.into()));
                self.rec
                    .log_static(
                        format!("lut/{id}"),
                        &rerun::Tensor::new(data).with_dim_names(["theta", "phi", "height"]),
                    )
                    .map_err(rr)?;
            }
            self.rec
                .log_static(
                    format!("lut/{id}/about"),
                    &rerun::TextDocument::new(note).with_media_type(rerun::MediaType::TEXT),
                )
                .map_err(rr)?;
            self.rec
                .log_static(
                    format!("lut/{id}/error"),
                    &rerun::SeriesLines::new().with_names([format!("{id} table − exact at the level (cc)")]),
                )
                .map_err(rr)?;
        }
        Ok(())
    }

    /// The table's slice v(H) at the vessel's tilt (re-logged only when it turns), the current
    /// level on it, and its error against exact there. Asked through the run's own view, so a
    /// stiff cell the view answers exactly shows as exact (error 0), as the run used it. For a
    /// compound vessel's part tables the slice is v(H) of the liquid filling from the lowest
    /// point, the point the highest body's level and what the bodies hold by the tables at their
    /// levels, and the error that less the exact parts' volumes at the same levels.
    fn log_table(&self, world: &World, j: usize) -> Result<(), LogError> {
        use crate::vessel::pockets::{PartTable, fill_below, volume_and_area};
        let Some(tables) = world.tables(j) else { return Ok(()) };
        let (view, st) = (world.view(j), &world.vessels[j]);
        let compound = world.session.vessels[j].vessel.compound();
        let lut = tables.parts.as_deref().map(|l| l as &dyn PartTable);
        let up = view.up();
        let turn = st.pose.rotation.to_array();
        if self.lut_turn.borrow()[j] != Some(turn) {
            self.lut_turn.borrow_mut()[j] = Some(turn);
            let (lo, hi) = match compound {
                Some(c) => c.extent(up),
                None => (view.exact().bottom(), view.overflow_height()),
            };
            let slice = |h: f64| match compound {
                Some(c) => fill_below(c, up, h, lut).0,
                None => view.volume(h),
            };
            let curve: Vec<[f32; 2]> = (0..=96)
                .map(|i| {
                    let h = lo + (hi - lo) * i as f64 / 96.0;
                    [h as f32, slice(h) as f32]
                })
                .collect();
            self.row(&self.paths[j].lut_slice, &rerun::LineStrips2D::new([curve]).with_radii([0.02f32]));
        }
        let (table, exact) = match compound {
            Some(c) => st.bodies.iter().fold((0.0, 0.0), |(t, e), b| {
                let mask = c.mask(&b.parts);
                (t + volume_and_area(c, up, &mask, b.level, lut).0, e + volume_and_area(c, up, &mask, b.level, None).0)
            }),
            None => (view.volume(st.height), view.exact().volume(st.height)),
        };
        self.row(
            &self.paths[j].lut_level,
            &rerun::Points2D::new([[st.height as f32, table as f32]])
                .with_radii([0.08f32])
                .with_colors([[255, 60, 60]]),
        );
        self.put(self.paths[j].lut_error, table - exact);
        Ok(())
    }

    /// Log the state after a step (or the initial state with `report = None`): each vessel, the
    /// liquid accounting, the particles, and the step's solver figures and events.
    pub fn frame(&mut self, world: &World, report: Option<&StepReport>) -> Result<(), LogError> {
        self.cols.borrow_mut().begin(&self.rec, world.frame as i64, world.time())?;
        self.sampling.set(world.frame.is_multiple_of(self.sample_every));
        for j in 0..world.vessels.len() {
            if self.streams.tables {
                self.log_table(world, j)?;
            }
            self.log_pose(world, j)?;
            self.log_surface(world, j)?;
            self.log_liquid_body(world, j)?;
            self.log_plots(world, j);
            if self.swinging[j] {
                self.log_swing(world, j)?;
            }
        }
        self.log_liquid(world);
        self.log_particles(world)?;
        if let Some(report) = report {
            self.log_solver(report)?;
            for e in &report.events {
                self.event(Level::Info, &describe(e, &self.ids))?;
            }
        }
        match self.drawer.borrow().as_ref() {
            Some(d) => d.end_frame(),
            None => Ok(()),
        }
    }

    /// Vessel `j`'s transform, when its pose changed, and its overflow point, when that moved.
    fn log_pose(&mut self, world: &World, j: usize) -> Result<(), LogError> {
        let st = &world.vessels[j];
        let key = pose_key(st.pose);
        if self.last[j].pose == Some(key) {
            return Ok(());
        }
        let paths = &self.paths[j];
        let q = st.pose.rotation;
        let mut cols = self.cols.borrow_mut();
        let slot = paths.pose;
        cols.transform(slot, v3(st.pose.center), q.as_quat().to_array());
        // The overflow point is a rim vertex (or a part's): drawn at the vessel's own entity (in
        // its frame), in the transform's row, when it moves.
        let overflow = v3(match world.session.vessels[j].vessel.compound() {
            Some(c) => c.overflow_point(world.view(j).up()),
            None => world.view(j).exact().overflow_local(),
        });
        if self.last[j].overflow != Some(overflow) {
            let point = rerun::Points3D::new([overflow]).with_radii([0.15f32]).with_colors([[255, 60, 60]]);
            cols.with(slot, rerun::AsComponents::as_serialized_batches(&point));
            self.last[j].overflow = Some(overflow);
        }
        self.last[j].pose = Some(key);
        Ok(())
    }

    /// The names and colours of vessel `j`'s series (its quantities, and its parts' volumes in
    /// shades of its colour), logged once, when the layout first shows the vessel: at the start
    /// for every vessel of a small scene, at the end for the most active of a large one (each
    /// series is a chunk of its own, and a thousand vessels' styling cost more than their
    /// values). A series dragged into a plot from the streams panel has the viewer's own.
    fn style_series(&self, shown: &[usize]) -> Result<(), LogError> {
        for &j in shown {
            if std::mem::replace(&mut self.styled.borrow_mut()[j], true) {
                continue;
            }
            let (id, colour) = (&self.ids[j], self.vessel_colour(j));
            for k in 0..self.parts[j] {
                self.rec
                    .log_static(
                        format!("plots/vessels/{id}/parts/{k}/volume"),
                        &rerun::SeriesLines::new().with_names([format!("{id} part {k} (cc)")]).with_colors([shade(
                            colour,
                            k,
                            self.parts[j],
                        )]),
                    )
                    .map_err(rr)?;
            }
            for (name, unit) in crate::session::expect::VESSEL_SERIES {
                if !self.logs(j, name) {
                    continue;
                }
                self.rec
                    .log_static(
                        format!("plots/vessels/{id}/{name}"),
                        &rerun::SeriesLines::new().with_names([format!("{id} {name} ({unit})")]).with_colors([colour]),
                    )
                    .map_err(rr)?;
            }
        }
        Ok(())
    }

    /// Whether vessel `j` logs its series `name` (of [`crate::session::expect::VESSEL_SERIES`]):
    /// `displaced` where it can be dipped, `head` and `outflow_rate` for a weir, the rest always.
    fn logs(&self, j: usize, name: &str) -> bool {
        match name {
            "displaced" => self.streams.displaced[j],
            "head" | "outflow_rate" => self.weir[j],
            _ => true,
        }
    }

    /// A compound vessel's parts (faint), their edges with the mouth ring `rim`, and its
    /// portals, static.
    fn compound_statics(
        &self,
        base: &str,
        c: &crate::vessel::compound::Compound,
        colour: [u8; 3],
        rim: Vec<[f32; 3]>,
    ) -> Result<(), LogError> {
        for (k, h) in c.parts.iter().enumerate() {
            self.rec
                .log_static(format!("{base}/parts/{k}"), &mesh(&h.vertices, &h.triangles, colour, 20))
                .map_err(rr)?;
        }
        let edges =
            c.parts.iter().flat_map(|h| h.feature_edges().into_iter().map(|[a, b]| [h.vertices[a], h.vertices[b]]));
        self.rec.log_static(format!("{base}/edges"), &edges_and_rim(edges, 0.015, rim, colour)).map_err(rr)?;
        let rings: Vec<Vec<[f32; 3]>> =
            c.portals.iter().map(|p| p.polygon.iter().chain(p.polygon.first()).map(|v| v3(*v)).collect()).collect();
        self.rec
            .log_static(
                format!("{base}/portals"),
                &rerun::LineStrips3D::new(rings).with_colors([[250, 210, 60]]).with_radii([0.02f32]),
            )
            .map_err(rr)?;
        Ok(())
    }

    /// A compound vessel's bodies: one surface each (`surface/{k}`: each part's section at the
    /// body's level, outline and fill), when the pose or the bodies changed; surfaces of bodies
    /// that are gone are cleared.
    fn log_bodies(&mut self, world: &World, j: usize) -> Result<(), LogError> {
        let st = &world.vessels[j];
        let Some(mark) = self.surface_due(world, j) else { return Ok(()) };
        // Cut and logged by the drawing thread, as a convex vessel's surface is.
        if let Some(d) = self.drawer.borrow().as_ref() {
            d.bodies(world.frame as i64, world.time(), j, crate::surface::bodies(world, j))?;
        }
        let colour = self.vessel_colour(j);
        for k in self.bodies_styled[j]..st.bodies.len() {
            let id = &self.ids[j];
            for (name, unit) in [("volume", "cc"), ("height", "cm")] {
                self.rec
                    .log_static(
                        format!("plots/vessels/{id}/bodies/{k}/{name}"),
                        &rerun::SeriesLines::new()
                            .with_names([format!("{id} body {k} {name} ({unit})")])
                            .with_colors([colour])
                            .with_widths([1.0f32]),
                    )
                    .map_err(rr)?;
            }
        }
        self.bodies_styled[j] = self.bodies_styled[j].max(st.bodies.len());
        self.last[j].surface = Some(mark);
        if self.weir[j] {
            self.log_wetted(world, j);
        }
        Ok(())
    }

    /// A weir vessel's wetted rim (`world/vessels/{id}/wetted`, vessel frame): the stretches of
    /// its mouth below the surface standing at the head, drawn with its surface; cleared when no
    /// head stands.
    fn log_wetted(&mut self, world: &World, j: usize) {
        use crate::interaction::weir;
        let (st, v, view) = (&world.vessels[j], &world.session.vessels[j].vessel, world.view(j));
        let up = view.up();
        // Heights from F: a compound vessel's own overflow point, a convex one's.
        let fh = match v.compound() {
            Some(c) => up.dot(c.overflow_point(up)),
            None => view.overflow_height(),
        };
        let h = st.head;
        let strips: Vec<[[f32; 3]; 2]> = if h > 0.0 {
            weir::wetted(&weir::crest(&v.mouth_points(), v.mouth_normal, up, fh), h)
                .into_iter()
                .map(|[a, b]| [v3(a), v3(b)])
                .collect()
        } else {
            Vec::new()
        };
        let path = self.paths[j].wetted.clone();
        if !strips.is_empty() {
            let rim = rerun::LineStrips3D::new(strips).with_colors([[90, 200, 255]]).with_radii([0.09f32]);
            self.row(&path, &rim);
            self.wetted_shown[j] = true;
        } else if self.wetted_shown[j] {
            self.row(&path, &rerun::Clear::flat());
            self.wetted_shown[j] = false;
        }
    }

    /// Vessel `j`'s free surface ([`crate::surface::free`]: outline and fill, the vessels dipped
    /// into it cut out), when what it depends on changed: the pose, the level, whether it holds
    /// liquid, and the poses of the vessels dipped in.
    fn log_surface(&mut self, world: &World, j: usize) -> Result<(), LogError> {
        if world.session.vessels[j].vessel.is_compound() {
            return self.log_bodies(world, j);
        }
        let Some(mark) = self.surface_due(world, j) else { return Ok(()) };
        // Cut and logged by the drawing thread (a section of the cavity's mesh and its fill: the
        // paper scene's bowl of 8 190 triangles made them 40% of its logging on this thread).
        let sheet = crate::surface::sheet(world, j);
        if sheet.is_some() || self.surface_shown[j] {
            self.surface_shown[j] = sheet.is_some();
            if let Some(d) = self.drawer.borrow().as_ref() {
                d.surface(world.frame as i64, world.time(), j, sheet)?;
            }
        }
        self.last[j].surface = Some(mark);
        if self.weir[j] {
            self.log_wetted(world, j);
        }
        Ok(())
    }

    /// Vessel `j`'s surface as it is now, if it is due to be drawn ([`SurfaceMark::due`], a
    /// change of [`Recorder::visible`] cm).
    fn surface_due(&self, world: &World, j: usize) -> Option<SurfaceMark> {
        if self.last[j].surface.as_ref().is_some_and(|m| m.matches(world, j)) {
            return None;
        }
        let now = SurfaceMark::of(world, j);
        let r = world.session.vessels[j].vessel.radius;
        let last = world.frame >= world.session.frames;
        match &self.last[j].surface {
            Some(m) if !m.due(&now, r, self.visible, last) => None,
            _ => Some(now),
        }
    }

    /// The liquid accounting ([`LIQUID`]): supplied, held, airborne, drained and the conservation error.
    fn log_liquid(&self, world: &World) {
        // In the order of LIQUID: supplied, held, airborne, drained, the conservation error.
        let values = [
            world.supplied(),
            world.vessels.iter().map(|v| v.volume).sum(),
            world.airborne(),
            world.drained(),
            world.conservation_error(),
        ];
        for (&slot, value) in self.liquid.iter().zip(values) {
            self.put(slot, value);
        }
    }

    /// The particles in flight (within the budget) and their count.
    fn log_particles(&mut self, world: &World) -> Result<(), LogError> {
        let p = &world.particles;
        if self.streams.particles {
            self.put(self.particle_count, p.len() as f64);
        }
        if p.is_empty() && !self.particles_logged {
            return Ok(());
        }
        let colour = |s: u32| PALETTE[s as usize % PALETTE.len()];
        // Over the budget, every k-th particle by index is drawn (deterministic, and a stream
        // keeps its look); the true count stays in plots/particles/airborne.
        let stride = p.len().div_ceil(self.particle_budget.max(1)).max(1);
        if stride > 1 {
            let shown = p.len().div_ceil(stride);
            self.scalar(&rerun::EntityPath::from("plots/particles/logged"), shown as f64);
            if !self.sampling_said {
                self.sampling_said = true;
                self.event(
                    Level::Warn,
                    &format!(
                        "world/particles shows every {} of {} particles in flight (budget {} per frame); the true count is plots/particles/airborne",
                        ordinal(stride),
                        p.len(),
                        self.particle_budget
                    ),
                )?;
            }
        }
        // The positions built straight from a flat buffer (the archetype's builder serialises
        // point by point: a sixth of the paper scene's logging while it pours).
        let flat: Vec<f32> =
            (0..p.len()).step_by(stride).flat_map(|i| [p.x[i] as f32, p.y[i] as f32, p.z[i] as f32]).collect();
        let style = rerun::Points3D::update_fields().with_radii([0.12f32]);
        // One colour for the batch when every particle has the same source (a quarter less data).
        let style = match p.source.first() {
            Some(&first) if p.source.iter().all(|&s| s == first) => style.with_colors([colour(first)]),
            _ => style.with_colors(p.source.iter().step_by(stride).map(|&s| colour(s))),
        };
        let mut row = vec![positions(flat, rerun::Points3D::descriptor_positions())];
        row.extend(rerun::AsComponents::as_serialized_batches(&style));
        self.row_batches(&self.particles_path, row);
        self.particles_logged = !p.is_empty();
        Ok(())
    }

    /// Each uphold solve of the step: iterations, last residual and the convergence curve.
    fn log_solver(&self, report: &StepReport) -> Result<(), LogError> {
        if !report.upholds.is_empty() {
            self.solver_logged.set(true);
        }
        for u in &report.upholds {
            let paths = &self.paths[u.container];
            let its = &u.solve.iterates;
            self.put(paths.iterations, its.len() as f64);
            let last = its.last().map(|i| i.residual.abs()).unwrap_or(0.0);
            self.put(paths.residual, last);
            let curve: Vec<[f32; 2]> = its
                .iter()
                .enumerate()
                .map(|(i, it)| [i as f32, (it.residual.abs().max(1e-300)).log10() as f32])
                .collect();
            self.row(&paths.convergence, &rerun::LineStrips2D::new([curve]).with_radii([0.05f32]));
        }
        Ok(())
    }

    /// Vessel `j`'s volume, fill, level, Vm and (when it can be dipped) displaced volume; a
    /// compound vessel's bodies, and what each part holds at its body's level (from the run's
    /// part tables where it uses them, so the parts add up to the bodies).
    fn log_plots(&self, world: &World, j: usize) {
        let st = &world.vessels[j];
        let paths = &self.paths[j];
        self.put(paths.volume, st.volume);
        self.put(paths.fill, st.volume / world.session.vessels[j].vessel.capacity());
        {
            let mut a = self.activity.borrow_mut();
            a[j].0 += (st.volume - a[j].1).abs();
            a[j].1 = st.volume;
        }
        if let Some(c) = world.session.vessels[j].vessel.compound() {
            use crate::vessel::pockets::{PartTable, volume_and_area};
            let up = world.view(j).up();
            // The parts' volumes as the run has them: its part tables where it uses them.
            let lut = world.tables(j).and_then(|t| t.parts.as_deref()).map(|l| l as &dyn PartTable);
            let mut held = vec![0.0; c.parts.len()];
            for b in &st.bodies {
                for &k in &b.parts {
                    held[k] = volume_and_area(c, up, &c.mask(&[k]), b.level, lut).0;
                }
            }
            for (k, v) in held.into_iter().enumerate() {
                self.put(paths.parts[k], v);
            }
        }
        self.put(paths.height, st.height);
        self.put(paths.max_volume, st.max_volume);
        if self.logs(j, "displaced") {
            self.put(paths.displaced, st.displaced);
        }
        if self.logs(j, "head") {
            self.put(paths.head, st.head);
            self.put(paths.outflow_rate, st.outflow_rate);
        }
        for (k, b) in st.bodies.iter().enumerate() {
            let base = format!("plots/vessels/{}/bodies/{k}", self.ids[j]);
            self.scalar(&format!("{base}/volume").into(), b.volume);
            self.scalar(&format!("{base}/height").into(), b.level);
        }
    }

    /// A swinging vessel's acceleration (three components, cm/s²), its surface's tilt from world
    /// up (degrees), and an arrow for g − a at C (1 cm per 100 cm/s², in the vessel frame).
    fn log_swing(&self, world: &World, j: usize) -> Result<(), LogError> {
        let st = &world.vessels[j];
        let id = &self.ids[j];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            self.scalar(&format!("plots/vessels/{id}/acceleration/{axis}").into(), st.acceleration[k]);
        }
        let n = DVec3::from(st.normal);
        self.scalar(&format!("plots/vessels/{id}/surface_tilt").into(), n.angle_between(DVec3::Y).to_degrees());
        let g_eff = DVec3::new(0.0, -world.session.gravity, 0.0) - DVec3::from(st.acceleration);
        let local = st.pose.rotation.inverse() * g_eff * 0.01;
        self.row(
            &format!("world/vessels/{id}/g_eff").into(),
            &rerun::Arrows3D::from_vectors([v3(local)]).with_colors([[250, 120, 40]]).with_radii([0.06f32]),
        );
        Ok(())
    }

    /// One scalar at the current frame into the series at `path`, held back and sent with it as
    /// a column (a series whose path is made at the frame; the fixed ones are [`Recorder::put`]).
    fn scalar(&self, path: &rerun::EntityPath, value: f64) {
        let slot = self.cols.borrow_mut().slot(path, Kind::Scalars);
        self.put(slot, value);
    }

    /// One scalar at the current frame into series `slot` (kept too when the frame is one of the
    /// legends' samples).
    fn put(&self, slot: Slot, value: f64) {
        let mut cols = self.cols.borrow_mut();
        if self.sampling.get() && value.is_finite() {
            let time = cols.now().1;
            self.samples.borrow_mut().entry(cols.path(slot).clone()).or_default().push((time, value));
        }
        cols.scalar(slot, value);
    }

    /// One row of `what` at `path` at the current frame, held back and sent as columns.
    fn row(&self, path: &rerun::EntityPath, what: &dyn rerun::AsComponents) {
        self.row_batches(path, what.as_serialized_batches());
    }

    /// One row of component batches at `path` at the current frame.
    fn row_batches(&self, path: &rerun::EntityPath, batches: Vec<rerun::SerializedComponentBatch>) {
        let mut cols = self.cols.borrow_mut();
        let slot = cols.slot(path, Kind::Rows);
        cols.row(slot, batches);
    }

    /// Log one line to `events` at the current frame (the only row logged through the SDK's own
    /// clock, which is set here rather than every frame).
    pub fn event(&self, level: Level, text: &str) -> Result<(), LogError> {
        let (frame, secs) = self.cols.borrow().now();
        self.rec.set_time_sequence("frame", frame);
        self.rec.set_duration_secs("sim_time", secs);
        self.rec.log("events", &rerun::TextLog::new(text).with_level(text_level(level))).map_err(rr)
    }

    /// Flush and close: for a file, this writes the footer.
    pub fn finish(&self) -> Result<(), LogError> {
        let no_solves = self.streams.uphold && !self.solver_logged.get();
        let activity: Vec<f64> = self.activity.borrow().iter().map(|a| a.0).collect();
        let shown = most_active(&activity);
        self.style_series(&shown)?;
        // The layout (again, with a viewer attached), from what was logged: without the
        // solver's views if no vessel was ever dipped, in a large scene the vessels that were
        // most active, and each legend in the corner its plot's series leave emptiest. It goes
        // first, while the drawing thread and the file's writer are still idle or busy with the
        // last frames: after the held rows, its few small messages wait behind them.
        let streams = Streams { uphold: self.streams.uphold && !no_solves, ..self.streams.clone() };
        let what = Shown { ids: &self.ids, parts: &self.parts, vessels: &shown, weir: &self.weir };
        let samples = self.samples.borrow();
        send_layout(
            &self.rec,
            &streams,
            &what,
            &|path| samples.get(&rerun::EntityPath::from(path)).cloned(),
            &self.eye,
        )?;
        if let Some(d) = self.drawer.borrow_mut().as_mut() {
            d.finish()?;
        }
        self.cols.borrow_mut().close(&self.rec)?;
        self.rec.flush_blocking().map_err(rr)?;
        if self.memory.is_none() {
            self.rec.disconnect();
        }
        Ok(())
    }

    /// Vessel `j`'s colour: of its hull, its liquid and the particles it spills (a source's
    /// colour: faucet k is `PALETTE[k]`, vessel j comes after the faucets).
    fn vessel_colour(&self, j: usize) -> [u8; 3] {
        PALETTE[(self.faucets + j) % PALETTE.len()]
    }

    /// Vessel `j`'s liquid as solids (`world/vessels/{id}/liquid`, and `…/liquid/{k}` per body
    /// of a compound vessel), translucent in its colour; solids no longer there are cleared. They
    /// are drawn when liquid appears and again when the change is visible ([`LiquidMark::due`]),
    /// and on the last frame; cleared at once when the vessel empties.
    fn log_liquid_body(&mut self, world: &World, j: usize) -> Result<(), LogError> {
        if !self.liquid_body {
            return Ok(());
        }
        let holds = world.vessels[j].volume > 0.0;
        if holds {
            let now = LiquidMark::of(world, j);
            let vessel = &world.session.vessels[j].vessel;
            let last_frame = world.frame >= world.session.frames;
            let due = match &self.liquid_mark[j] {
                None => true,
                Some(m) => {
                    (last_frame && *m != now)
                        || m.due(
                            &now,
                            vessel.radius,
                            vessel.capacity(),
                            (self.visible / (LIQUID_STEP * vessel.radius)).max(1.0),
                        )
                }
            };
            if !due {
                return Ok(());
            }
            self.liquid_mark[j] = Some(now);
        } else if self.liquid_mark[j].take().is_none() {
            return Ok(());
        }
        match self.drawer.borrow().as_ref() {
            Some(d) => d.draw(world.frame as i64, world.time(), j, crate::surface::cut(world, j)),
            None => Ok(()),
        }
    }

    /// For a memory sink: the recording, to be saved with others by [`save_recordings`].
    pub fn into_memory(self) -> Option<MemoryRecording> {
        if let Some(d) = self.drawer.borrow_mut().as_mut() {
            let _ = d.finish();
        }
        self.memory.map(MemoryRecording)
    }

    /// For a memory sink: every message logged so far (the rows held as columns and the liquid
    /// solids queued included: they are sent first).
    pub fn take(&self) -> Vec<rerun::log::LogMsg> {
        let _ = self.cols.borrow_mut().flush(&self.rec);
        if let Some(d) = self.drawer.borrow().as_ref() {
            let _ = d.sync();
        }
        let _ = self.rec.flush_blocking();
        self.memory.as_ref().map(|m| m.take()).unwrap_or_default()
    }
}

impl<E: From<LogError>> Observer<E> for Recorder {
    /// Log the step, and an error line when the accounting identity fails by more than 1e-9 of
    /// the supply.
    fn after_step(&mut self, world: &World, report: &StepReport) -> Result<(), E> {
        self.frame(world, Some(report))?;
        let err = world.conservation_error();
        if err.abs() > 1e-9 * world.supplied().max(1.0) {
            self.event(Level::Error, &format!("conservation error {err:.3e} cc exceeds 1e-9 of the supply"))?;
        }
        Ok(())
    }
}

/// `n` as an English ordinal: 1st, 2nd, 3rd, 4th, …, 11th, 12th, 13th, 21st, ….
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

pub(super) fn text_level(level: Level) -> &'static str {
    match level {
        Level::Info => rerun::TextLogLevel::INFO,
        Level::Warn => rerun::TextLogLevel::WARN,
        Level::Error => rerun::TextLogLevel::ERROR,
    }
}

/// An event as a line of text, with vessel ids.
pub fn describe(e: &Event, ids: &[String]) -> String {
    match *e {
        Event::CatchStart { vessel } => format!("{}: catch start", ids[vessel]),
        Event::CatchStop { vessel } => format!("{}: catch stop", ids[vessel]),
        Event::SpillStart { vessel } => format!("{}: spill start", ids[vessel]),
        Event::SpillStop { vessel } => format!("{}: spill stop", ids[vessel]),
        Event::FlowIn { vessel, container, volume } => {
            format!("{}: flow-in of {volume:.3} cc from {}", ids[vessel], ids[container])
        }
        Event::UpholdBegin { vessel, container } => format!("{}: uphold begin in {}", ids[vessel], ids[container]),
        Event::UpholdEnd { vessel, container } => format!("{}: uphold end in {}", ids[vessel], ids[container]),
        Event::CutsThrough { vessel, container } => format!(
            "{}: cuts through the walls of {} (larger than it, or pushed through it): not dipped",
            ids[vessel], ids[container]
        ),
        Event::BodyForms { vessel, part } => format!("{}: a body of liquid forms in part {part}", ids[vessel]),
        Event::BodiesMerge { vessel, part } => format!("{}: bodies merge (from part {part} up)", ids[vessel]),
        Event::BodySplits { vessel, part } => format!("{}: the body from part {part} splits", ids[vessel]),
        Event::BodyEmpties { vessel, part } => format!("{}: the body in part {part} is gone", ids[vessel]),
        Event::PoseGlitch { vessel, time, jump_cm } => format!(
            "{}: its pose recording jumps {jump_cm:.2} cm off the trend at t = {time:.3} s (a glitch): left out of the acceleration",
            ids[vessel]
        ),
        Event::FreeFall { vessel } => {
            format!("{}: its liquid is in free fall (g − a ≈ 0): the surface keeps its last tilt", ids[vessel])
        }
        Event::SpillBySwing { vessel } => {
            format!(
                "{}: the spill is caused by the swinging surface (a level one would not spill at this tilt)",
                ids[vessel]
            )
        }
        Event::DoesNotFit { vessel, container } => {
            format!(
                "{}: does not fit in {} (its cross-section is larger than the free surface)",
                ids[vessel], ids[container]
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Observer;

    /// What the frame before left, and how often a mark stayed and changed.
    #[derive(Default)]
    struct Check {
        last: Vec<Option<SurfaceMark>>,
        equal: usize,
        differ: usize,
    }

    impl Observer<crate::Error> for Check {
        fn after_step(&mut self, world: &World, _: &StepReport) -> Result<(), crate::Error> {
            self.last.resize(world.vessels.len(), None);
            for j in 0..world.vessels.len() {
                let now = SurfaceMark::of(world, j);
                assert!(now.matches(world, j), "frame {}, vessel {j}: its own mark", world.frame);
                if let Some(before) = self.last[j].take() {
                    let same = before == now;
                    assert_eq!(before.matches(world, j), same, "frame {}, vessel {j}", world.frame);
                    if same { self.equal += 1 } else { self.differ += 1 }
                }
                self.last[j] = Some(now);
            }
            Ok(())
        }
    }

    #[test]
    fn ordinals_take_the_suffix_english_gives_them() {
        let cases = [(1, "1st"), (2, "2nd"), (3, "3rd"), (4, "4th"), (10, "10th"), (11, "11th"), (12, "12th")];
        let more =
            [(13, "13th"), (21, "21st"), (22, "22nd"), (23, "23rd"), (101, "101st"), (111, "111th"), (112, "112th")];
        for (n, text) in cases.into_iter().chain(more) {
            assert_eq!(ordinal(n), text);
        }
    }

    /// `SurfaceMark::matches` (no mark made) says what comparing a new mark says, at every frame
    /// and vessel of runs with vessels dipped in (convex and compound) and compound bodies that
    /// form and merge: against the mark of the frame before, and against its own frame's.
    #[test]
    fn a_surface_mark_matches_the_world_exactly_when_a_new_mark_equals_it() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings");
        let mut check = Check::default();
        let names = [
            "catch_hold_spill.json",
            "uphold.json",
            "bottle_dip.json",
            "tray_fill.json",
            "stability/several_dipped.json",
        ];
        for name in names {
            let s = crate::session::file::load(&dir.join(name)).unwrap();
            let mut run = crate::prepare(&s, &crate::Setup::frames(s.frames)).unwrap();
            check.last.clear();
            run.run(&mut [&mut check]).unwrap();
        }
        assert!(check.equal > 100 && check.differ > 100, "{} equal, {} changed", check.equal, check.differ);
    }
}
