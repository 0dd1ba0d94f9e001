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
//! the quarters it is split into, down to `depth` halvings. A compound vessel's part tables
//! ([`certify_parts`]) the same, each part's bounds moved by its centre's height and summed over
//! the parts at each level.

use std::collections::HashMap;

use glam::DVec3;
use rayon::prelude::*;

use super::TableError;
use super::hull::HullLut;
use super::parts::{PartsLut, Solid};
use super::sweep::{cell_bound_among, cell_reach, radius_about};
use crate::vessel::{Hull, Vessel};

/// How many pieces a sub-rectangle's φ range is cut in for its θ turns ([`cell_bound_among`]).
const PHI_PIECES: usize = 4;

/// At most how many pieces a node interval's levels are cut in for the swept strip
/// ([`Bounder::swept`]).
const LEVEL_PIECES: usize = 8;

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
    answered_in(table.grid(), |c| table.is_stiff_cell(c))
}

/// The cells of `g` not answered exactly (`stiff`, by a cell's first column).
fn answered_in(g: super::grid::TiltGrid, stiff: impl Fn(usize) -> bool) -> Vec<usize> {
    (0..g.cells()).filter(|&n| !stiff(g.cell_centre(n).1.cols[0])).collect()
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
    cell_bound(table.grid(), n, cell_verdict(vessel, table, n, target, depth))
}

/// Cell `n`'s verdict with its tilt ranges.
fn cell_bound(g: super::grid::TiltGrid, n: usize, v: Verdict) -> CellBound {
    let per_row = g.cells_per_row();
    let corner = g.tilt_at((n / per_row) as f64, (n % per_row) as f64);
    let (dt, dp) = (g.dtheta.to_radians(), g.dphi.to_radians());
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
    Certificate::of(&verdicts, stated, depth, start)
}

impl Certificate {
    /// The certificate of these cells' verdicts against `stated`, begun at `start`.
    fn of(verdicts: &[(usize, Verdict)], stated: f64, depth: u32, start: std::time::Instant) -> Certificate {
        let mut failed: Vec<(usize, f64)> =
            verdicts.iter().filter(|(_, v)| !v.ok).map(|(n, v)| (*n, v.bound)).collect();
        failed.sort_by(|a, b| b.1.total_cmp(&a.1));
        Certificate {
            failed,
            cells: verdicts.len(),
            certified: verdicts.iter().filter(|(_, v)| v.ok).count(),
            worst: verdicts.iter().filter(|(_, v)| v.ok).map(|(_, v)| v.bound).fold(0.0, f64::max),
            stated,
            rectangles: verdicts.iter().map(|(_, v)| v.rectangles).sum(),
            depth,
            seconds: start.elapsed().as_secs_f64(),
        }
    }
}

