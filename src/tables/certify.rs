//! A hull table's stated bound certified from the geometry, cell by cell, with nothing sampled:
//! what `decant run --certify` and `report bounds --certify` run. See
//! `src/tables/README.md` ("Across tilt: certified").
//!
//! The table's blend is bilinear in (θ, φ) at every level, so on any sub-rectangle S of a cell it
//! is its own blend of S's corners, and its error e = v̂ − blend splits as
//! e = (v̂ − I_S v̂) + I_S e: the blend of the errors at S's corners, each bounded over every level
//! of a node interval from the exact (v̂, A) at the nodes ("Along H"), plus the blend's error
//! against v̂ itself over S, bounded by the swept strip ([`super::sweep::cell_bound`], no
//! smoothness of v̂ assumed). A cell is certified when, on every node interval up to the highest
//! level a query in it can reach, that sum is at most the table's stated bound on the cell or on
//! the quarters it is split into, down to `depth` halvings.

use std::collections::HashMap;

use glam::DVec3;
use rayon::prelude::*;

use super::hull::HullLut;
use super::sweep::{cell_bound_among, cell_reach, radius_about};
use crate::vessel::Vessel;

/// How many pieces a sub-rectangle's φ range is cut in for its θ turns ([`cell_bound_among`]).
const PHI_PIECES: usize = 4;

/// What certifying a table found.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Certificate {
    /// Cells the table answers from its nodes (not exactly).
    pub cells: usize,
    /// Of those, the cells whose derived bound is at most the stated one.
    pub certified: usize,
    /// The largest derived bound over the certified cells, cc.
    pub worst: f64,
    /// The table's stated bound, cc.
    pub stated: f64,
    /// Every cell not certified: its index and the bound found on the sub-rectangle and node
    /// interval where it failed, cc, the largest first.
    pub failed: Vec<(usize, f64)>,
    /// Sub-rectangles bounded (each over every node interval it needed), over all cells.
    pub rectangles: usize,
    /// How many halvings a cell may take.
    pub depth: u32,
    /// Wall time, s.
    pub seconds: f64,
}

/// Per node interval, a lattice point's error bounds as (lowest height of the span, bound).
type PerInterval = Vec<Vec<(f64, f64)>>;

/// A lattice point's normal and the mouth vertex that is its overflow point (vessel frame about C).
#[derive(Clone, Copy)]
struct Lattice {
    up: DVec3,
    mouth: DVec3,
}

/// One cell's verdict: certified with the largest derived bound, or not with the least bound
/// found where it failed; and how many sub-rectangles it took.
struct Verdict {
    ok: bool,
    bound: f64,
    rectangles: usize,
}

/// The cells `table` answers from its nodes (not exactly), by index.
pub fn answered(table: &HullLut) -> Vec<usize> {
    let g = table.grid();
    (0..g.cells()).filter(|&n| !table.is_stiff_cell(g.cell_centre(n).1.cols[0])).collect()
}

/// One cell's derived bound ([`cell`]).
#[derive(Clone, Copy, Debug)]
pub struct CellBound {
    /// Whether it is at most the target.
    pub certified: bool,
    /// Certified: the largest bound over the cell's sub-rectangles and node intervals; not: the
    /// bound on the sub-rectangle and interval where it failed, cc.
    pub bound: f64,
    /// The cell's θ and φ ranges, radians.
    pub theta: [f64; 2],
    /// See `theta`.
    pub phi: [f64; 2],
}

/// The derived bound of cell `n` of `table` against `target` (cc), splitting it in quarters up
/// to `depth` times where it is above: what [`certify`] finds for each cell.
pub fn cell(vessel: &Vessel, table: &HullLut, n: usize, target: f64, depth: u32) -> CellBound {
    let g = table.grid();
    let per_row = g.cells_per_row();
    let corner = g.tilt_at((n / per_row) as f64, (n % per_row) as f64);
    let (dt, dp) = (g.dtheta.to_radians(), g.dphi.to_radians());
    let v = cell_verdict(vessel, table, n, target, depth);
    CellBound {
        certified: v.ok,
        bound: v.bound,
        theta: [corner.theta, corner.theta + dt],
        phi: [corner.phi, corner.phi + dp],
    }
}

