//! Which vessel functions a run uses, per vessel, and the tables that needs.
//!
//! Tables are built only for the vessels that use one, only over the tilts the session's poses
//! reach (sampled at every frame time, widened by one step), and, for v⁺, only when the vessel has
//! walls and another vessel is in the scene. The automatic choice compares a cost model of the
//! whole run (calibrated on `decant bench` and `decant report session`; see
//! `src/tables/README.md`) and never picks a table whose error could exceed one particle.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::session::Session;
use crate::tables::{Method, Steps, TableError, TiltRange, VesselTables};
use crate::tilt;

/// One vessel's functions in a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VesselFunctions {
    /// The vessel's id in the session.
    pub id: String,
    /// How they are evaluated.
    pub method: Method,
    /// Table steps: Δθ, Δφ (degrees), ΔH (r/100).
    pub steps: [f64; 3],
    /// The hull table's limit for stiff cells, cc (one particle, 1/N).
    pub tolerance: f64,
    /// Tilts covered: θ range, φ start and span (degrees).
    pub range: [f64; 4],
    /// Whether the v⁺ table is built too.
    pub outer: bool,
    /// Its hull tables' bound certified, cells split up to this many times
    /// ([`VesselTables::build_certified`]; `--certify`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certify: Option<u32>,
    /// Why this method.
    pub reason: String,
}

/// How a run's vessel functions are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum Choice {
    /// Per vessel by the cost model, with these table steps when given.
    Auto(Option<Steps>),
    /// One method for every vessel (`--vessel-functions`), with these steps when given.
    Forced(Method, Option<Steps>),
    /// As a recording states them (`decant reproduce`); none given (an older recording): exact.
    Given(Vec<VesselFunctions>),
}

/// Modelled cost of one exact v evaluation at a tilt already set up, ns (from `decant bench`:
/// 1.3–3 ns per triangle, plus a fixed 40 ns).
fn exact_ns(triangles: usize) -> f64 {
    40.0 + 1.5 * triangles as f64
}

/// Modelled cost of one table query, ns (`decant report accuracy`: 110–130 ns for the hull table).
const TABLE_NS: f64 = 150.0;
/// Exact evaluations per vessel per frame (measured by `decant report session`: a warm h takes
/// about two, Vm is kept while the vessel does not turn).
const QUERIES_PER_FRAME: f64 = 2.0;
/// Build cost per table node in units of one exact evaluation, on this machine's two cores
/// (calibrated on the hull table of `hemisphere_r5` over `catch_hold_spill`'s tilts stepped 20 000
/// frames: 244 cells at 0.5° × 0.5° × r/100 in 0.80 s, `decant run --vessel-functions hull-lut`
/// against `exact`; the check that bounds each cell's error along H costs most of it. It was
/// 0.35 while the check sampled.)
const BUILD_PER_NODE: f64 = 2.7;
/// Most cells an automatically stepped table may have.
const MAX_AUTO_CELLS: f64 = 20_000.0;

/// Steps for a table over `range` when none are given: the finest of 0.5°, 1°, 2.5° and 5° whose
/// grid stays within 20 000 cells, with ΔH = r/100.
pub fn auto_steps(range: TiltRange) -> Steps {
    for d in [0.5, 1.0, 2.5, 5.0] {
        if cells(range, d, d) <= MAX_AUTO_CELLS {
            return Steps { dtheta: d, dphi: d, dh: 1.0 };
        }
    }
    Steps { dtheta: 5.0, dphi: 5.0, dh: 1.0 }
}

fn cells(range: TiltRange, dtheta: f64, dphi: f64) -> f64 {
    ((range.theta[1] - range.theta[0]) / dtheta).ceil().max(1.0) * (range.phi_span.min(360.0) / dphi).ceil().max(1.0)
}

/// The tilts vessel `j` reaches at the frame times of `frames` frames.
pub fn tilt_range(session: &Session, j: usize, frames: u64, margin: f64) -> TiltRange {
    let dt = session.dt();
    let track = &session.vessels[j].track;
    let n = frames.min(crate::session::file::MAX_FRAMES);
    TiltRange::covering(
        (0..=n).map(|f| tilt::Tilt::from_up_in_vessel(tilt::up_in_vessel(track.at(f as f64 * dt).rotation))),
        margin,
    )
}

