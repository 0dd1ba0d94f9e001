//! Reading recordings back with the Rerun SDK's own decoder: what tests, `decant test`,
//! `decant diff` and `decant reproduce` see, and the way to assert on logged quantities from
//! Rust. Series are keyed by entity path (the README's entity contract, without the leading
//! slash) and `frame`; a frame's `sim_time` is frame / the session's frame rate.
//!
//! ```no_run
//! use decant::logging::readback::Logged;
//!
//! let logged = Logged::from_file("recordings/out/catch_hold_spill.rrd".as_ref())?;
//! // The bowl's volume on the last frame, and the accounting identity on every frame.
//! let volume = logged.series("plots/vessels/cup/volume").expect("logged");
//! let (_, last) = volume.iter().next_back().expect("a frame");
//! assert!((last - 6.734).abs() <= 0.1);
//! let error = logged.series("plots/liquid/conservation_error").expect("logged");
//! assert!(error.values().all(|e| e.abs() <= 1e-9));
//! // Events: (frame, entity, text).
//! assert!(logged.texts.iter().any(|(_, entity, text)| entity == "events" && text == "cup: spill start"));
//! # Ok::<(), decant::Error>(())
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

use super::LogError;
use crate::input::InputError;

/// Frame value of static data.
pub const STATIC: i64 = i64::MIN;

/// Per entity path, per frame: one logged value.
pub type Series<T> = BTreeMap<String, BTreeMap<i64, T>>;

/// The logged quantities of a recording, by entity path (without the leading `/`) and frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Logged {
    /// `Scalars`: entity → frame → value.
    pub scalars: Series<f64>,
    /// `Points3D` positions: entity → frame → points.
    pub points: Series<Vec<[f32; 3]>>,
    /// `Transform3D` translation and quaternion (x, y, z, w), logged together: entity → frame →
    /// transform.
    pub transforms: Series<([f32; 3], [f32; 4])>,
    /// `LineStrips3D`: entity → frame → strips.
    pub strips: Series<Vec<Vec<[f32; 3]>>>,
    /// `LineStrips2D`: entity → frame → strips.
    pub strips2d: Series<Vec<Vec<[f32; 2]>>>,
    /// `TextLog` lines: (frame, entity, text), in order.
    pub texts: Vec<(i64, String, String)>,
    /// `TextDocument` texts: entity → text (the last logged).
    pub documents: BTreeMap<String, String>,
    /// Entities that carry any data in the recording (not the blueprint).
    pub entities: Vec<String>,
    /// The blueprint's 3-D view eyes: (blueprint store, position, look target), world cm.
    pub eyes: Vec<(String, [f32; 3], [f32; 3])>,
    /// The blueprint's views' entity filters (`+ /plots/…`, `$origin/**`), one list per view.
    pub view_contents: Vec<Vec<String>>,
    /// Each blueprint view's origin, with the blueprint store it is in.
    pub view_origins: Vec<(String, String)>,
    /// The blueprint the last activation command makes active.
    pub active_blueprint: Option<String>,
    blueprint_store: Option<String>,
    /// `Mesh3D`: entity → frame → (vertex positions, triangles).
    pub meshes: Series<Mesh>,
    /// `Clear`s: entity → the frames it was cleared at.
    pub clears: BTreeMap<String, Vec<i64>>,
    /// `Points2D` positions: entity → frame → points.
    pub points2d: Series<Vec<[f32; 2]>>,
    /// `Points2D` labels: entity → frame → labels.
    pub labels2d: Series<Vec<String>>,
    /// `decant vessel show`: `LineStrips2D` on its `tilt` timeline (static rows at [`STATIC`]),
    /// entity → tilt → strips.
    pub tilt_strips2d: Series<Vec<Vec<[f32; 2]>>>,
    /// `decant vessel show`: `Points2D` positions on the `tilt` timeline, entity → tilt → points.
    pub tilt_points2d: Series<Vec<[f32; 2]>>,
    /// `DepthImage`s of f32 (the last logged of each): entity → (width, height, values row by row).
    pub depth_images: BTreeMap<String, (u32, u32, Vec<f32>)>,
    /// `decant vessel show`: `Mesh3D`s on the `tilt` timeline, entity → tilt → mesh.
    pub tilt_meshes: Series<Mesh>,
}