/// What a table answers for: a vessel's cavity or outer hull, whose queries are clamped at the
/// overflow point F_y, or a closed solid (a compound vessel's part, about its own centre), which
/// is asked at every level.
#[derive(Clone, Copy)]
enum Subject<'a> {
    Vessel(&'a Vessel),
    Closed(&'a Hull),
}

/// Certify a compound vessel's part tables against their stated bound. A body's error at a level
/// is at most the sum of its parts' errors, each at its own height above its centre, and the
/// outer solid's the same over the outer solids. So, per sub-rectangle S of a cell (one split for
/// all the solids, as they share the tilt): each solid's table is bounded per node interval over
/// S as a convex cavity's is, the intervals moved to the vessel's heights by the least and most
/// height of the solid's centre over S, and S is certified when at every level the sum over the
/// solids of the largest bound of an interval holding it is at most the stated bound.
pub fn certify_parts(vessel: &Vessel, table: &PartsLut, depth: u32) -> Result<Certificate, TableError> {
    let start = std::time::Instant::now();
    let stated = table.error_bound();
    let hulls = local_solids(vessel, table)?;
    let cells = answered_parts(table);
    let verdicts: Vec<(usize, Verdict)> =
        cells.par_iter().map(|&n| (n, parts_verdict(table, &hulls, n, stated, depth))).collect();
    Ok(Certificate::of(&verdicts, stated, depth, start))
}

/// The cells a compound vessel's part tables answer from their nodes (not exactly), by index.
pub fn answered_parts(table: &PartsLut) -> Vec<usize> {
    answered_in(table.grid(), |c| table.is_stiff_cell(c))
}

/// The derived bound of cell `n` of a compound vessel's part tables against `target` (cc), for
/// any body and the outer solid, splitting it in quarters up to `depth` times where it is above:
/// what [`certify_parts`] finds for each cell.
pub fn parts_cell(
    vessel: &Vessel,
    table: &PartsLut,
    n: usize,
    target: f64,
    depth: u32,
) -> Result<CellBound, TableError> {
    let hulls = local_solids(vessel, table)?;
    let v = parts_verdict(table, &hulls, n, target, depth);
    Ok(cell_bound(table.grid(), n, v))
}

/// The part tables' solids as they are tabulated, each about its own centre: the parts', then
/// the outer ones' (none when the table holds none).
fn local_solids(vessel: &Vessel, table: &PartsLut) -> Result<[Vec<Hull>; 2], TableError> {
    let Some(c) = vessel.compound() else { return Err(TableError::NotCompound { name: vessel.name.clone() }) };
    let local = |h: &Hull| super::parts::about_centre(h).0;
    let parts = c.parts.iter().map(local).collect();
    let outer = if table.solids().1.is_empty() {
        Vec::new()
    } else {
        c.outer_solids().into_iter().map(|(h, _)| local(h)).collect()
    };
    Ok([parts, outer])
}

/// The verdict on cell `n` of the part tables: the parts' and the outer solids' sums, each
/// against `target`.
fn parts_verdict(table: &PartsLut, hulls: &[Vec<Hull>; 2], n: usize, target: f64, depth: u32) -> Verdict {
    let (parts, outer) = table.solids();
    let mut v = Verdict { ok: true, bound: 0.0, rectangles: 0 };
    for (solids, hulls) in [(parts, &hulls[0]), (outer, &hulls[1])] {
        let group = summed_verdict(solids, hulls, table, n, target, depth);
        v.rectangles += group.rectangles;
        if v.ok {
            v.bound = if group.ok { v.bound.max(group.bound) } else { group.bound };
            v.ok = group.ok;
        }
    }
    v
}

/// The verdict on cell `n` of a compound vessel's part tables for one group of `solids` (the
/// parts, or the outer solids) against `target` ([`certify_parts`]).
fn summed_verdict(solids: &[Solid], hulls: &[Hull], table: &PartsLut, n: usize, target: f64, depth: u32) -> Verdict {
    let mut bounders: Vec<Bounder> =
        solids.iter().zip(hulls).map(|(s, h)| Bounder::new(Subject::Closed(h), &s.table, n, depth)).collect();
    let Some(first) = bounders.first() else { return Verdict { ok: true, bound: 0.0, rectangles: 0 } };
    let (g, unit) = (table.grid(), first.unit);
    let (i, j) = (first.i, first.j);
    let (dt, dp) = (first.dt, first.dp);
    let (mut rectangles, mut worst) = (0usize, 0.0f64);
    let mut todo = vec![(0u32, 0u32, unit)];
    while let Some((a, b, side)) = todo.pop() {
        rectangles += 1;
        let frac = |a: u32| a as f64 / unit as f64;
        let ups = [(a, b), (a + side, b), (a, b + side), (a + side, b + side)]
            .map(|(a, b)| g.tilt_at(i + frac(a), j + frac(b)).up_in_vessel());
        let (ds, dq) = (dt * frac(side), dp * frac(side));
        // The solid's centre's height over S: at most its bilinear blend's largest corner value
        // plus |c|(Δθ² + Δφ²)/8, as in [`reach`]; at least the least less the same.
        let curve = (ds * ds + dq * dq) / 8.0;
        // First every solid's corners' errors alone (a lower bound on its bounds): a sum above
        // the target there needs no sweep to be split. Then the swept strips solid by solid,
        // the sum checked after each.
        let mut each = Vec::with_capacity(bounders.len());
        let mut tops = Vec::with_capacity(bounders.len());
        for (bounder, s) in bounders.iter_mut().zip(solids) {
            let (top, ends) = bounder.corners(a, b, side);
            let heights = ups.map(|u| u.dot(s.center));
            let pad = s.center.length() * curve;
            let low = heights.iter().copied().fold(f64::INFINITY, f64::min) - pad;
            let high = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max) + pad;
            each.push(Shifted {
                klo: bounder.klo,
                bounds: ends,
                low,
                high,
                step: bounder.step,
                origin: bounder.origin,
            });
            tops.push(top);
        }
        let ends: Vec<Vec<f64>> = each.iter().map(|e| e.bounds.clone()).collect();
        // One pass from the corners' errors: their sum, then each solid's strip in its place,
        // the sum after each (while some are still their corners' errors alone it is a lower
        // bound on the pass's); the sum where it went over the target, if it did.
        let pass = |fine: bool, each: &mut [Shifted]| -> Option<f64> {
            for (e, ends) in each.iter_mut().zip(&ends) {
                e.bounds.clone_from(ends);
            }
            let sum = largest_sum(each);
            if sum > target {
                return Some(sum);
            }
            for (k, bounder) in bounders.iter().enumerate() {
                match bounder.swept((a, b, side), tops[k], &ends[k], target, fine) {
                    Ok(bounds) => each[k].bounds = bounds,
                    Err(bound) => return Some(bound),
                }
                let sum = largest_sum(each);
                if sum > target {
                    return Some(sum);
                }
            }
            None
        };
        let mut over = pass(false, &mut each);
        // The sum over: once more with the strips' levels cut finer ([`Bounder::swept`]).
        if over.is_some() && bounders.iter().any(|b| b.finer(side)) {
            over = pass(true, &mut each);
        }
        let bound = over.unwrap_or_else(|| largest_sum(&each));
        if bound <= target {
            worst = worst.max(bound);
        } else if side > 1 {
            let h = side / 2;
            todo.extend([(a, b, h), (a + h, b, h), (a, b + h, h), (a + h, b + h, h)]);
        } else {
            return Verdict { ok: false, bound, rectangles };
        }
    }
    Verdict { ok: true, bound: worst, rectangles }
}

