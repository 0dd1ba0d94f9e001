//! The viewer layout a recording comes with: the blueprint, its 3-D view's eye, the plots' filters.

use super::*;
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
) -> Result<(), LogError> {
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

use rerun::external::re_sdk_types::blueprint::archetypes::{PlotLegend, ScalarAxis};

/// A plot's legend and, when the legend shows, its value axis.
pub(super) type Legend = (PlotLegend, Option<ScalarAxis>);

/// A plot's height in the default layout at a 1400 × 900 window, px (three rows beside the 3-D
/// view).
pub const PLOT_HEIGHT: f64 = 190.0;

/// Vessels up to this many are all in the default plots; beyond, the [`ACTIVE`] most active.
pub const HANDFUL: usize = 6;
/// The vessels the default plots show in a larger scene (every vessel is still logged).
pub const ACTIVE: usize = 5;

/// Samples of a plot's series, (time, value), for placing its legend: `None` before any.
pub(super) type Samples<'a> = &'a dyn Fn(&str) -> Option<Vec<(f64, f64)>>;

/// A plot's legend and value axis: a legend of `entries` lines (about 22 px each) in a plot
/// [`PLOT_HEIGHT`] tall is shown when it takes at most half of it, in the top corner over the side
/// whose top the series `points` (time, value) leave emptier, and the value axis gets that much
/// headroom above the data so the legend covers none of it; otherwise the legend is hidden (a
/// series' name is on hover) and the axis is left to the viewer.
pub(super) fn legend(points: &[(f64, f64)], entries: usize) -> Legend {
    use rerun::external::re_sdk_types::blueprint::components::Corner2D;
    let share = (22.0 * entries as f64 + 14.0) / PLOT_HEIGHT;
    let range = |f: fn(&(f64, f64)) -> f64| {
        points.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
    };
    let ((t0, t1), (v0, v1)) = (range(|p| p.0), range(|p| p.1));
    if share > 0.5 || points.is_empty() {
        return (PlotLegend::new().with_corner(Corner2D::LeftTop).with_visible(share <= 0.5), None);
    }
    // The side whose top third (in time) has fewer points in the top third (in value).
    let (dt, dv) = ((t1 - t0).max(1e-12) / 3.0, (v1 - v0).max(1e-12) / 3.0);
    let top = |left: bool| {
        points.iter().filter(|p| p.1 >= v1 - dv && if left { p.0 <= t0 + dt } else { p.0 >= t1 - dt }).count()
    };
    let corner = if top(false) < top(true) { Corner2D::RightTop } else { Corner2D::LeftTop };
    let span = (v1 - v0).max(v1.abs().max(1.0) * 1e-3);
    let pad = 0.03 * span;
    let axis = ScalarAxis::new().with_range([v0 - pad, v0 + span / (1.0 - share) + pad]);
    (PlotLegend::new().with_corner(corner).with_visible(true), Some(axis))
}

/// What the layout shows: the vessels in the plots, and how many there are.
pub(super) struct Shown<'a> {
    /// Vessel ids.
    pub ids: &'a [String],
    /// Per vessel, its parts (a convex vessel: 0).
    pub parts: &'a [usize],
    /// The vessels in the plots, most active first.
    pub vessels: &'a [usize],
    /// Per vessel, whether its outflow is a weir (it has a head).
    pub weir: &'a [bool],
}

/// The event line of a scene whose plots show only some vessels: how to open any other.
pub(super) fn shown_line(total: usize) -> Option<String> {
    (total > HANDFUL).then(|| {
        format!(
            "the plots show the {ACTIVE} most active of {total} vessels (chosen at the end of the run); every vessel is logged at plots/vessels/<id>: open the streams panel (top right) and drag one into a plot"
        )
    })
}

/// The vessels the plots show, most `activity` (cc moved in and out) first and the first ones on
/// a tie: every one up to [`HANDFUL`], else the [`ACTIVE`] most active.
pub(super) fn most_active(activity: &[f64]) -> Vec<usize> {
    // Most active first: the views list the series in this order.
    let mut order: Vec<usize> = (0..activity.len()).collect();
    order.sort_by(|&a, &b| activity[b].total_cmp(&activity[a]).then(a.cmp(&b)));
    if order.len() > HANDFUL {
        order.truncate(ACTIVE);
    }
    order
}