/// Certify `table` (built for `vessel`) against its stated bound, each cell split into quarters
/// up to `depth` times where the whole does not certify (cells in parallel).
pub fn certify(vessel: &Vessel, table: &HullLut, depth: u32) -> Certificate {
    let start = std::time::Instant::now();
    let stated = table.error_bound();
    let cells = answered(table);
    let verdicts: Vec<(usize, Verdict)> =
        cells.par_iter().map(|&n| (n, cell_verdict(vessel, table, n, stated, depth))).collect();
    let mut failed: Vec<(usize, f64)> = verdicts.iter().filter(|(_, v)| !v.ok).map(|(n, v)| (*n, v.bound)).collect();
    failed.sort_by(|a, b| b.1.total_cmp(&a.1));
    Certificate {
        failed,
        cells: cells.len(),
        certified: verdicts.iter().filter(|(_, v)| v.ok).count(),
        worst: verdicts.iter().filter(|(_, v)| v.ok).map(|(_, v)| v.bound).fold(0.0, f64::max),
        stated,
        rectangles: verdicts.iter().map(|(_, v)| v.rectangles).sum(),
        depth,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// The verdict on cell `n` of `table` against `target`.
fn cell_verdict(vessel: &Vessel, table: &HullLut, n: usize, target: f64, depth: u32) -> Verdict {
    let g = table.grid();
    let hull = table.solid(vessel);
    let per_row = g.cells_per_row();
    let (i, j) = ((n / per_row) as f64, (n % per_row) as f64);
    let cell = g.cell_centre(n).1;
    let corner = g.tilt_at(i, j);
    let (dt, dp) = (g.dtheta.to_radians(), g.dphi.to_radians());
    let (step, origin) = table.node_step();
    let node_h = |k: i32| origin + k as f64 * step;
    let (klo, khi) = table.shared_nodes(&cell);
    // The highest level a query in the cell reaches ([`reach`]).
    let point = |s: f64, t: f64| {
        let up = g.tilt_at(i + s, j + t).up_in_vessel();
        Lattice { up, mouth: vessel.cavity.vertices[vessel.mouth[vessel.overflow_of(up).0] as usize] }
    };
    let highest = reach(&[point(0.0, 0.0), point(1.0, 0.0), point(0.0, 1.0), point(1.0, 1.0)], dt, dp);
    let top = highest.min(node_h(khi));
    let intervals = ((((top - origin) / step).ceil() as i32).clamp(klo + 1, khi) - klo) as usize;
    // At lattice points (a, b) of the finest split (units of 1 / 2^depth of the cell): the
    // normal and overflow vertex, and the error bound per node interval from klo as spans (lowest
    // height, bound) up to a rectangle's `top`, each kept for the rectangles that share it.
    let unit = 1u32 << depth;
    let frac = |a: u32| a as f64 / unit as f64;
    let mut errors: HashMap<(u32, u32, u64), PerInterval> = HashMap::new();
    let mut spans = |a: u32, b: u32, until: f64| -> PerInterval {
        errors
            .entry((a, b, until.to_bits()))
            .or_insert_with(|| {
                let (s, t) = (frac(a), frac(b));
                let here = super::grid::Cell {
                    cols: cell.cols,
                    w: [(1.0 - s) * (1.0 - t), (1.0 - s) * t, s * (1.0 - t), s * t],
                };
                let (_, spans) = table.spans_at(vessel, hull, &here, i + s, j + t, Some(until));
                let mut per = vec![Vec::new(); intervals];
                for (lo, _, b) in spans {
                    let k = ((lo - node_h(klo)) / step + 1e-9).floor() as usize;
                    if let Some(x) = per.get_mut(k) {
                        x.push((lo, b));
                    }
                }
                per
            })
            .clone()
    };
    let slack = 1e-11 * hull.volume;
    let radius = radius_about(hull, DVec3::ZERO);
    let (mut rectangles, mut worst) = (0usize, 0.0f64);
    // Sub-rectangles still to bound: lower corner and side in lattice units.
    let mut todo = vec![(0u32, 0u32, unit)];
    while let Some((a, b, side)) = todo.pop() {
        rectangles += 1;
        let at = [(a, b), (a + side, b), (a, b + side), (a + side, b + side)];
        let (ds, dq) = (dt * side as f64 / unit as f64, dp * side as f64 / unit as f64);
        // The corners' errors are bounded up to the highest level a query in this rectangle
        // reaches, not the cell's: above its own F_y a corner's column may err much more (where
        // the mouth face is crossed), and bounding it there to the cell's reach kept a twentieth
        // of the cup's cells and most of the cube's from certifying.
        let top = reach(&at.map(|(a, b)| point(frac(a), frac(b))), ds, dq).min(top);
        let corners = at.map(|(a, b)| spans(a, b, top));
        let theta = [corner.theta + dt * a as f64 / unit as f64, corner.theta + dt * (a + side) as f64 / unit as f64];
        let phi = [corner.phi + dp * b as f64 / unit as f64, corner.phi + dp * (b + side) as f64 / unit as f64];
        // The triangles' heights along the rectangle's middle normal: only those near a level
        // are visited for it ([`cell_reach`]).
        let mid = crate::tilt::Tilt { theta: (theta[0] + theta[1]) / 2.0, phi: (phi[0] + phi[1]) / 2.0 }.up_in_vessel();
        let heights: Vec<f64> = hull.vertices.iter().map(|v| mid.dot(*v)).collect();
        let ranges: Vec<(f64, f64)> = hull
            .triangles
            .iter()
            .map(|t| {
                let h = t.map(|i| heights[i as usize]);
                (h[0].min(h[1]).min(h[2]), h[0].max(h[1]).max(h[2]))
            })
            .collect();
        let mut among = Vec::with_capacity(hull.triangles.len());
        let mut most = 0.0f64;
        let mut failed = None;
        for k in 0..intervals {
            let level = [node_h(klo + k as i32), node_h(klo + k as i32 + 1)];
            if level[0] >= top {
                break;
            }
            let ends = corners.iter().flat_map(|c| c[k].iter()).filter(|x| x.0 < top).map(|x| x.1).fold(0.0, f64::max);
            // Past the corners' own errors (a split lowers `top`, so may leave some out), the
            // blend's against v̂ over the levels of this interval a query here reaches.
            let bound = if ends + slack > target {
                ends + slack
            } else {
                let level = [level[0], level[1].min(top)];
                let near = cell_reach(theta, phi, level, PHI_PIECES, radius);
                among.clear();
                among.extend(
                    (0..ranges.len()).filter(|&t| ranges[t].1 >= level[0] - near && ranges[t].0 <= level[1] + near),
                );
                ends + cell_bound_among(hull, DVec3::ZERO, theta, phi, level, PHI_PIECES, radius, Some(&among)) + slack
            };
            most = most.max(bound);
            if bound > target {
                failed = Some(bound);
                break;
            }
        }
        match failed {
            None => worst = worst.max(most),
            Some(_) if side > 1 => {
                let h = side / 2;
                todo.extend([(a, b, h), (a + h, b, h), (a, b + h, h), (a + h, b + h, h)]);
            }
            Some(bound) => return Verdict { ok: false, bound, rectangles },
        }
    }
    Verdict { ok: true, bound: worst, rectangles }
}

/// The highest level a query in a tilt rectangle with these corners (Δθ × Δφ, radians) can reach
/// before it is clamped: F_y ≤ n·m for the overflow vertex m of any corner, and n·m over the
/// rectangle is at most its largest corner value plus the bilinear blend's error there,
/// |m|(Δθ² + Δφ²)/8 (|∂²n/∂θ²|, |∂²n/∂φ²| ≤ 1).
fn reach(corners: &[Lattice], dtheta: f64, dphi: f64) -> f64 {
    corners
        .iter()
        .map(|o| {
            corners.iter().map(|c| c.up.dot(o.mouth)).fold(f64::NEG_INFINITY, f64::max)
                + o.mouth.length() * (dtheta * dtheta + dphi * dphi) / 8.0
        })
        .fold(f64::INFINITY, f64::min)
}