/// A logged mesh: vertex positions and triangle indices.
pub type Mesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// A chunk's `Mesh3D` rows (positions and triangles logged together) on `timeline` (static rows
/// at [`STATIC`]).
fn meshes_on(chunk: &Chunk, timeline: rerun::TimelineName) -> Vec<(i64, Mesh)> {
    let (pos, tri) = (
        rerun::Mesh3D::descriptor_vertex_positions().component,
        rerun::Mesh3D::descriptor_triangle_indices().component,
    );
    let has = |component: rerun::ComponentIdentifier| chunk.components_identifiers().any(|c| c == component);
    if !(has(pos) && has(tri)) {
        return Vec::new();
    }
    let rows = chunk.iter_slices::<[f32; 3]>(pos).zip(chunk.iter_slices::<[u32; 3]>(tri));
    chunk
        .iter_component_indices(timeline, pos)
        .map(|(t, _)| t.as_i64())
        .zip(rows)
        .map(|(t, (p, tr))| (t, (p.to_vec(), tr.to_vec())))
        .collect()
}

/// A series put at every frame sends a stretch of equal values as its first and last frames:
/// the frames between hold the value of both (a gap between unequal values is left as it is).
pub(super) fn fill_stretches(series: &mut BTreeMap<i64, f64>) {
    let gaps: Vec<(i64, i64, f64)> = series
        .iter()
        .zip(series.iter().skip(1))
        .filter(|((a, x), (b, y))| **b > **a + 1 && x.to_bits() == y.to_bits())
        .map(|((a, x), (b, _))| (*a, *b, *x))
        .collect();
    for (a, b, x) in gaps {
        series.extend((a + 1..b).map(|f| (f, x)));
    }
}

impl Logged {
    /// The session and files the recording at `path` embeds (`meta/bundle`), or an input error
    /// naming it, with `fix` as what to give instead.
    pub fn bundle(&self, path: &Path, fix: &str) -> Result<crate::logging::bundle::Bundle, InputError> {
        let text = self
            .documents
            .get("meta/bundle")
            .ok_or_else(|| InputError::new(Some(path), "meta/bundle", "the recording has no embedded session", fix))?;
        serde_json::from_str(text).map_err(|e| {
            InputError::new(Some(path), "meta/bundle", format!("the embedded session is unreadable: {e}"), fix)
        })
    }