/// The default layout: the 3-D world large, plots beside it (the fill of each shown vessel, their
/// volumes below, the levels and the rest as tabs), events below; the 3-D view's blueprint path;
/// and each plot's legend and value axis from the series `samples` ([`legend`]).
pub(super) fn blueprint(
    streams: &Streams,
    shown: &Shown,
    samples: Samples,
) -> (Blueprint, rerun::EntityPath, Vec<(rerun::EntityPath, Legend)>) {
    let (ids, total) = (shown.ids, shown.ids.len());
    let which = |name: &str| {
        if total <= HANDFUL {
            name.to_string()
        } else {
            format!("{name}, {} most active of {total}", shown.vessels.len())
        }
    };
    // Entity filters take `**` only at the end: name each vessel's series.
    let fill: Vec<String> = shown.vessels.iter().map(|&j| format!("+ /plots/vessels/{}/fill", ids[j])).collect();
    // Volumes of the shown vessels (displaced only where the plan keeps it), a compound vessel's
    // per part.
    let volumes_of = |j: usize| -> Vec<String> {
        let id = &ids[j];
        let quantities: &[&str] =
            if streams.displaced[j] { &["volume", "max_volume", "displaced"] } else { &["volume", "max_volume"] };
        quantities
            .iter()
            .map(move |q| format!("+ /plots/vessels/{id}/{q}"))
            .chain((0..shown.parts[j]).map(move |k| format!("+ /plots/vessels/{id}/parts/{k}/volume")))
            .collect()
    };
    // A weir's head (cm, like the level) beside it.
    let levels: Vec<String> = shown
        .vessels
        .iter()
        .flat_map(|&j| {
            let head = shown.weir[j].then(|| format!("+ /plots/vessels/{}/head", ids[j]));
            std::iter::once(format!("+ /plots/vessels/{}/height", ids[j])).chain(head)
        })
        .collect();
    // Fill and volumes always in sight; the levels, the accounting and the other families as
    // tabs below them.
    let mut more: Vec<rerun::blueprint::ContainerLike> = Vec::new();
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
    // Each time-series view with its legend and value axis from its series' samples ([`legend`]).
    let mut legends = Vec::new();
    let mut plot = |name: String, origin: &str, contents: Vec<String>| {
        let points: Vec<(f64, f64)> =
            contents.iter().filter_map(|f| samples(f.trim_start_matches("+ /"))).flatten().collect();
        let legend = legend(&points, contents.len());
        let view = TimeSeriesView::new(name).with_origin(origin).with_contents(contents);
        let view = rerun::blueprint::ContainerLike::from(view);
        if let rerun::blueprint::ContainerLike::View(v) = &view {
            legends.push((v.blueprint_path(), legend));
        }
        view
    };
    let accounting: Vec<String> = super::recorder::LIQUID.iter().map(|n| format!("+ /plots/liquid/{n}")).collect();
    more.insert(0, plot("Liquid accounting (cc)".into(), "/plots/liquid", accounting));
    more.insert(0, plot(which("Levels (cm above C)"), "/plots/vessels", levels));
    // Two or three vessels: a volume plot each, side by side (each on its own axis, so a
    // bottle beside a tank reads); otherwise one plot of the shown vessels.
    let volumes: Vec<(String, Vec<String>)> = if (2..=3).contains(&shown.vessels.len()) {
        shown.vessels.iter().map(|&j| (format!("{} volumes (cc)", ids[j]), volumes_of(j))).collect()
    } else {
        vec![(which("Volumes (cc)"), shown.vessels.iter().flat_map(|&j| volumes_of(j)).collect())]
    };
    let mut side: Vec<rerun::blueprint::ContainerLike> =
        vec![plot(which("Fill (held ÷ capacity)"), "/plots/vessels", fill)];
    let mut row: Vec<rerun::blueprint::ContainerLike> =
        volumes.into_iter().map(|(n, c)| plot(n, "/plots/vessels", c)).collect();
    side.push(if row.len() == 1 { row.remove(0) } else { Horizontal::new(row).into() });
    side.push(rerun::blueprint::Tabs::new(more).into());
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
    (layout, path, legends)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::re_sdk_types::blueprint::components::Corner2D;
    use rerun::external::re_sdk_types::components::Range1D;
    use rerun::external::re_sdk_types::components::Visible;

    fn corner_and_range(points: &[(f64, f64)], entries: usize) -> (Option<Corner2D>, Option<[f64; 2]>) {
        use rerun::external::re_sdk_types::Loggable;
        let (legend, axis) = super::legend(points, entries);
        let corner = legend.corner.and_then(|b| Corner2D::from_arrow(&b.array).ok()?.first().copied());
        let visible = legend.visible.and_then(|b| Visible::from_arrow(&b.array).ok()?.first().copied());
        assert_eq!(visible.map(|v| v.0.0), Some(axis.is_some()), "a legend shows exactly when it gets headroom");
        let range = axis.and_then(|a| a.range).and_then(|b| Range1D::from_arrow(&b.array).ok()?.first().map(|r| r.0.0));
        (corner, range)
    }

    /// A filling curve (low at the left, high at the right) puts the legend at the left top; a
    /// draining one at the right top; either way the axis reaches so far above the data that
    /// the legend's share of the plot stays clear of it.
    #[test]
    fn the_legend_sits_over_the_quieter_side_with_headroom_above_the_data() {
        let filling: Vec<(f64, f64)> = (0..=40).map(|k| (k as f64, 10.0 * k as f64)).collect();
        let draining: Vec<(f64, f64)> = (0..=40).map(|k| (k as f64, 400.0 - 10.0 * k as f64)).collect();
        for (points, expected) in [(&filling, Corner2D::LeftTop), (&draining, Corner2D::RightTop)] {
            let (corner, range) = corner_and_range(points, 2);
            assert_eq!(corner, Some(expected));
            let [lo, hi] = range.expect("an axis range");
            let share = (22.0 * 2.0 + 14.0) / PLOT_HEIGHT;
            // The top `share` of the axis is above every point.
            assert!(lo <= 0.0 && hi - share * (hi - lo) >= 400.0, "[{lo}, {hi}]");
        }
        // Too many series for the plot: no legend, the axis left alone.
        assert_eq!(corner_and_range(&filling, 12).1, None);
    }

    #[test]
    fn a_large_scene_shows_the_most_active_vessels_a_small_one_all() {
        assert_eq!(most_active(&[0.0, 5.0, 1.0]), vec![1, 2, 0]);
        let many: Vec<f64> = (0..40).map(|k| ((k * 7) % 40) as f64).collect();
        let shown = most_active(&many);
        assert_eq!(shown.len(), ACTIVE);
        assert!(shown.iter().all(|&j| many[j] >= 35.0), "{shown:?}");
        assert!(shown_line(40).is_some() && shown_line(HANDFUL).is_none());
    }
}
