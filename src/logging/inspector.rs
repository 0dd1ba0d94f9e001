//! `decant vessel show`: one vessel's geometry and functions as a recording to scrub. The data
//! comes in computed ([`Inspection`], plain numbers from the exact geometry and the tables); this
//! module only turns it into Rerun calls and a layout.
//!
//! Entities (a contract, read back by the tests):
//! - `world/vessel` (Transform3D on the `tilt` timeline: the vessel turned about C, y up) with
//!   the static `hull` or `parts/{k}`, `edges`, `portals`, `mouth`, `center` (C) and `sphere`
//!   (radius r), `source` (a mesh vessel's file as read, faint), and per tilt `surface` (the fullest surface, through F) and `overflow` (F);
//! - `functions/volume` and `functions/area`: plots with axes in 2-D views (the frame in scene
//!   units), their curves under `data` in data units (x: H in cm relative to C, y: v in cc or A in
//!   cm²; a static transform maps them onto the frame): per tilt `volume/data/held` and
//!   `area/data/curve` (up to F_y), `…/data/above_F` (beyond it), `…/data/marks` (F) and
//!   `…/data/label`;
//! - `maps/{name}/image` (a static DepthImage of f32: Vm in cc, or a table's worst |ΔV| in cc;
//!   row i at `theta[i]`, column j at `phi[j]`), with `legend`, `ticks`, `labels` and the
//!   current tilt's marker `tilt` (per tilt);
//! - `meta/about` (what each view shows), `meta/maps` (each map's rows and columns, JSON).

use std::path::PathBuf;

use glam::{DQuat, DVec3};
use rerun::RecordingStream;
use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, Spatial3DView, Tabs, Vertical};
use rerun::external::re_sdk_types::blueprint::components::PanelState;

use super::{LogError, Sink, create_parent, rr, v3};

/// A triangle mesh to draw (vessel frame, cm) with its feature edges.
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<DVec3>,
    /// Triangles, indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Feature edges (where faces meet at an angle), as segments.
    pub edges: Vec<[DVec3; 2]>,
}

/// How a map's values are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Palette {
    /// Viridis: a quantity (Vm).
    Quantity,
    /// Inferno: an error (dark where small).
    Error,
}

/// A function of the tilt over the whole tilt domain, one value per pixel.
#[derive(Clone, Debug)]
pub struct TiltMap {
    /// Entity name under `maps/` (`vm`, `paper-lut`, `hull-lut`).
    pub name: String,
    /// The view's title.
    pub title: String,
    /// θ of each row, degrees (top row first).
    pub theta: Vec<f64>,
    /// φ of each column, degrees (left column first).
    pub phi: Vec<f64>,
    /// Values, row-major (cc).
    pub values: Vec<f32>,
    /// Colours.
    pub palette: Palette,
    /// One line on how the values were computed (for `meta/about`).
    pub note: String,
}

/// The vessel at one tilt of the sweep.
#[derive(Clone, Debug)]
pub struct TiltSample {
    /// The sweep's θ, whole degrees (the `tilt` timeline's value).
    pub theta: i64,
    /// The sweep's φ, degrees.
    pub phi: f64,
    /// The same tilt within the maps' domain (θ in [−90°, 90°], φ in [−180°, 180°)), degrees.
    pub on_map: [f64; 2],
    /// Vessel frame → world.
    pub rotation: DQuat,
    /// The fullest surface (at the overflow level), one ring per body or part, vessel frame.
    pub surface: Vec<Vec<DVec3>>,
    /// The liquid Vm fills, as a closed solid (vessel frame): its volume is `max_volume`.
    pub liquid: crate::surface::Body,
    /// F, vessel frame.
    pub overflow: DVec3,
    /// Vm at this tilt, cc.
    pub max_volume: f64,
    /// F_y, cm relative to C.
    pub overflow_height: f64,
    /// Levels H the functions are given at, ascending from −r to r, F_y among them (cm relative to C).
    pub heights: Vec<f64>,
    /// v(H), cc.
    pub volume: Vec<f64>,
    /// A(H), cm² (at F_y: the section there, as approached from below).
    pub area: Vec<f64>,
}

