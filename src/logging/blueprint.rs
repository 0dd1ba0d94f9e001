//! The viewer layout a recording comes with: the blueprint, its 3-D view's eye, the plots' filters.

use super::*;
use crate::error::Error;
use crate::plan::Streams;
use crate::session::Session;
use glam::DVec3;
use rerun::RecordingStream;
use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, Spatial3DView, TextLogView, TimeSeriesView, Vertical};
use rerun::external::re_sdk_types::blueprint::components::PanelState;

/// The box (min, max corners, world cm) of what a session shows: every vessel's enclosing
/// sphere at every frame time (at most 2000 of them, evenly spread) and the faucets.
pub(super) fn scene_bounds(session: &Session, frames: u64) -> [DVec3; 2] {
    let frames = frames.max(1);
    let step = frames.div_ceil(2000).max(1);
    let mut b = [DVec3::INFINITY, DVec3::NEG_INFINITY];
    for sv in &session.vessels {
        let r = DVec3::splat(sv.vessel.radius);
        for k in (0..=frames).step_by(step as usize).chain([frames]) {
            let c = sv.track.at(k as f64 * session.dt()).center;
            b = [b[0].min(c - r), b[1].max(c + r)];
        }
    }
    for f in &session.faucets {
        b = [b[0].min(f.position), b[1].max(f.position)];
    }
    if !b[0].is_finite() {
        b = [DVec3::splat(-10.0), DVec3::splat(10.0)];
    }
    b
}

/// A three-quarter view of `bounds`, y up, far enough to show all of it.
pub(super) fn eye(bounds: &[DVec3; 2]) -> rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D {
    let centre = 0.5 * (bounds[0] + bounds[1]);
    let half = (0.5 * (bounds[1] - bounds[0]).length()).max(1.0);
    let dir = DVec3::new(1.0, 0.75, 1.4).normalize();
    rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D::new()
        .with_position(v3(centre + dir * 2.4 * half))
        .with_look_target(v3(centre))
        .with_eye_up([0.0f32, 1.0, 0.0])
}