/// Decide each vessel's functions for a run of `frames` frames: forced for all, or by the cost
/// model, with the given steps or else [`auto_steps`] over each vessel's tilt range; or as given.
pub fn choose(session: &Session, choice: &Choice, frames: u64) -> Vec<VesselFunctions> {
    let (forced, steps) = match choice {
        Choice::Given(given) if !given.is_empty() => return given.clone(),
        Choice::Given(_) => (Some(Method::Exact), None),
        Choice::Auto(steps) => (None, *steps),
        Choice::Forced(method, steps) => (Some(*method), *steps),
    };
    let tolerance = 1.0 / session.exchange_rate;
    let several = session.vessels.len() > 1;
    (0..session.vessels.len())
        .map(|j| {
            let sv = &session.vessels[j];
            let reached = tilt_range(session, j, frames, 0.0);
            let whole = forced == Some(Method::PaperLut);
            let steps = steps.unwrap_or_else(|| auto_steps(if whole { TiltRange::ALL } else { reached }));
            let range = reached.widened(steps.dtheta.max(steps.dphi));
            let tris = sv.vessel.cavity.triangles.len();
            let build_ms =
                cells(range, steps.dtheta, steps.dphi) * (100.0 / steps.dh) * exact_ns(tris) * BUILD_PER_NODE * 1e-6;
            let exact_ms = frames as f64 * QUERIES_PER_FRAME * exact_ns(tris) * 1e-6;
            let table_ms = build_ms + frames as f64 * QUERIES_PER_FRAME * TABLE_NS * 1e-6;
            let (method, reason) = match forced {
                Some(Method::PaperLut) if sv.vessel.is_compound() => (
                    Method::Exact,
                    "a compound vessel: the paper's table is of a convex cavity; its parts take the hull table \
                     (--vessel-functions hull-lut)"
                        .to_string(),
                ),
                Some(m) => (m, "chosen with --vessel-functions".to_string()),
                None if sv.vessel.is_compound() => (
                    Method::Exact,
                    "a compound vessel: exact unless asked (--vessel-functions hull-lut builds its per-part tables, \
                     which answer exactly wherever a part's face is level and take more to build than the cost \
                     model knows)"
                        .to_string(),
                ),
                None if table_ms < 0.5 * exact_ms => (
                    Method::HullLut,
                    format!(
                        "{tris} triangles: exact ≈ {exact_ms:.0} ms over the run, the hull table ≈ {table_ms:.0} ms \
                         with its build; its error stays below one particle ({tolerance} cc)"
                    ),
                ),
                None => (
                    Method::Exact,
                    format!(
                        "{tris} triangles: exact ≈ {exact_ms:.1} ms over the run, a table would cost ≈ {table_ms:.1} ms \
                         with its build, and exact has no error"
                    ),
                ),
            };
            let range = if method == Method::PaperLut { TiltRange::ALL } else { range };
            VesselFunctions {
                id: sv.id.clone(),
                method,
                steps: [steps.dtheta, steps.dphi, steps.dh],
                tolerance,
                range: [range.theta[0], range.theta[1], range.phi_start, range.phi_span],
                outer: several && sv.vessel.thickness > 0.0,
                certify: None,
                reason,
            }
        })
        .collect()
}

/// Build the tables `functions` asks for (vessels in parallel; each table is bit-identical
/// however it is scheduled), a hull table's stated bound certified cell by cell where the plan
/// says so (the cells it does not certify answered exactly). `None` for vessels answered exactly.
pub fn build(session: &Session, functions: &[VesselFunctions]) -> Result<Vec<Option<Arc<VesselTables>>>, TableError> {
    functions
        .par_iter()
        .zip(&session.vessels)
        .map(|(p, sv)| {
            let method = p.method;
            if method == Method::Exact {
                return Ok(None);
            }
            let steps = Steps { dtheta: p.steps[0], dphi: p.steps[1], dh: p.steps[2] };
            let range = TiltRange { theta: [p.range[0], p.range[1]], phi_start: p.range[2], phi_span: p.range[3] };
            VesselTables::build_certified(&sv.vessel, method, steps, range, p.outer, p.tolerance, p.certify)
                .map(|t| Some(Arc::new(t)))
                .map_err(|e| TableError::Vessel { id: p.id.clone(), source: Box::new(e) })
        })
        .collect()
}