/// Everything `decant vessel show` records.
#[derive(Clone, Debug)]
pub struct Inspection {
    /// The vessel's name.
    pub name: String,
    /// The vessel file, as given.
    pub file: String,
    /// r, cm.
    pub radius: f64,
    /// The hull (one mesh) or a compound vessel's parts.
    pub meshes: Vec<Mesh>,
    /// A compound vessel's portals (vessel frame).
    pub portals: Vec<Vec<DVec3>>,
    /// The mesh file as read (vessel frame), drawn faint beside the cavity decant made from it.
    pub source: Option<Mesh>,
    /// The mouth polygon (vessel frame).
    pub mouth: Vec<DVec3>,
    /// The cavity's volume, cc (the v(H) plot's height).
    pub capacity: f64,
    /// Vm first, then each table's error.
    pub maps: Vec<TiltMap>,
    /// The sweep, in order.
    pub samples: Vec<TiltSample>,
    /// Why there are no table maps (a compound vessel), if there are none.
    pub no_tables: Option<String>,
    /// A compound vessel: v(H) is the liquid filling from the lowest point, not clamped at F.
    pub compound: bool,
    /// The command line, for `meta/about`.
    pub command: String,
}

/// The function plots' frame, scene units (x right, y down).
const PW: f32 = 100.0;
const PH: f32 = 70.0;

const SURFACE: [u8; 4] = [60, 140, 255, 150];
const OUTLINE: [u8; 3] = [40, 110, 230];
const RED: [u8; 3] = [255, 60, 60];
const HULL: [u8; 3] = [175, 175, 185];
const MOUTH: [u8; 3] = [240, 240, 240];
/// The mesh as read (a mesh vessel), drawn faint.
const SOURCE: [u8; 3] = [235, 170, 100];

/// Record `ins` into `sink` (a file, or a spawned viewer); returns the file written, if any.
pub fn record(sink: &Sink, ins: &Inspection) -> Result<Option<PathBuf>, LogError> {
    let builder = rerun::RecordingStreamBuilder::new("decant-vessel").recording_name(format!("vessel {}", ins.name));
    let (rec, path) = match sink {
        Sink::File(path) => {
            create_parent(path)?;
            (builder.save(path).map_err(rr)?, Some(path.clone()))
        }
        Sink::Spawn => (builder.spawn().map_err(rr)?, None),
        Sink::Connect(url) => (builder.connect_grpc_opts(url.clone()).map_err(rr)?, None),
        Sink::Memory => return Err(rr("the inspector records to a file or a viewer")),
    };
    rec.set_log_time_enabled(false);
    let (layout, props) = layout(ins);
    let props: Vec<(rerun::EntityPath, &'static str, &dyn rerun::AsComponents)> =
        props.iter().map(|(view, name, p)| (view.clone(), *name, p.as_ref())).collect();
    super::send_blueprint(&rec, "decant-vessel", &layout, &props)?;
    statics(&rec, ins)?;
    for map in &ins.maps {
        log_map(&rec, map)?;
    }
    log_docs(&rec, ins)?;
    for s in &ins.samples {
        log_sample(&rec, ins, s)?;
    }
    rec.flush_blocking().map_err(rr)?;
    rec.disconnect();
    Ok(path)
}

/// The hull (or parts), edges, portals, mouth, C, the sphere of radius r and the plots' frames.
fn statics(rec: &RecordingStream, ins: &Inspection) -> Result<(), LogError> {
    let colour = HULL;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP()).map_err(rr)?;
    let base = "world/vessel";
    for (k, m) in ins.meshes.iter().enumerate() {
        let path = if ins.meshes.len() == 1 { format!("{base}/hull") } else { format!("{base}/parts/{k}") };
        rec.log_static(path, &super::mesh(&m.vertices, &m.triangles, colour, 24)).map_err(rr)?;
    }
    if let Some(m) = &ins.source {
        rec.log_static(format!("{base}/source"), &super::mesh(&m.vertices, &m.triangles, SOURCE, 40)).map_err(rr)?;
    }
    let edges: Vec<[[f32; 3]; 2]> = ins.meshes.iter().flat_map(|m| m.edges.iter().map(|e| e.map(v3))).collect();
    let r = ins.radius as f32;
    rec.log_static(
        format!("{base}/edges"),
        &rerun::LineStrips3D::new(edges).with_colors([colour]).with_radii([0.004 * r]),
    )
    .map_err(rr)?;
    if !ins.portals.is_empty() {
        let rings: Vec<Vec<[f32; 3]>> = ins.portals.iter().map(|p| ring(p)).collect();
        rec.log_static(
            format!("{base}/portals"),
            &rerun::LineStrips3D::new(rings).with_colors([[250, 210, 60]]).with_radii([0.004 * r]),
        )
        .map_err(rr)?;
    }
    rec.log_static(
        format!("{base}/mouth"),
        &rerun::LineStrips3D::new([ring(&ins.mouth)]).with_colors([MOUTH]).with_radii([0.008 * r]),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/center"),
        &rerun::Points3D::new([[0.0f32; 3]])
            .with_radii([0.02 * r])
            .with_colors([[230, 230, 230]])
            .with_labels([format!("C (r = {:.3} cm)", ins.radius)]),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/sphere"),
        &rerun::Ellipsoids3D::from_half_sizes([[r; 3]])
            .with_colors([[150, 150, 150, 60]])
            .with_line_radii([0.0015 * r])
            .with_fill_mode(rerun::FillMode::MajorWireframe),
    )
    .map_err(rr)?;
    let [v_max, a_max] = plot_heights(ins);
    plot_frame(rec, "functions/volume", ins.radius, v_max, "v (cc)")?;
    plot_frame(rec, "functions/area", ins.radius, a_max, "A (cm²)")?;
    Ok(())
}