/// One solid's bounds per node interval on a sub-rectangle, and how far its heights move in the
/// vessel's frame there: interval k (from node `klo`) holds the vessel's levels from its lower
/// node plus `low` to its upper plus `high`.
struct Shifted {
    klo: i32,
    bounds: Vec<f64>,
    low: f64,
    high: f64,
    step: f64,
    origin: f64,
}

/// The largest over levels of the sum over the solids of the largest bound of an interval
/// holding the level. The sum is piecewise constant in the level and at an interval's end it
/// holds every interval that holds the open pieces beside it, so its largest value is at an end.
fn largest_sum(each: &[Shifted]) -> f64 {
    let node = |f: &Shifted, k: usize| f.origin + (f.klo + k as i32) as f64 * f.step;
    let ends =
        each.iter().flat_map(|f| (0..f.bounds.len()).flat_map(move |k| [node(f, k) + f.low, node(f, k + 1) + f.high]));
    ends.map(|y| {
        each.iter()
            .map(|f| {
                // Interval k holds y when its lower node is at most y − low and its upper at
                // least y − high; a hair wider, so a rounding never drops one.
                let hair = 1e-9;
                let first = ((y - f.high - f.origin) / f.step - f.klo as f64 - 1.0 - hair).floor().max(0.0) as usize;
                let last = (y - f.low - f.origin) / f.step - f.klo as f64 + hair;
                if last < 0.0 {
                    return 0.0;
                }
                let last = (last.floor() as usize).min(f.bounds.len().saturating_sub(1));
                f.bounds.get(first..=last).map_or(0.0, |b| b.iter().copied().fold(0.0, f64::max))
            })
            .sum::<f64>()
    })
    .fold(0.0, f64::max)
}

