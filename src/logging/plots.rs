//! The report plots as recordings: a log–log scatter drawn as a page (`decant report accuracy --save`).

use super::*;
use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView};
use rerun::external::re_sdk_types::blueprint::components::PanelState;
use std::path::Path;

/// One labelled point of a series: (x, y, label).
pub type Point = (f64, f64, String);

/// A series: its legend entry, its colour (an index) and marker (0 circle, 1 square, 2 diamond).
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Colour index.
    pub colour: usize,
    /// Marker index.
    pub marker: usize,
    /// The points.
    pub points: Vec<Point>,
}

/// Log–log axes fitted to some series: whole decades around the data, one decade below the
/// smallest y for the floor where exact (0) answers sit, mapped onto a plot area of a page whose
/// y runs downward (SVG, and Rerun's 2-D views).
#[derive(Clone, Copy, Debug)]
pub struct Axes {
    /// Decades of x shown: 10^x0 … 10^x1.
    pub x0: f64,
    /// See `x0`.
    pub x1: f64,
    /// Decades of y shown (y0 is the floor).
    pub y0: f64,
    /// See `y0`.
    pub y1: f64,
    /// The plot area: left, top, width, height (page units).
    pub area: [f64; 4],
}

impl Axes {
    /// Axes for `series` in the plot area `area` (left, top, width, height).
    pub fn fit(series: &[Series], area: [f64; 4]) -> Axes {
        let all = || series.iter().flat_map(|s| s.points.iter());
        let decades = |v: &mut dyn Iterator<Item = f64>| -> (f64, f64) {
            let (lo, hi) = v
                .filter(|x| *x > 0.0 && x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.log10()), b.max(x.log10())));
            if lo.is_finite() { (lo.floor(), hi.ceil().max(lo.floor() + 1.0)) } else { (0.0, 1.0) }
        };
        let (x0, x1) = decades(&mut all().map(|p| p.0));
        let (y0, y1) = decades(&mut all().map(|p| p.1));
        Axes { x0, x1, y0: y0 - 1.0, y1, area }
    }

    /// Page x of the value x.
    pub fn sx(&self, x: f64) -> f64 {
        self.area[0] + (x.log10() - self.x0) / (self.x1 - self.x0) * self.area[2]
    }

    /// Page y of the value y (≤ 0 on the floor).
    pub fn sy(&self, y: f64) -> f64 {
        let l = if y > 0.0 { y.log10().max(self.y0) } else { self.y0 };
        self.area[1] + (self.y1 - l) / (self.y1 - self.y0) * self.area[3]
    }
}