/// The function plots' heights: v up to the cavity's volume, A up to the sweep's largest area.
fn plot_heights(ins: &Inspection) -> [f64; 2] {
    let area_max = ins.samples.iter().flat_map(|s| s.area.iter().copied()).fold(0.0f64, f64::max);
    [ins.capacity.max(1e-12), (1.05 * area_max).max(1e-12)]
}

/// A round step for about `n` ticks over `span`: 1, 2 or 5 times a power of ten.
fn nice_step(span: f64, n: f64) -> f64 {
    let raw = span / n;
    let p = 10f64.powf(raw.log10().floor());
    let off = |m: &f64| (m * p / raw).ln().abs();
    [1.0, 2.0, 5.0, 10.0].into_iter().min_by(|a, b| off(a).total_cmp(&off(b))).unwrap_or(1.0) * p
}

/// A radius in screen points (the same at any zoom).
fn ui(points: f32) -> rerun::components::Radius {
    rerun::components::Radius::new_ui_points(points)
}

/// A tick value as text: as few decimals as the step needs.
fn tick(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let t = format!("{v:.decimals$}");
    if t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".into() } else { t }
}

/// A plot's frame at `base` (axes, ticks, grid and labels in scene units: H from −r to r across,
/// 0 to `y_max` up) and the transform that maps `base/data` (H cm, value) onto it.
fn plot_frame(rec: &RecordingStream, base: &str, r: f64, y_max: f64, y_title: &str) -> Result<(), LogError> {
    let (sx, sy) = (PW as f64 / (2.0 * r), PH as f64 / y_max);
    rec.log_static(
        format!("{base}/data"),
        &rerun::Transform3D::from_translation_scale([PW / 2.0, PH, 0.0], [sx as f32, -sy as f32, 1.0]),
    )
    .map_err(rr)?;
    let (mut lines, mut grid, mut at, mut labels) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    lines.push(vec![[0.0, 0.0], [0.0, PH], [PW, PH]]);
    let step = nice_step(2.0 * r, 6.0);
    let mut h = (-r / step).ceil() * step;
    while h <= r + 1e-9 * r {
        let x = ((h + r) * sx) as f32;
        lines.push(vec![[x, PH], [x, PH + 1.5]]);
        at.push([x, PH + 2.0]);
        labels.push(tick(h, step));
        h += step;
    }
    at.push([PW / 2.0, PH + 7.0]);
    labels.push("H (cm above C)".to_string());
    let step = nice_step(y_max, 5.0);
    let mut v = 0.0;
    while v <= y_max * (1.0 + 1e-9) {
        let y = PH - (v * sy) as f32;
        lines.push(vec![[-1.5, y], [0.0, y]]);
        grid.push(vec![[0.0, y], [PW, y]]);
        at.push([-7.0, y - 2.2]);
        labels.push(tick(v, step));
        v += step;
    }
    at.push([6.0, -7.0]);
    labels.push(y_title.to_string());
    rec.log_static(
        format!("{base}/grid"),
        &rerun::LineStrips2D::new(grid).with_colors([[60, 60, 66]]).with_radii([ui(0.5)]).with_draw_order(-10.0),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/axes"),
        &rerun::LineStrips2D::new(lines).with_colors([[200, 200, 200]]).with_radii([ui(1.0)]),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/labels"),
        &rerun::Points2D::new(at)
            .with_radii([0.01f32])
            .with_colors([[200, 200, 200]])
            .with_labels(labels)
            .with_show_labels(true),
    )
    .map_err(rr)?;
    Ok(())
}