    /// Decode messages (e.g. from a memory sink).
    pub fn from_messages(msgs: impl IntoIterator<Item = LogMsg>) -> Result<Logged, LogError> {
        let mut out = Logged::default();
        for msg in msgs {
            match msg {
                LogMsg::ArrowMsg(store, arrow) => {
                    let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| LogError::Rerun(format!("chunk: {e}")))?;
                    if store.is_recording() {
                        out.add(&chunk);
                    } else {
                        out.blueprint_store = Some(format!("{store:?}"));
                        out.add_blueprint(&chunk);
                    }
                }
                LogMsg::BlueprintActivationCommand(c) if c.make_active => {
                    out.active_blueprint = Some(format!("{:?}", c.blueprint_id));
                }
                _ => {}
            }
        }
        out.entities.sort();
        out.entities.dedup();
        out.fill_held();
        Ok(out)
    }

    /// Every frame of the series put at every frame ([`super::columns::held`]).
    fn fill_held(&mut self) {
        for (path, series) in &mut self.scalars {
            if super::columns::held(path) {
                fill_stretches(series);
            }
        }
    }

    /// Decode a `.rrd` file.
    pub fn from_file(path: &Path) -> Result<Logged, LogError> {
        let file = std::fs::File::open(path).map_err(|e| {
            InputError::new(Some(path), "", format!("cannot open the recording: {e}"), "give the path of a .rrd file")
        })?;
        let mut msgs = Vec::new();
        for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
            msgs.push(msg.map_err(|e| {
                InputError::new(
                    Some(path),
                    "",
                    format!("not a readable Rerun recording: {e}"),
                    "give a .rrd file written by decant",
                )
            })?);
        }
        Logged::from_messages(msgs)
    }

    /// How many recordings (not blueprints) a `.rrd` file holds data for.
    pub fn recordings_in(path: &Path) -> Result<usize, LogError> {
        let file = std::fs::File::open(path).map_err(|e| {
            InputError::new(Some(path), "", format!("cannot open the recording: {e}"), "give the path of a .rrd file")
        })?;
        let mut stores = std::collections::BTreeSet::new();
        for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
            let msg =
                msg.map_err(|e| LogError::Rerun(format!("{}: not a readable Rerun recording: {e}", path.display())))?;
            if let LogMsg::ArrowMsg(store, _) = msg
                && store.is_recording()
            {
                stores.insert(format!("{store:?}"));
            }
        }
        Ok(stores.len())
    }

    /// From the blueprint: the 3-D eyes, (position, look target) of each `…/EyeControls3D`, and
    /// each view's entity filters (`…/ViewContents`).
    fn add_blueprint(&mut self, chunk: &Chunk) {
        use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, ViewContents};
        let path = chunk.entity_path().to_string();
        let origin =
            rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint::descriptor_space_origin().component;
        for o in chunk.iter_slices::<String>(origin) {
            if let (Some(o), Some(store)) = (o.first(), self.blueprint_store.clone()) {
                self.view_origins.push((store, o.as_str().to_string()));
            }
        }
        if path.ends_with("ViewContents") {
            for q in chunk.iter_slices::<String>(ViewContents::descriptor_query().component) {
                self.view_contents.push(q.iter().map(|s| s.as_str().to_string()).collect());
            }
        }
        if !path.ends_with("EyeControls3D") {
            return;
        }
        let (p, t) =
            (EyeControls3D::descriptor_position().component, EyeControls3D::descriptor_look_target().component);
        for (pos, target) in chunk.iter_slices::<[f32; 3]>(p).zip(chunk.iter_slices::<[f32; 3]>(t)) {
            if let (Some(a), Some(b), Some(store)) = (pos.first(), target.first(), &self.blueprint_store) {
                self.eyes.push((store.clone(), *a, *b));
            }
        }
    }

    fn add(&mut self, chunk: &Chunk) {
        let entity = chunk.entity_path().to_string().trim_start_matches('/').to_string();
        self.entities.push(entity.clone());
        let frame: rerun::TimelineName = "frame".into();
        // Static rows come with `TimeInt::STATIC`, i.e. [`STATIC`].
        let frames = |component: rerun::ComponentIdentifier| -> Vec<i64> {
            chunk.iter_component_indices(frame, component).map(|(t, _)| t.as_i64()).collect()
        };
        let has = |component: rerun::ComponentIdentifier| chunk.components_identifiers().any(|c| c == component);
        let scalar = rerun::Scalars::descriptor_scalars().component;
        if has(scalar) {
            let at = frames(scalar);
            for (f, vals) in at.into_iter().zip(chunk.iter_slices::<f64>(scalar)) {
                if let Some(v) = vals.first() {
                    self.scalars.entry(entity.clone()).or_default().insert(f, *v);
                }
            }
        }
        let (translation, rotation) = (
            rerun::Transform3D::descriptor_translation().component,
            rerun::Transform3D::descriptor_quaternion().component,
        );
        if has(translation) && has(rotation) {
            let at = frames(translation);
            let rows = chunk.iter_slices::<[f32; 3]>(translation).zip(chunk.iter_slices::<[f32; 4]>(rotation));
            for (f, (t, q)) in at.into_iter().zip(rows) {
                if let (Some(t), Some(q)) = (t.first(), q.first()) {
                    self.transforms.entry(entity.clone()).or_default().insert(f, (*t, *q));
                }
            }
        }
        let pos = rerun::Points3D::descriptor_positions().component;
        if has(pos) {
            let at = frames(pos);
            for (f, pts) in at.into_iter().zip(chunk.iter_slices::<[f32; 3]>(pos)) {
                self.points.entry(entity.clone()).or_default().insert(f, pts.to_vec());
            }
        }
        let strips = rerun::LineStrips3D::descriptor_strips().component;
        if has(strips) {
            let at = frames(strips);
            for (f, row) in at.into_iter().zip(chunk.iter_slices::<&[[f32; 3]]>(strips)) {
                self.strips.entry(entity.clone()).or_default().insert(f, row.iter().map(|s| s.to_vec()).collect());
            }
        }
        let strips2 = rerun::LineStrips2D::descriptor_strips().component;
        if has(strips2) {
            let at = frames(strips2);
            for (f, row) in at.into_iter().zip(chunk.iter_slices::<&[[f32; 2]]>(strips2)) {
                self.strips2d.entry(entity.clone()).or_default().insert(f, row.iter().map(|s| s.to_vec()).collect());
            }
        }
        let text = rerun::TextLog::descriptor_text().component;
        if has(text) {
            let at = frames(text);
            for (f, t) in at.into_iter().zip(chunk.iter_slices::<String>(text)) {
                for line in t {
                    self.texts.push((f, entity.clone(), line.as_str().to_string()));
                }
            }
        }
        self.add_meshes(chunk, &entity);
        let doc = rerun::TextDocument::descriptor_text().component;
        if has(doc) {
            for t in chunk.iter_slices::<String>(doc) {
                if let Some(s) = t.first() {
                    self.documents.insert(entity.clone(), s.as_str().to_string());
                }
            }
        }
        self.add_inspector(chunk, &entity);
    }

    /// What `decant vessel show` logs besides the above: 2-D strips and points on its `tilt`
    /// timeline, and f32 depth images.
    fn add_inspector(&mut self, chunk: &Chunk, entity: &str) {
        let tilt: rerun::TimelineName = "tilt".into();
        let at = |component: rerun::ComponentIdentifier| -> Vec<i64> {
            chunk.iter_component_indices(tilt, component).map(|(t, _)| t.as_i64()).collect()
        };
        let has = |component: rerun::ComponentIdentifier| chunk.components_identifiers().any(|c| c == component);
        for (t, m) in meshes_on(chunk, tilt) {
            self.tilt_meshes.entry(entity.to_string()).or_default().insert(t, m);
        }
        let strips = rerun::LineStrips2D::descriptor_strips().component;
        if has(strips) {
            for (t, row) in at(strips).into_iter().zip(chunk.iter_slices::<&[[f32; 2]]>(strips)) {
                let row = row.iter().map(|s| s.to_vec()).collect();
                self.tilt_strips2d.entry(entity.to_string()).or_default().insert(t, row);
            }
        }
        let points = rerun::Points2D::descriptor_positions().component;
        if has(points) {
            for (t, pts) in at(points).into_iter().zip(chunk.iter_slices::<[f32; 2]>(points)) {
                self.tilt_points2d.entry(entity.to_string()).or_default().insert(t, pts.to_vec());
            }
        }
        let (buffer, format) =
            (rerun::DepthImage::descriptor_buffer().component, rerun::DepthImage::descriptor_format().component);
        if has(buffer) && has(format) {
            let formats: Vec<rerun::components::ImageFormat> =
                chunk.iter_component::<rerun::components::ImageFormat>(format).flat_map(|f| f.to_vec()).collect();
            for (bytes, f) in chunk.iter_slices::<&[u8]>(buffer).zip(formats) {
                let Some(bytes) = bytes.first() else { continue };
                if f.channel_datatype != Some(rerun::ChannelDatatype::F32) {
                    continue;
                }
                let values = bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
                self.depth_images.insert(entity.to_string(), (f.width, f.height, values));
            }
        }
    }

    /// The chunk's `Mesh3D` rows (positions and triangles logged together) and `Clear`s.
    fn add_meshes(&mut self, chunk: &Chunk, entity: &str) {
        let frame: rerun::TimelineName = "frame".into();
        let frames = |component: rerun::ComponentIdentifier| -> Vec<i64> {
            chunk.iter_component_indices(frame, component).map(|(t, _)| t.as_i64()).collect()
        };
        let has = |component: rerun::ComponentIdentifier| chunk.components_identifiers().any(|c| c == component);
        for (f, m) in meshes_on(chunk, frame) {
            self.meshes.entry(entity.to_string()).or_default().insert(f, m);
        }
        let (pos2, labels) =
            (rerun::Points2D::descriptor_positions().component, rerun::Points2D::descriptor_labels().component);
        if has(pos2) {
            for (f, pts) in frames(pos2).into_iter().zip(chunk.iter_slices::<[f32; 2]>(pos2)) {
                self.points2d.entry(entity.to_string()).or_default().insert(f, pts.to_vec());
            }
        }
        if has(labels) {
            for (f, l) in frames(labels).into_iter().zip(chunk.iter_slices::<String>(labels)) {
                let l = l.iter().map(|s| s.as_str().to_string()).collect();
                self.labels2d.entry(entity.to_string()).or_default().insert(f, l);
            }
        }
        let clear = rerun::Clear::descriptor_is_recursive().component;
        if has(clear) {
            self.clears.entry(entity.to_string()).or_default().extend(frames(clear));
        }
    }

    /// The scalar series at `entity`.
    pub fn series(&self, entity: &str) -> Option<&BTreeMap<i64, f64>> {
        self.scalars.get(entity)
    }
}