/// The verdict on cell `n` of `table` against `target`: split in quarters wherever a
/// sub-rectangle's bound on some node interval is above it, down to `depth` halvings.
fn cell_verdict(vessel: &Vessel, table: &HullLut, n: usize, target: f64, depth: u32) -> Verdict {
    let mut bounder = Bounder::new(Subject::Vessel(vessel), table, n, depth);
    let (mut rectangles, mut worst) = (0usize, 0.0f64);
    // Sub-rectangles still to bound: lower corner and side in lattice units.
    let mut todo = vec![(0u32, 0u32, bounder.unit)];
    while let Some((a, b, side)) = todo.pop() {
        rectangles += 1;
        match bounder.rect(a, b, side, target) {
            Ok(bounds) => worst = bounds.into_iter().fold(worst, f64::max),
            Err(_) if side > 1 => {
                let h = side / 2;
                todo.extend([(a, b, h), (a + h, b, h), (a, b + h, h), (a + h, b + h, h)]);
            }
            Err(bound) => return Verdict { ok: false, bound, rectangles },
        }
    }
    Verdict { ok: true, bound: worst, rectangles }
}

/// One cell of one table, bounded sub-rectangle by sub-rectangle ([`Bounder::rect`]), with the
/// corners' error bounds kept for the sub-rectangles that share them.
struct Bounder<'a> {
    subject: Subject<'a>,
    table: &'a HullLut,
    hull: &'a Hull,
    /// The cell's lower corner in grid coordinates, its weights, and its corner tilt.
    i: f64,
    j: f64,
    cell: super::grid::Cell,
    corner: crate::tilt::Tilt,
    /// The cell's sides, radians.
    dt: f64,
    dp: f64,
    /// The H node step and the first node's height, cm.
    step: f64,
    origin: f64,
    /// The first node of the intervals bounded, and how many.
    klo: i32,
    intervals: usize,
    /// The highest level any query in the cell reaches, cm.
    top: f64,
    /// Lattice points per side of the cell (2^depth).
    unit: u32,
    slack: f64,
    radius: f64,
    /// At lattice points (a, b) and a level they are bounded up to: per node interval from klo,
    /// spans (lowest height, bound).
    errors: HashMap<(u32, u32, u64), PerInterval>,
}