/// A closed ring of points as a strip.
fn ring(points: &[DVec3]) -> Vec<[f32; 3]> {
    points.iter().chain(points.first()).map(|p| v3(*p)).collect()
}

/// Where tilt (θ, φ) falls on `map`'s image, in its pixel coordinates (x right, y down).
fn pixel(map: &TiltMap, theta: f64, phi: f64) -> [f32; 2] {
    let step = |v: &[f64]| if v.len() > 1 { v[1] - v[0] } else { 1.0 };
    let (dt, dp) = (step(&map.theta), step(&map.phi));
    [((phi - map.phi[0]) / dp + 0.5) as f32, ((theta - map.theta[0]) / dt + 0.5) as f32]
}

/// The value range a map is coloured over: 0 to its largest value (a tiny range for all zeros).
fn range(map: &TiltMap) -> [f64; 2] {
    let hi = map.values.iter().copied().filter(|v| v.is_finite()).fold(0.0f32, f32::max) as f64;
    [0.0, if hi > 0.0 { hi } else { 1e-12 }]
}

fn colormap(p: Palette) -> rerun::components::Colormap {
    match p {
        Palette::Quantity => rerun::components::Colormap::Viridis,
        Palette::Error => rerun::components::Colormap::Inferno,
    }
}

/// The image, its legend (a strip of the same colours with labelled values), θ and φ ticks.
fn log_map(rec: &RecordingStream, map: &TiltMap) -> Result<(), LogError> {
    let (w, h) = (map.phi.len() as u32, map.theta.len() as u32);
    let base = format!("maps/{}", map.name);
    let [lo, hi] = range(map);
    let bytes: Vec<u8> = map.values.iter().flat_map(|v| v.to_le_bytes()).collect();
    rec.log_static(
        format!("{base}/image"),
        &rerun::DepthImage::from_data_type_and_bytes(bytes, [w, h], rerun::ChannelDatatype::F32)
            .with_meter(1.0)
            .with_colormap(colormap(map.palette))
            .with_depth_range([lo, hi]),
    )
    .map_err(rr)?;
    // Sizes in image pixels, so that every map reads alike whatever its resolution.
    let u = h as f32 / 36.0;
    let (lw, gap) = (2.0 * u, 2.0 * u);
    let n = 64u32;
    let strip: Vec<u8> = (0..n)
        .flat_map(|i| {
            let v = (hi - (hi - lo) * (i as f64 + 0.5) / n as f64) as f32;
            v.to_le_bytes()
        })
        .collect();
    rec.log_static(
        format!("{base}/legend"),
        &rerun::Transform3D::from_translation_scale([w as f32 + gap, 0.0, 0.0], [lw, h as f32 / n as f32, 1.0]),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/legend"),
        &rerun::DepthImage::from_data_type_and_bytes(strip, [1, n], rerun::ChannelDatatype::F32)
            .with_meter(1.0)
            .with_colormap(colormap(map.palette))
            .with_depth_range([lo, hi]),
    )
    .map_err(rr)?;
    let x = w as f32 + gap + lw;
    let mut ticks: Vec<[[f32; 2]; 2]> = Vec::new();
    let mut at: Vec<[f32; 2]> = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    // The viewer draws a label centred below its point: the points sit half a label above (and
    // beside) their ticks, in units of u as the views are framed (`layout`).
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let y = (h as f64 * f) as f32;
        ticks.push([[x, y], [x + u, y]]);
        at.push([x + 8.0 * u, y - 1.8 * u]);
        labels.push(cc(hi - (hi - lo) * f));
    }
    for theta in [90.0, 45.0, 0.0, -45.0, -90.0] {
        let [_, y] = pixel(map, theta, map.phi[0]);
        ticks.push([[-u, y], [0.0, y]]);
        at.push([-6.5 * u, y - 1.8 * u]);
        labels.push(format!("θ {theta}°"));
    }
    for phi in [-180.0, -90.0, 0.0, 90.0, 180.0] {
        let [x, _] = pixel(map, map.theta[0], phi);
        let x = x.min(w as f32);
        ticks.push([[x, h as f32], [x, h as f32 + u]]);
        at.push([x, h as f32 + 2.0 * u]);
        labels.push(format!("φ {phi}°"));
    }
    rec.log_static(
        format!("{base}/ticks"),
        &rerun::LineStrips2D::new(ticks).with_colors([[200, 200, 200]]).with_radii([ui(1.0)]),
    )
    .map_err(rr)?;
    rec.log_static(
        format!("{base}/labels"),
        &rerun::Points2D::new(at)
            .with_radii([0.01 * u])
            .with_colors([[200, 200, 200]])
            .with_labels(labels)
            .with_show_labels(true),
    )
    .map_err(rr)?;
    Ok(())
}