/// Send `layout` to `rec` (staged under application id `app`) with view properties the Rust SDK's
/// views do not take in 0.36.3 (a 3-D eye, 2-D bounds): each `(view, name, property)` is logged
/// at `view/name` into the same blueprint store before the layout is activated.
pub(crate) fn send_blueprint(
    rec: &RecordingStream,
    app: &'static str,
    layout: &Blueprint,
    properties: &[(rerun::EntityPath, &'static str, &dyn rerun::AsComponents)],
) -> Result<(), Error> {
    use rerun::log::LogMsg;
    let (staging, storage) = rerun::RecordingStreamBuilder::new(app).memory().map_err(rr)?;
    layout
        .send(&staging, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true })
        .map_err(rr)?;
    let (mut msgs, mut activation) = (Vec::new(), None);
    for m in storage.take() {
        match m {
            LogMsg::BlueprintActivationCommand(c) => activation = Some(c),
            m if m.store_id().kind() == rerun::StoreKind::Blueprint => msgs.push(m),
            _ => {}
        }
    }
    let Some(activation) = activation else { return Err(rr("the blueprint was not activated")) };
    let (extra, extra_storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(activation.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(rr)?;
    extra.set_time_sequence("blueprint", 0);
    for (view, name, property) in properties {
        extra.log(view / *name, *property).map_err(rr)?;
    }
    extra.flush_blocking().map_err(rr)?;
    msgs.extend(extra_storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// The default layout: the 3-D world large, plots beside it, events below; and the 3-D view's
/// blueprint path.
pub(super) fn blueprint(streams: &Streams, ids: &[String], parts: &[usize]) -> (Blueprint, rerun::EntityPath) {
    // Entity filters take `**` only at the end: name each vessel's series.
    // Displaced volumes only for the vessels whose stream the plan keeps.
    let volumes: Vec<String> = ids
        .iter()
        .zip(&streams.displaced)
        .flat_map(|(id, &displaced)| {
            let quantities: &[&str] =
                if displaced { &["volume", "max_volume", "displaced"] } else { &["volume", "max_volume"] };
            quantities.iter().map(move |q| format!("+ /plots/vessels/{id}/{q}"))
        })
        .chain(bodies(ids, parts, "volume"))
        .collect();
    let levels: Vec<String> =
        ids.iter().map(|id| format!("+ /plots/vessels/{id}/height")).chain(bodies(ids, parts, "height")).collect();
    // Volumes and levels always in sight; the other families as tabs below them, so that each
    // plot keeps a third of the column (at 1400 × 900, about 250 px) and its legend fits.
    let mut more: Vec<rerun::blueprint::ContainerLike> =
        vec![TimeSeriesView::new("Liquid accounting (cc)").with_origin("/plots/liquid").into()];
    if streams.tables {
        more.push(TimeSeriesView::new("Table error against exact (cc)").with_origin("/lut").into());
        more.push(Spatial2DView::new("Table v(H) at the current tilt (H cm, V cc)").with_origin("/lut").into());
    }
    let swings: Vec<String> = ids
        .iter()
        .zip(&streams.swinging)
        .filter(|(_, s)| **s)
        .flat_map(|(id, _)| {
            [format!("+ /plots/vessels/{id}/acceleration/**"), format!("+ /plots/vessels/{id}/surface_tilt")]
        })
        .collect();
    if !swings.is_empty() {
        more.push(
            TimeSeriesView::new("Swinging surface (acceleration cm/s², tilt °)")
                .with_origin("/plots/vessels")
                .with_contents(swings)
                .into(),
        );
    }
    if streams.uphold {
        more.push(TimeSeriesView::new("Uphold solver (iterations, residual cc)").with_origin("/solver").into());
        more.push(Spatial2DView::new("Convergence (iteration, log10 |residual|)").with_origin("/solver").into());
    }
    let side: Vec<rerun::blueprint::ContainerLike> = vec![
        TimeSeriesView::new("Volumes (cc)").with_origin("/plots/vessels").with_contents(volumes).into(),
        TimeSeriesView::new("Levels (cm above C)").with_origin("/plots/vessels").with_contents(levels).into(),
        if more.len() == 1 { more.remove(0) } else { rerun::blueprint::Tabs::new(more).into() },
    ];
    let n = side.len();
    let world = rerun::blueprint::ContainerLike::from(Spatial3DView::new("World").with_origin("/world"));
    let path = match &world {
        rerun::blueprint::ContainerLike::View(v) => v.blueprint_path(),
        _ => unreachable!("a view converts to ContainerLike::View"),
    };
    let layout = Blueprint::new(
        Vertical::new([
            Horizontal::new([world, Vertical::new(side).with_row_shares(vec![1.0f32; n]).into()])
                .with_column_shares([3.0f32, 2.0])
                .into(),
            TextLogView::new("Events").with_origin("/events").into(),
        ])
        .with_row_shares([4.0f32, 1.0]),
    )
    // The scene and the plots get the window; the blueprint, selection and streams panels are a
    // click away (the time bar stays).
    .with_blueprint_panel(rerun::blueprint::BlueprintPanel::from_state(PanelState::Collapsed))
    .with_selection_panel(rerun::blueprint::SelectionPanel::from_state(PanelState::Collapsed))
    .with_time_panel(rerun::blueprint::TimePanel::new().with_state(PanelState::Collapsed));
    (layout, path)
}

/// The filters of compound vessels' body series `quantity` (`plots/vessels/{id}/bodies/{k}/…`).
pub(super) fn bodies<'a>(
    ids: &'a [String],
    parts: &'a [usize],
    quantity: &'a str,
) -> impl Iterator<Item = String> + 'a {
    ids.iter()
        .zip(parts)
        .flat_map(move |(id, &n)| (0..n).map(move |k| format!("+ /plots/vessels/{id}/bodies/{k}/{quantity}")))
}