impl<'a> Bounder<'a> {
    fn new(subject: Subject<'a>, table: &'a HullLut, n: usize, depth: u32) -> Bounder<'a> {
        let g = table.grid();
        let hull = match subject {
            Subject::Vessel(vessel) => table.solid(vessel),
            Subject::Closed(hull) => hull,
        };
        let per_row = g.cells_per_row();
        let (i, j) = ((n / per_row) as f64, (n % per_row) as f64);
        let cell = g.cell_centre(n).1;
        let (step, origin) = table.node_step();
        let (klo, khi) = table.shared_nodes(&cell);
        // Between its corners the hull's lowest point (and a closed solid's highest) can pass
        // the corners' by up to r(Δθ² + Δφ²)/8, past the nodes the blend holds data for: there
        // the blend is 0 (the total), as are the corners' errors, and v̂ need not be, so those
        // levels are bounded too (no corner error, the swept strip alone).
        let (dt, dp) = (g.dtheta.to_radians(), g.dphi.to_radians());
        let radius = radius_about(hull, DVec3::ZERO);
        let past = (radius * (dt * dt + dp * dp) / 8.0 / step).ceil() as i32 + 1;
        let (klo, khi) = (klo - past, if matches!(subject, Subject::Closed(_)) { khi + past } else { khi });
        let mut b = Bounder {
            subject,
            table,
            hull,
            i,
            j,
            cell,
            corner: g.tilt_at(i, j),
            dt,
            dp,
            step,
            origin,
            klo,
            intervals: 0,
            top: origin + khi as f64 * step,
            unit: 1 << depth,
            slack: 1e-11 * hull.volume,
            radius,
            errors: HashMap::new(),
        };
        b.top = b.reach_of(&[(0, 0), (b.unit, 0), (0, b.unit), (b.unit, b.unit)], b.unit).min(b.top);
        b.intervals = ((((b.top - origin) / step).ceil() as i32).clamp(klo + 1, khi) - klo) as usize;
        b
    }

    fn frac(&self, a: u32) -> f64 {
        a as f64 / self.unit as f64
    }

    /// The highest level a query in the sub-rectangle with these lattice corners and side can
    /// reach ([`reach`]); a closed solid's is asked at every level.
    fn reach_of(&self, at: &[(u32, u32); 4], side: u32) -> f64 {
        let Subject::Vessel(v) = self.subject else { return f64::INFINITY };
        let g = self.table.grid();
        let corners = at.map(|(a, b)| {
            let up = g.tilt_at(self.i + self.frac(a), self.j + self.frac(b)).up_in_vessel();
            Lattice { up, mouth: v.cavity.vertices[v.mouth[v.overflow_of(up).0] as usize] }
        });
        reach(&corners, self.dt * self.frac(side), self.dp * self.frac(side))
    }

    /// Lattice point (a, b)'s error bounds per node interval up to `until`.
    fn spans(&mut self, a: u32, b: u32, until: f64) -> &PerInterval {
        let (s, t) = (self.frac(a), self.frac(b));
        let (table, hull, cols, i, j) = (self.table, self.hull, self.cell.cols, self.i, self.j);
        let (klo, step, origin, intervals) = (self.klo, self.step, self.origin, self.intervals);
        self.errors.entry((a, b, until.to_bits())).or_insert_with(|| {
            let here = super::grid::Cell { cols, w: [(1.0 - s) * (1.0 - t), (1.0 - s) * t, s * (1.0 - t), s * t] };
            let (_, spans) = table.spans_at(hull, &here, i + s, j + t, until);
            let mut per = vec![Vec::new(); intervals];
            for (lo, _, b) in spans {
                let k = ((lo - (origin + klo as f64 * step)) / step + 1e-9).floor() as usize;
                if let Some(x) = per.get_mut(k) {
                    x.push((lo, b));
                }
            }
            per
        })
    }

    /// The bound on each node interval, up to the highest level a query in it reaches, of the
    /// sub-rectangle with lower lattice corner (a, b) and side `side`: the largest of its
    /// corners' errors plus the swept strip over it ([`cell_bound_among`]). `Err` with the
    /// bound at the first interval above `target`.
    fn rect(&mut self, a: u32, b: u32, side: u32, target: f64) -> Result<Vec<f64>, f64> {
        let (top, ends) = self.corners(a, b, side);
        match self.swept((a, b, side), top, &ends, target, false) {
            Err(_) if self.finer(side) => self.swept((a, b, side), top, &ends, target, true),
            found => found,
        }
    }

    /// Whether [`Bounder::swept`] cuts a node interval's levels finer on a sub-rectangle of this
    /// side when asked (`fine`): where the levels' half width is above the turns' own move.
    fn finer(&self, side: u32) -> bool {
        self.step / 2.0 > self.turns(self.dt * self.frac(side), self.dp * self.frac(side))
    }

    /// How far the turns over a sub-rectangle Δθ × Δφ move the strip's planes: r(Δθ/2 + Δφ/2p).
    fn turns(&self, dt: f64, dp: f64) -> f64 {
        self.radius * (dt + dp / PHI_PIECES as f64) / 2.0
    }

    /// The highest level a query in the sub-rectangle reaches, and its corners' errors on each
    /// node interval below it (the largest of the four, plus rounding's slack): a lower bound on
    /// [`Bounder::rect`]'s.
    fn corners(&mut self, a: u32, b: u32, side: u32) -> (f64, Vec<f64>) {
        let at = [(a, b), (a + side, b), (a, b + side), (a + side, b + side)];
        // The corners' errors are bounded up to the highest level a query in this rectangle
        // reaches, not the cell's: above its own F_y a corner's column may err much more (where
        // the mouth face is crossed), and bounding it there to the cell's reach kept a twentieth
        // of the cup's cells and most of the cube's from certifying.
        let top = self.reach_of(&at, side).min(self.top);
        let below = (0..self.intervals).take_while(|&k| self.origin + (self.klo + k as i32) as f64 * self.step < top);
        let slack = self.slack;
        let mut ends = vec![slack; below.count()];
        for (a, b) in at {
            for (k, spans) in self.spans(a, b, top).iter().enumerate().take(ends.len()) {
                ends[k] = spans.iter().filter(|x| x.0 < top).map(|x| x.1 + slack).fold(ends[k], f64::max);
            }
        }
        (top, ends)
    }

    /// [`Bounder::rect`] from its corners' errors ([`Bounder::corners`]), for the sub-rectangle
    /// (a, b, side).
    fn swept(
        &self,
        (a, b, side): (u32, u32, u32),
        top: f64,
        ends: &[f64],
        target: f64,
        fine: bool,
    ) -> Result<Vec<f64>, f64> {
        let (corner, dt, dp) = (self.corner, self.dt, self.dp);
        let theta = [corner.theta + dt * self.frac(a), corner.theta + dt * self.frac(a + side)];
        let phi = [corner.phi + dp * self.frac(b), corner.phi + dp * self.frac(b + side)];
        // The triangles' heights along the rectangle's middle normal: only those near a level
        // are visited for it ([`cell_reach`]).
        let mid = crate::tilt::Tilt { theta: (theta[0] + theta[1]) / 2.0, phi: (phi[0] + phi[1]) / 2.0 }.up_in_vessel();
        let hull = self.hull;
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
        let mut bounds = Vec::with_capacity(ends.len());
        for (k, &ends) in ends.iter().enumerate() {
            // Past the corners' own errors (a split lowers `top`, so may leave some out), the
            // blend's against v̂ over the levels of this interval a query here reaches.
            if ends > target {
                return Err(ends);
            }
            let low = self.origin + (self.klo + k as i32) as f64 * self.step;
            let high = (low + self.step).min(top);
            // The strip's planes move by half the levels' width on top of the turns' own
            // r(Δθ/2 + Δφ/2p): in pieces about as wide as that, the width stops ruling it.
            let turns = self.turns(theta[1] - theta[0], phi[1] - phi[0]);
            let pieces = if fine {
                (((high - low) / 2.0 / turns.max(1e-300)).ceil() as usize).clamp(1, LEVEL_PIECES)
            } else {
                1
            };
            let mut swept = 0.0f64;
            for m in 0..pieces {
                let level = [
                    low + (high - low) * m as f64 / pieces as f64,
                    low + (high - low) * (m + 1) as f64 / pieces as f64,
                ];
                let near = cell_reach(theta, phi, level, PHI_PIECES, self.radius);
                among.clear();
                among.extend(
                    (0..ranges.len()).filter(|&t| ranges[t].1 >= level[0] - near && ranges[t].0 <= level[1] + near),
                );
                let piece =
                    cell_bound_among(hull, DVec3::ZERO, theta, phi, level, PHI_PIECES, self.radius, Some(&among));
                swept = swept.max(piece);
                if ends + swept > target {
                    break;
                }
            }
            let bound = ends + swept;
            if bound > target {
                return Err(bound);
            }
            bounds.push(bound);
        }
        Ok(bounds)
    }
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