/// A volume for a label: four significant digits (two in e-notation below 0.01 cc).
fn cc(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0 cc".into()
    } else if a < 0.01 {
        format!("{v:.2e} cc")
    } else {
        format!("{v:.*} cc", (3 - a.log10().floor() as i32).max(0) as usize)
    }
}

const CONVEX_FUNCTIONS: &str = "**v(H)**: the volume (cc) held below the level H (cm above C, from −r to r) at the \
     current tilt. Blue up to the overflow level F_y; grey beyond it, where v stays at Vm (the rest spills). The red \
     dot is F.\n\n**A(H)**: the area (cm²) of the liquid surface at level H, the slope of v(H); 0 beyond F_y.\n\n";

const COMPOUND_FUNCTIONS: &str = "**v(H)**: the volume (cc) below the level H (cm above C, from −r to r) of liquid \
     filling the cavity from its lowest point (each part reached through a portal lying below H), as `vessel query` \
     answers a height. Blue up to F_y, the mouth's lowest point; grey beyond it (liquid there would spill at F). The \
     red dot is F at Vm, everything the vessel holds when poured without end: more than v(F_y) where the way to the \
     mouth passes a saddle above F_y. The blue surfaces in the vessel view are those bodies.\n\n\
     **A(H)**: the area (cm²) of that liquid's surface at level H, the slope of v(H); grey beyond F_y.\n\n";