/// Save a log–log scatter plot as a Rerun recording: a 2-D view drawn as a page whose y runs
/// down (the plot area 1000 × 600, decades on both axes with their grid and labels, the floor
/// for exact answers, the axis titles), one entity per series (`report/series/{k}`: its points,
/// joined in order, in its colour) and a legend (`report/legend`) naming each series.
pub fn save_plot(path: &Path, title: &str, x: &str, y: &str, series: &[Series]) -> Result<(), LogError> {
    let rec =
        rerun::RecordingStreamBuilder::new("decant-report").recording_name(title.to_string()).save(path).map_err(rr)?;
    let (left, top, pw, ph) = (0.0, 0.0, 1000.0, 600.0);
    let axes = Axes::fit(series, [left, top, pw, ph]);
    let p2 = |a: f64, b: f64| [a as f32, b as f32];
    let grey = [150u8, 150, 150];
    // The frame, the decade grid, the floor.
    let mut grid: Vec<Vec<[f32; 2]>> = Vec::new();
    let mut ticks: Vec<([f32; 2], String)> = Vec::new();
    for d in axes.x0 as i32..=axes.x1 as i32 {
        let px = axes.sx(10f64.powi(d));
        grid.push(vec![p2(px, top), p2(px, top + ph)]);
        ticks.push((p2(px, top + ph + 22.0), format!("1e{d}")));
    }
    for d in (axes.y0 as i32 + 1)..=axes.y1 as i32 {
        let py = axes.sy(10f64.powi(d));
        grid.push(vec![p2(left, py), p2(left + pw, py)]);
        ticks.push((p2(left - 40.0, py), format!("1e{d}")));
    }
    let floor = axes.sy(0.0);
    ticks.push((p2(left - 40.0, floor), "0 (exact)".into()));
    rec.log_static("report/grid", &rerun::LineStrips2D::new(grid).with_colors([[70u8, 70, 70]]).with_radii([0.8f32]))
        .map_err(rr)?;
    let frame = vec![p2(left, top), p2(left + pw, top), p2(left + pw, top + ph), p2(left, top + ph), p2(left, top)];
    let floor_line = vec![p2(left, floor), p2(left + pw, floor)];
    rec.log_static(
        "report/axes",
        &rerun::LineStrips2D::new([frame, floor_line]).with_colors([grey]).with_radii([1.5f32]),
    )
    .map_err(rr)?;
    rec.log_static(
        "report/ticks",
        &rerun::Points2D::new(ticks.iter().map(|t| t.0))
            .with_labels(ticks.iter().map(|t| t.1.clone()))
            .with_radii([0.5f32])
            .with_colors([grey]),
    )
    .map_err(rr)?;
    rec.log_static(
        "report/titles",
        &rerun::Points2D::new([
            p2(left + pw / 2.0, top + ph + 60.0),
            p2(left, top - 30.0),
            p2(left + pw / 2.0, top - 80.0),
        ])
        .with_labels([format!("x: {x} (log)"), format!("y: {y} (log)"), title.to_string()])
        .with_radii([0.5f32])
        .with_colors([[230u8, 230, 230]]),
    )
    .map_err(rr)?;
    // The series, and a legend to the right of the plot area.
    let mut legend: Vec<([f32; 2], String, [u8; 3])> = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let c = PALETTE[s.colour % PALETTE.len()];
        let pts: Vec<[f32; 2]> = s.points.iter().map(|p| p2(axes.sx(p.0), axes.sy(p.1))).collect();
        let base = format!("report/series/{k}");
        rec.log_static(
            base.clone(),
            &rerun::Points2D::new(pts.clone()).with_colors([c]).with_radii([3.0f32 + 2.0 * (s.marker % 3) as f32]),
        )
        .map_err(rr)?;
        if pts.len() > 1 {
            rec.log_static(
                format!("{base}/line"),
                &rerun::LineStrips2D::new([pts]).with_colors([c]).with_radii([0.8f32]),
            )
            .map_err(rr)?;
        }
        legend.push((p2(left + pw + 160.0, top + 10.0 + 40.0 * k as f64), s.name.clone(), c));
    }
    rec.log_static(
        "report/legend",
        &rerun::Points2D::new(legend.iter().map(|l| l.0))
            .with_labels(legend.iter().map(|l| l.1.clone()))
            .with_colors(legend.iter().map(|l| l.2))
            .with_radii([5.0f32]),
    )
    .map_err(rr)?;
    let points: String = series
        .iter()
        .flat_map(|s| s.points.iter().map(move |p| format!("| {} | {} | {:.4e} | {:.4e} |\n", s.name, p.2, p.0, p.1)))
        .collect();
    let about = format!(
        "# {title}\n\nx: {x}, y: {y}, both logarithmic (decades labelled 1e k); exact answers (no error) sit on the floor line labelled 0. One colour and marker size per series, its points joined in order.\n\n| series | point | x | y |\n|---|---|---:|---:|\n{points}"
    );
    rec.log_static("report/about", &rerun::TextDocument::from_markdown(about)).map_err(rr)?;
    let layout = Blueprint::new(
        Horizontal::new([
            Spatial2DView::new(title).with_origin("/report").with_contents(["+ $origin/**", "- /report/about"]).into(),
            rerun::blueprint::TextDocumentView::new("About").with_origin("/report/about").into(),
        ])
        .with_column_shares([3.0f32, 1.0]),
    )
    .with_blueprint_panel(rerun::blueprint::BlueprintPanel::from_state(PanelState::Collapsed))
    .with_selection_panel(rerun::blueprint::SelectionPanel::from_state(PanelState::Collapsed))
    .with_time_panel(rerun::blueprint::TimePanel::new().with_state(PanelState::Collapsed));
    layout.send(&rec, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true }).map_err(rr)?;
    rec.flush_blocking().map_err(rr)?;
    Ok(())
}