/// `meta/about` (what each view shows) and `meta/maps` (the maps' rows and columns, JSON).
fn log_docs(rec: &RecordingStream, ins: &Inspection) -> Result<(), LogError> {
    let sweep_phi = ins.samples.first().map_or(0.0, |s| s.phi);
    let mut about = format!(
        "# Vessel {name}\n\nFrom `{file}` by `{cmd}`. Lengths in cm, volumes in cc; heights H are relative to C along \
         world up.\n\n\
         **Timeline `tilt`**: the vessel tips about the world z axis from θ = 0° to θ = 180° (upright to upside down \
         when φ = 0°), one sample per degree, with φ = {sweep_phi}° (`--phi`; as in the paper, first φ about x, then θ \
         about z). It plays in a loop; pause it (space) and drag the time bar to scrub.\n\n\
         **Vessel** (3-D, y up): the vessel turned to the current tilt about C; its hull (faint, feature edges drawn), \
         the mouth, C (the centre of the smallest sphere holding the vessel) and that sphere, of radius r = {r:.3} cm. \
         Blue: the fullest liquid surface at this tilt, the level of the overflow point F (red, labelled with Vm): \
         a drop more and the vessel spills at F.\n\n\
         {functions}\
         Both plots keep their scales while the tilt changes: v up to the cavity's whole volume, A up to the \
         largest area of the sweep.\n\n",
        functions = if ins.compound { COMPOUND_FUNCTIONS } else { CONVEX_FUNCTIONS },
        name = ins.name,
        file = ins.file,
        cmd = ins.command,
        r = ins.radius,
    );
    about.push_str(
        "**Maps** (one pixel per tilt over every tilt: θ from 90° at the top to −90° at the bottom, φ from −180° at \
         the left to 180° at the right; ticks on the left and bottom edges): the colour strip on the right is the \
         legend, from 0 at the bottom to the largest value at the top. Hover a pixel to read its value in cc (it is \
         logged as a depth image, so the viewer may call it a depth). The cross marks the timeline's current tilt.\n\n",
    );
    for m in &ins.maps {
        about.push_str(&format!(
            "- **{}**: {} ({} × {} pixels, largest {:.4} cc).\n",
            m.title,
            m.note,
            m.theta.len(),
            m.phi.len(),
            range(m)[1]
        ));
    }
    if let Some(why) = &ins.no_tables {
        about.push_str(&format!("\n**Tables**: {why}\n"));
    }
    if let Some(m) = &ins.source {
        about.push_str(&format!(
            "\n**The mesh as read** (`world/vessel/source`, faint orange): the file's {} triangles in decant's \
             units and axes, before repair and cut, beside the cavity decant made of it (grey parts, white mouth). \
             `decant vessel info` lists the repairs.\n",
            m.triangles.len()
        ));
    }
    rec.log_static("meta/about", &rerun::TextDocument::from_markdown(about)).map_err(rr)?;
    if let Some(why) = &ins.no_tables {
        rec.log_static("meta/tables", &rerun::TextDocument::from_markdown(format!("# Tables\n\n{why}\n")))
            .map_err(rr)?;
    }
    let maps: serde_json::Value = ins
        .maps
        .iter()
        .map(|m| (m.name.clone(), serde_json::json!({ "theta": m.theta, "phi": m.phi, "title": m.title })))
        .collect::<serde_json::Map<_, _>>()
        .into();
    rec.log_static("meta/maps", &rerun::TextDocument::new(maps.to_string()).with_media_type(rerun::MediaType::TEXT))
        .map_err(rr)?;
    Ok(())
}

/// One tilt: the vessel's transform, the fullest surface, F, v(H), A(H) and the maps' markers.
fn log_sample(rec: &RecordingStream, ins: &Inspection, s: &TiltSample) -> Result<(), LogError> {
    rec.set_time_sequence("tilt", s.theta);
    rec.log("world/vessel", &rerun::Transform3D::from_rotation(s.rotation.as_quat())).map_err(rr)?;
    let r = ins.radius as f32;
    let rings: Vec<&Vec<DVec3>> = s.surface.iter().filter(|p| p.len() >= 3).collect();
    if rings.is_empty() {
        rec.log("world/vessel/surface", &rerun::Clear::flat()).map_err(rr)?;
    } else {
        let strips: Vec<Vec<[f32; 3]>> = rings.iter().map(|p| ring(p)).collect();
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for p in &rings {
            let first = positions.len() as u32;
            positions.extend(p.iter().map(|x| v3(*x)));
            triangles.extend((1..p.len() as u32 - 1).map(|i| [first, first + i, first + i + 1]));
        }
        let outline = rerun::LineStrips3D::new(strips).with_colors([OUTLINE]).with_radii([0.006 * r]);
        let fill = rerun::Mesh3D::new(positions).with_triangle_indices(triangles).with_albedo_factor(SURFACE);
        rec.log("world/vessel/surface", &[&outline as &dyn rerun::AsComponents, &fill]).map_err(rr)?;
    }
    if s.liquid.triangles.is_empty() {
        rec.log("world/vessel/liquid", &rerun::Clear::flat()).map_err(rr)?;
    } else {
        let c = SURFACE;
        rec.log("world/vessel/liquid", &super::mesh(&s.liquid.positions, &s.liquid.triangles, [c[0], c[1], c[2]], 70))
            .map_err(rr)?;
    }
    rec.log(
        "world/vessel/overflow",
        &rerun::Points3D::new([v3(s.overflow)])
            .with_radii([0.03 * r])
            .with_colors([RED])
            .with_labels([format!("F (Vm {})", cc(s.max_volume))]),
    )
    .map_err(rr)?;
    let xy = |k: usize, values: &[f64]| [s.heights[k] as f32, values[k] as f32];
    let n = s.heights.len();
    let top = s.overflow_height;
    let held: Vec<[f32; 2]> = (0..n).filter(|&k| s.heights[k] <= top).map(|k| xy(k, &s.volume)).collect();
    let above: Vec<[f32; 2]> = (0..n).filter(|&k| s.heights[k] >= top).map(|k| xy(k, &s.volume)).collect();
    let area: Vec<[f32; 2]> = (0..n).filter(|&k| s.heights[k] <= top).map(|k| xy(k, &s.area)).collect();
    let area_above: Vec<[f32; 2]> = (0..n).filter(|&k| s.heights[k] >= top).map(|k| xy(k, &s.area)).collect();
    let radius = [ui(1.5)];
    for (path, points, colour) in [
        ("functions/volume/data/held", held, [60, 140, 255]),
        ("functions/volume/data/above_F", above, [130, 130, 130]),
        ("functions/area/data/curve", area, [255, 140, 40]),
        ("functions/area/data/above_F", area_above, [130, 130, 130]),
    ] {
        rec.log(path, &rerun::LineStrips2D::new([points]).with_colors([colour]).with_radii(radius)).map_err(rr)?;
    }
    let a_top = (0..n).rev().find(|&k| s.heights[k] <= top).map_or(0.0, |k| s.area[k]);
    // The dot at F; its label centred below a point kept off the plot's sides (labels are drawn
    // centred on their point, about 0.4 r wide either side at the framing of `layout`).
    // Below the dot in the plot's upper half, above it in the lower half.
    let label_x = (top as f32).clamp(-0.55 * r, 0.55 * r);
    let [v_max, a_max] = plot_heights(ins);
    for (base, y, y_max, label) in [
        ("functions/volume/data", s.max_volume, v_max, format!("F: H {:.3} cm, Vm {}", top, cc(s.max_volume))),
        ("functions/area/data", a_top, a_max, format!("F: H {:.3} cm, A {:.2} cm²", top, a_top)),
    ] {
        let label_y = if y > 0.5 * y_max { y } else { y + 0.13 * y_max };
        rec.log(
            format!("{base}/marks"),
            &rerun::Points2D::new([[top as f32, y as f32]]).with_radii([ui(4.0)]).with_colors([RED]),
        )
        .map_err(rr)?;
        rec.log(
            format!("{base}/label"),
            &rerun::Points2D::new([[label_x, label_y as f32]])
                .with_radii([ui(0.1)])
                .with_colors([RED])
                .with_labels([label])
                .with_show_labels(true),
        )
        .map_err(rr)?;
    }
    for map in &ins.maps {
        let [x, y] = pixel(map, s.on_map[0], s.on_map[1]);
        let u = map.theta.len() as f32 / 36.0;
        rec.log(
            format!("maps/{}/tilt", map.name),
            &rerun::LineStrips2D::new([[[x - 1.5 * u, y], [x + 1.5 * u, y]], [[x, y - 1.5 * u], [x, y + 1.5 * u]]])
                .with_colors([[255, 255, 255]])
                .with_radii([ui(1.5)]),
        )
        .map_err(rr)?;
    }
    Ok(())
}

/// A view as a container, with its blueprint path (where its properties are logged).
fn placed(view: impl Into<rerun::blueprint::ContainerLike>) -> (rerun::blueprint::ContainerLike, rerun::EntityPath) {
    let view = view.into();
    let path = match &view {
        rerun::blueprint::ContainerLike::View(v) => v.blueprint_path(),
        _ => unreachable!("a view converts to ContainerLike::View"),
    };
    (view, path)
}

/// The property framing a 2-D view on `range` (scene units).
fn bounds2d(range: rerun::datatypes::Range2D) -> rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D {
    rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D::new(
        rerun::external::re_sdk_types::blueprint::components::VisualBounds2D(range),
    )
}

/// A view property to log into the blueprint: (the view's blueprint path, the property).
type Property = (rerun::EntityPath, &'static str, Box<dyn rerun::AsComponents>);

/// The layout: the vessel (and the about text as a tab), the two function plots, the maps; the
/// 3-D eye and each map's framing; the time panel on `tilt`, playing in a loop.
fn layout(ins: &Inspection) -> (Blueprint, Vec<Property>) {
    let mut props: Vec<Property> = Vec::new();
    let (vessel, path) = placed(Spatial3DView::new("Vessel at the current tilt").with_origin("/world"));
    let r = ins.radius;
    props.push((path, "EyeControls3D", Box::new(super::eye(&[DVec3::splat(-1.15 * r), DVec3::splat(1.15 * r)]))));
    let left: rerun::blueprint::ContainerLike = Tabs::new([
        vessel,
        rerun::blueprint::TextDocumentView::new("About these views").with_origin("/meta/about").into(),
    ])
    .into();
    let mut plots: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    for (title, origin) in [
        ("v(H) at the current tilt: volume below the level H", "/functions/volume"),
        ("A(H) at the current tilt: the surface's area at H", "/functions/area"),
    ] {
        let (view, path) = placed(Spatial2DView::new(title).with_origin(origin));
        let bounds = rerun::datatypes::Range2D {
            x_range: [-14.0, PW as f64 + 6.0].into(),
            y_range: [-10.0, PH as f64 + 10.0].into(),
        };
        props.push((path, "VisualBounds2D", Box::new(bounds2d(bounds))));
        plots.push(view);
    }
    let plots = Vertical::new(plots);
    let mut maps: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    for m in &ins.maps {
        let (view, path) = placed(Spatial2DView::new(m.title.clone()).with_origin(format!("/maps/{}", m.name)));
        let (w, h) = (m.phi.len() as f64, m.theta.len() as f64);
        let u = h / 36.0;
        let bounds = rerun::datatypes::Range2D {
            x_range: [-12.0 * u, w + 21.0 * u].into(),
            y_range: [-3.0 * u, h + 6.0 * u].into(),
        };
        props.push((path, "VisualBounds2D", Box::new(bounds2d(bounds))));
        maps.push(view);
    }
    if ins.no_tables.is_some() {
        maps.push(rerun::blueprint::TextDocumentView::new("Tables").with_origin("/meta/tables").into());
    }
    let layout = Blueprint::new(
        Horizontal::new([left, plots.into(), Vertical::new(maps).into()]).with_column_shares([1.1f32, 1.2, 1.0]),
    )
    .with_blueprint_panel(rerun::blueprint::BlueprintPanel::from_state(PanelState::Collapsed))
    .with_selection_panel(rerun::blueprint::SelectionPanel::from_state(PanelState::Collapsed))
    .with_time_panel(
        rerun::blueprint::TimePanel::new()
            .with_state(PanelState::Collapsed)
            .with_timeline("tilt")
            .with_fps(30.0)
            .with_play_state(rerun::blueprint::components::PlayState::Playing)
            .with_loop_mode(rerun::blueprint::components::LoopMode::All),
    );
    (layout, props)
}
