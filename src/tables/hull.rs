//! The better table: the closed hull's volume over (θ, φ, H), clamped at the exact overflow point.
//!
//! The paper's table stores v already clamped at each column's own Vm, so near F neighbouring
//! columns disagree about where the clamp is and the blend errs by A × (how far F moves per tilt
//! step). Here every column stores the volume of the *closed* cavity hull below H (no clamp: a
//! smooth function of tilt and H) with its exact slope A, Hermite in H (so within a tilt the
//! table is exact between vertex heights, up to the slope limiter), blended over (θ, φ); F_y comes
//! from the sequential search over the mouth vertices, as in the paper, and the clamp is applied
//! at it: v(H) = v_hull(min(H, F_y)), Vm = v_hull(F_y). See `src/tables/README.md`.

use rayon::prelude::*;

use super::Located;
use super::TableError;
use super::bound::Along;
use super::grid::{Cell, TiltGrid, TiltRange, divides};
use crate::tilt::Tilt;
use crate::vessel::functions::HullAt;
use crate::vessel::{Hull, Vessel};
use glam::DVec3;

/// Grid steps of a hull table.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HullLutSpec {
    /// Δθ, degrees (divides 180).
    pub dtheta: f64,
    /// Δφ, degrees (divides 360).
    pub dphi: f64,
    /// ΔH in units of r/100 (divides 200).
    pub dh: f64,
    /// Cells whose error, checked against exact at build time, could exceed this (cc) answer
    /// by exact evaluation instead; `None`: only the cells where the mouth is level do.
    pub tolerance: Option<f64>,
}

/// One (θ, φ) column: (v, A) at H nodes `first..first + len`, stored in the table's node array
/// from `start`; below them (0, 0), above (total, 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Column {
    first: i32,
    /// Which mouth vertex is the overflow point at this column's tilt.
    overflow: u32,
    start: u32,
    len: u32,
}

/// The hull table of one vessel's cavity (or outer hull).
#[derive(Clone, Debug)]
pub struct HullLut {
    spec: HullLutSpec,
    radius: f64,
    step: f64,
    nh: i32,
    total: f64,
    grid: TiltGrid,
    columns: Vec<Column>,
    /// Every column's (v, A) nodes, one after another.
    nodes: Vec<[f32; 2]>,
    /// Mouth vertices in loop order, vessel frame relative to C (cm): F_y = min over them of up·m.
    mouth: Vec<DVec3>,
    /// Per cell (indexed by its first column): answered by exact evaluation.
    stiff: Vec<bool>,
    /// The vessel, kept for the stiff cells (`None` when there are none).
    exact: Option<Box<Vessel>>,
    outer: bool,
    bound: f64,
}

/// Two tables are equal when every stored number is (bit for bit, for f32 and f64 alike).
impl PartialEq for HullLut {
    fn eq(&self, o: &Self) -> bool {
        self.spec == o.spec
            && self.radius.to_bits() == o.radius.to_bits()
            && self.grid == o.grid
            && self.columns == o.columns
            && self.nodes.iter().flatten().map(|x| x.to_bits()).eq(o.nodes.iter().flatten().map(|x| x.to_bits()))
            && self.stiff == o.stiff
            && self.mouth == o.mouth
            && self.outer == o.outer
            && self.bound.to_bits() == o.bound.to_bits()
    }
}

/// Power-basis coefficients in t ∈ [0, 1] of the cubic Hermite piece from `p` to `q` (value,
/// slope per cm) over an interval of `h` cm.
#[inline]
pub(super) fn hermite(p: [f64; 2], q: [f64; 2], h: f64) -> [f64; 4] {
    let (m0, m1) = (p[1] * h, q[1] * h);
    [p[0], m0, -3.0 * p[0] - 2.0 * m0 + 3.0 * q[0] - m1, 2.0 * p[0] + m0 - 2.0 * q[0] + m1]
}

/// The cubic `c` (power basis) at t.
#[inline]
pub(super) fn horner(c: &[f64; 4], t: f64) -> f64 {
    ((c[3] * t + c[2]) * t + c[1]) * t + c[0]
}

/// Fritsch–Carlson: limit the (value, slope) nodes of a monotone sequence, `step` apart, so every
/// Hermite piece stays monotone (rising or falling); a slope against its piece's direction is
/// made flat.
pub(super) fn limit_slopes(nodes: &mut [[f64; 2]], step: f64) {
    for k in 0..nodes.len().saturating_sub(1) {
        let secant = (nodes[k + 1][0] - nodes[k][0]) / step;
        if secant == 0.0 {
            nodes[k][1] = 0.0;
            nodes[k + 1][1] = 0.0;
            continue;
        }
        let (a, b) = ((nodes[k][1] / secant).max(0.0), (nodes[k + 1][1] / secant).max(0.0));
        let s = a * a + b * b;
        let tau = if s > 9.0 { 3.0 / s.sqrt() } else { 1.0 };
        nodes[k][1] = tau * a * secant;
        nodes[k + 1][1] = tau * b * secant;
    }
}

/// Columns from each column's (first node, overflow vertex, (v, A) at its nodes): slopes
/// limited so every piece rises, stored as f32 one band after another.
fn pack(bands: Vec<(i32, u32, Vec<[f64; 2]>)>, step: f64) -> (Vec<Column>, Vec<[f32; 2]>) {
    let mut columns = Vec::with_capacity(bands.len());
    let mut nodes = Vec::with_capacity(bands.iter().map(|b| b.2.len()).sum());
    for (first, overflow, mut band) in bands {
        limit_slopes(&mut band, step);
        columns.push(Column { first, overflow, start: nodes.len() as u32, len: band.len() as u32 });
        nodes.extend(band.into_iter().map(|[v, a]| [v as f32, a as f32]));
    }
    (columns, nodes)
}

/// From each cell's error at its check tilts (indexed by its first column; infinite: answered
/// exactly), which cells answer exactly and the stated bound: twice the largest error of the
/// others plus f32 rounding of `total` (cc); a cell whose stated error would pass `tolerance` is
/// stiff.
pub(super) fn certify(
    errors: Vec<(usize, f64)>,
    columns: usize,
    tolerance: Option<f64>,
    total: f64,
) -> (Vec<bool>, f64) {
    let tol = tolerance.unwrap_or(f64::INFINITY);
    let rounding = total * f32::EPSILON as f64;
    let mut stiff = vec![false; columns];
    let mut bound: f64 = 0.0;
    for (c, e) in errors {
        let stated = 2.0 * e + rounding;
        if !e.is_finite() || stated > tol {
            stiff[c] = true;
        } else {
            bound = bound.max(stated);
        }
    }
    (stiff, bound)
}

/// Each face of `hull` (its outward normal) with the most v's slope in tilt can jump by where
/// the face turns level, cc per radian: its area times its extent (∫ over the face of the
/// distance from the line it turns about).
fn kinks(hull: &Hull) -> Vec<(DVec3, f64)> {
    hull.faces()
        .into_iter()
        .map(|(p, tris)| {
            let area: f64 = tris.iter().map(|&t| hull.areas[t].length() / 2.0).sum();
            // Each corner once (a face's triangles share them: a fan over n corners lists 3n − 6).
            let mut ids: Vec<u32> = tris.iter().flat_map(|&t| hull.triangles[t]).collect();
            ids.sort_unstable();
            ids.dedup();
            let corners: Vec<DVec3> = ids.iter().map(|&i| hull.vertices[i as usize]).collect();
            let extent =
                corners.iter().flat_map(|a| corners.iter().map(move |b| (*a - *b).length())).fold(0.0, f64::max);
            (p.normal, area * extent)
        })
        .collect()
}

/// A cell edge's two columns ([`EDGES`]' places in `cell`), in increasing order.
fn edge_key(cell: &Cell, ends: [usize; 2]) -> [usize; 2] {
    let (a, b) = (cell.cols[ends[0]], cell.cols[ends[1]]);
    [a.min(b), a.max(b)]
}

/// The checks cells share, each made once: every column's own error (the corner of up to four
/// cells) and the blend's at the middle of every edge (of two), by the edge's two columns alone,
/// whose bands reach at least as high as a cell's four.
pub(super) struct Shared {
    /// By column; infinite where no checked cell has that corner.
    columns: Vec<f64>,
    /// By [`edge_key`].
    edges: std::collections::HashMap<[usize; 2], f64>,
}

impl Shared {
    /// The shared checks of the cells of `g` that `open` keeps (by cell index), `check` giving the
    /// error at grid coordinates (i, j) with that point's blend.
    pub(super) fn of(g: &TiltGrid, open: &[bool], check: impl Fn(f64, f64, &Cell) -> f64 + Sync) -> Shared {
        let per_row = g.cells_per_row();
        let mut corners = vec![false; g.len()];
        let mut middles: std::collections::HashMap<[usize; 2], (f64, f64)> = std::collections::HashMap::new();
        for n in (0..g.cells()).filter(|&n| open[n]) {
            let cell = g.cell_centre(n).1;
            let (i, j) = ((n / per_row) as f64, (n % per_row) as f64);
            for c in cell.cols {
                corners[c] = true;
            }
            for (s, t, ends) in EDGES {
                middles.entry(edge_key(&cell, ends)).or_insert((i + s, j + t));
            }
        }
        let columns = corners
            .into_par_iter()
            .enumerate()
            .map(|(c, needed)| {
                let own = Cell { cols: [c; 4], w: [1.0, 0.0, 0.0, 0.0] };
                if needed { check((c / g.nphi) as f64, (c % g.nphi) as f64, &own) } else { f64::INFINITY }
            })
            .collect();
        let middles: Vec<([usize; 2], (f64, f64))> = middles.into_iter().collect();
        let edges = middles
            .into_par_iter()
            .map(|([a, b], (i, j))| ([a, b], check(i, j, &Cell { cols: [a, b, a, b], w: [0.5, 0.5, 0.0, 0.0] })))
            .collect();
        Shared { columns, edges }
    }

    /// The largest error of `cell`'s corners and the middles of its edges.
    pub(super) fn worst(&self, cell: &Cell) -> f64 {
        let corners = cell.cols.iter().map(|&c| self.columns[c]).fold(0.0, f64::max);
        EDGES
            .iter()
            .map(|e| self.edges.get(&edge_key(cell, e.2)).copied().unwrap_or(f64::INFINITY))
            .fold(corners, f64::max)
    }
}

/// Where inside a cell (fractions along θ and φ) the build checks the blend against exact: its
/// centre, where a smooth v makes the blend err most, and halfway from it to each corner, where a
/// vertex or edge crossing the level off the centre does (checked at the centre alone, samples
/// inside cells erred by up to 1.9× the stated bound on generated vessels).
pub(super) const INSIDE: [(f64, f64); 5] = [(0.5, 0.5), (0.25, 0.25), (0.25, 0.75), (0.75, 0.25), (0.75, 0.75)];

/// The middle of each edge of a cell, where the blend of two corners alone errs (checked inside
/// only, 12 of 75 fresh seeds of 200 generated vessels erred by up to 2.10× the stated bound): as
/// (fraction along θ, along φ, the two corners' places in [`Cell::cols`]). Two cells share an
/// edge, and its check.
pub(super) const EDGES: [(f64, f64, [usize; 2]); 4] =
    [(0.5, 0.0, [0, 2]), (0.0, 0.5, [0, 1]), (1.0, 0.5, [2, 3]), (0.5, 1.0, [1, 3])];

/// The closed cavity's (or, with `outer`, outer hull's) volume and cross-section below H.
fn unclamped(at: &crate::vessel::VesselAt, outer: bool, height: f64) -> (f64, f64) {
    if outer { at.outer_volume_and_area_unclamped(height) } else { at.volume_and_area_unclamped(height) }
}

impl HullLut {
    /// Build the cavity table over `range` (columns in parallel; bit-identical for any thread count).
    pub fn build(vessel: &Vessel, spec: HullLutSpec, range: TiltRange) -> Result<HullLut, TableError> {
        Self::build_of(vessel, spec, range, false)
    }

    /// The same for the outer hull (v⁺, walls included), clamped at the cavity's F_y like v.
    pub fn build_outer(vessel: &Vessel, spec: HullLutSpec, range: TiltRange) -> Result<HullLut, TableError> {
        Self::build_of(vessel, spec, range, true)
    }

    /// The table of one closed convex solid (a compound vessel's part, or one of its outer
    /// solids) over `range`: v̂(H), no clamp, no mouth, with `hull` given about its own centre
    /// (every vertex within `radius` of the origin, so the tilt turns it about itself) and H
    /// nodes `step` cm apart from −radius. Nothing is checked or answered exactly here:
    /// [`super::parts::PartsLut`] checks the sums its bodies use.
    pub fn closed(
        hull: &Hull,
        radius: f64,
        step: f64,
        spec: HullLutSpec,
        range: TiltRange,
    ) -> Result<HullLut, TableError> {
        let grid = TiltGrid::over(spec.dtheta, spec.dphi, range)?;
        let r = radius;
        let nh = ((2.0 * r / step).ceil() as i32 + 1).max(2);
        let bands: Vec<(i32, u32, Vec<[f64; 2]>)> = (0..grid.len())
            .into_par_iter()
            .map(|c| {
                let at = HullAt::new(hull, grid.tilt(c).up_in_vessel());
                let (lo, hi) = at.extent();
                let first = (((lo + r) / step).floor() as i32).clamp(0, nh - 1);
                let last = (((hi + r) / step).ceil() as i32).clamp(first, nh - 1);
                let levels: Vec<f64> = (first..=last).map(|k| -r + k as f64 * step).collect();
                let nodes = at.below_column(&levels).into_iter().map(|(v, a)| [v, a]).collect();
                (first, 0, nodes)
            })
            .collect();
        let (columns, nodes) = pack(bands, step);
        Ok(HullLut {
            spec,
            radius: r,
            step,
            nh,
            total: hull.volume,
            grid,
            columns,
            nodes,
            mouth: Vec::new(),
            stiff: vec![false; grid.len()],
            exact: None,
            outer: false,
            bound: 0.0,
        })
    }

    fn build_of(vessel: &Vessel, spec: HullLutSpec, range: TiltRange, outer: bool) -> Result<HullLut, TableError> {
        let grid = TiltGrid::over(spec.dtheta, spec.dphi, range)?;
        if !divides(spec.dh, 200.0) {
            return Err(TableError::HeightStep { what: "height", step: spec.dh, rule: "divide 200" });
        }
        let r = vessel.radius;
        let step = spec.dh * r / 100.0;
        let nh = (200.0 / spec.dh).round() as i32 + 1;
        let total = if outer { vessel.outer.volume } else { vessel.cavity.volume };
        let mouth: Vec<DVec3> = vessel.mouth.iter().map(|&m| vessel.cavity.vertices[m as usize]).collect();
        // A query in a cell adjacent to a column reads it up to that query's F_y: store each band up
        // to the highest F_y of the neighbouring nodes, plus what F_y can rise inside a cell.
        let (dt, dp) = (spec.dtheta.to_radians(), spec.dphi.to_radians());
        let rise = r * (dt * dt + dp * dp) + 2.0 * step;
        let bands: Vec<(i32, u32, Vec<[f64; 2]>)> = (0..grid.len())
            .into_par_iter()
            .map(|c| {
                let tilt = grid.tilt(c);
                let at = vessel.at(tilt);
                let node = |h: f64| (h + r) / step;
                let (i, j) = ((c / grid.nphi) as f64, (c % grid.nphi) as f64);
                let mut reach = f64::NEG_INFINITY;
                for di in [-1.0, 0.0, 1.0] {
                    for dj in [-1.0, 0.0, 1.0] {
                        reach = reach.max(vessel.overflow_of(grid.tilt_at(i + di, j + dj).up_in_vessel()).1);
                    }
                }
                let lo = if outer { at.outer_bottom() } else { at.bottom() };
                let first = (node(lo).floor() as i32).clamp(0, nh - 1);
                let last = (node(reach + rise).ceil() as i32).clamp(first, nh - 1);
                let nodes: Vec<[f64; 2]> = (first..=last)
                    .map(|k| {
                        let (v, a) = unclamped(&at, outer, -r + k as f64 * step);
                        [v, a]
                    })
                    .collect();
                (first, at.overflow_index() as u32, nodes)
            })
            .collect();
        let (columns, nodes) = pack(bands, step);
        let mut lut = HullLut {
            spec,
            radius: r,
            step,
            nh,
            total,
            grid,
            columns,
            nodes,
            mouth,
            stiff: Vec::new(),
            exact: None,
            outer,
            bound: 0.0,
        };
        lut.check(vessel);
        Ok(lut)
    }

    /// Bound every cell's error at its check tilts and corners over every level ([`super::bound`]),
    /// add what a face turning level in it can add, and mark the cells whose stated error could
    /// exceed the tolerance, or where the mouth is level; set the stated bound.
    fn check(&mut self, vessel: &Vessel) {
        let g = self.grid;
        // Where the mouth face is level (within the cell's diagonal) the closed hull's volume has a
        // kink just below F that no check at points resolves: those cells answer exactly.
        let level = g.level_cos();
        let hull = if self.outer && vessel.thickness != 0.0 { &vessel.outer } else { &vessel.cavity };
        let kinks = kinks(hull);
        let across = (g.dtheta + g.dphi).to_radians() / 4.0;
        // The cells not answered exactly whatever their error, and the checks they share.
        let open: Vec<bool> =
            (0..g.cells()).map(|n| vessel.mouth_normal.dot(g.cell_centre(n).0.up_in_vessel()).abs() < level).collect();
        let shared = Shared::of(&g, &open, |i, j, cell| self.error_at(vessel, hull, cell, i, j));
        let errors: Vec<(usize, f64)> = (0..g.cells())
            .into_par_iter()
            .map(|n| {
                let (tilt, cell) = g.cell_centre(n);
                let up = tilt.up_in_vessel();
                if !open[n] {
                    return (cell.cols[0], f64::INFINITY);
                }
                // A face that can be level in the cell puts a kink in v that checks at points
                // can miss: the blend errs by at most the kink's size times a quarter step.
                let kink: f64 = kinks.iter().filter(|(m, _)| m.dot(up).abs() >= level).map(|(_, j)| j * across).sum();
                (cell.cols[0], self.cell_error(vessel, hull, n, &cell, &shared) + kink / 2.0)
            })
            .collect();
        let (stiff, bound) = certify(errors, self.columns.len(), self.spec.tolerance, self.total);
        if stiff.iter().any(|&s| s) {
            self.exact = Some(Box::new(vessel.clone()));
        }
        self.stiff = stiff;
        self.bound = bound;
    }

    /// The largest |blend − v̂| at the tilt at grid coordinates (`i`, `j`) in `cell` (its own
    /// weights), over every level from the cell's lowest node to where a query there is clamped
    /// (F_y), for the closed `hull` the table holds: bounded over H, not sampled
    /// ([`Along`]).
    fn error_at(&self, vessel: &Vessel, hull: &Hull, cell: &Cell, i: f64, j: f64) -> f64 {
        let top = vessel.overflow_of(self.grid.tilt_at(i, j).up_in_vessel()).1;
        self.spans_at(hull, cell, i, j, top).1.into_iter().map(|s| s.2).fold(0.0, f64::max)
    }

    /// The bounds [`HullLut::error_at`] takes the largest of, span by span (lowest and highest
    /// height, bound; each span within one node interval), with the first node's index: up to
    /// `until` (the tilt's F_y, or a level a query elsewhere in the cell may reach; a closed
    /// solid's table, infinity: every level).
    pub(super) fn spans_at(&self, hull: &Hull, cell: &Cell, i: f64, j: f64, until: f64) -> (i32, Vec<(f64, f64, f64)>) {
        let (g, step) = (self.grid, self.step);
        let node_h = |k: i32| -self.radius + k as f64 * step;
        // Below the lowest band's first node the blend and v̂ are both 0; no band ends below F_y
        // in the cells around its column.
        let (klo, khi) = self.shared_nodes(cell);
        let up = g.tilt_at(i, j).up_in_vessel();
        let at = HullAt::new(hull, up);
        let top = until.min(node_h(khi));
        let kend = (((top + self.radius) / step).ceil() as i32).clamp(klo + 1, khi);
        let exact = at.below_column(&(klo..=kend).map(node_h).collect::<Vec<f64>>());
        let along = Along {
            exact: &exact,
            start: node_h(klo),
            step,
            until: top,
            extent: at.extent(),
            total: hull.volume,
            at: |h| at.below(h),
            enough: self.enough(),
        };
        (klo, along.spans(|k| self.piece(cell, klo + k as i32), 0))
    }

    /// Certify the stated bound from the geometry ([`super::certify`]), each cell split into
    /// quarters up to `depth` times, and answer exactly every cell it does not certify, so that
    /// the stated bound, unchanged, is derived on every cell the table answers from its nodes.
    /// A table without a tolerance (no cell answered exactly for its error) is only certified,
    /// not changed. The certificate says what was found before the cells were marked.
    pub fn certify(&mut self, vessel: &Vessel, depth: u32) -> super::certify::Certificate {
        let certificate = super::certify::certify(vessel, self, depth);
        if self.spec.tolerance.is_some() && !certificate.failed.is_empty() {
            let g = self.grid;
            for &(n, _) in &certificate.failed {
                self.stiff[g.cell_centre(n).1.cols[0]] = true;
            }
            self.exact.get_or_insert_with(|| Box::new(vessel.clone()));
        }
        certificate
    }

    /// What a certificate of the table ([`super::certify`]) reads: the H node step and the node
    /// heights' origin (cm about C), the node range a cell's four bands share (first, last), and
    /// whether a cell (by its first column) answers exactly.
    pub(super) fn node_step(&self) -> (f64, f64) {
        (self.step, -self.radius)
    }

    /// The node range a cell's blend holds data for: the lowest first node of its four bands to
    /// the lowest last one. A closed solid's table ([`HullLut::closed`]) holds the exact v̂ at
    /// every node (0 below a band, the total above it), so its range runs to the highest last
    /// node, past which all four columns hold the total.
    pub(super) fn shared_nodes(&self, cell: &Cell) -> (i32, i32) {
        let cols = cell.cols.map(|c| self.columns[c]);
        let klo = cols.iter().map(|c| c.first).min().unwrap_or(0);
        let last = cols.iter().map(|c| c.first + c.len as i32 - 1);
        let khi =
            if self.mouth.is_empty() { last.max().unwrap_or(0).min(self.nh - 1) } else { last.min().unwrap_or(0) };
        (klo, khi.max(klo + 1))
    }

    /// Whether the cell whose first column is `c` answers by exact evaluation.
    pub(super) fn is_stiff_cell(&self, c: usize) -> bool {
        self.stiff.get(c).copied().unwrap_or(false)
    }

    /// The closed solid the table holds for `vessel`: its cavity, or its outer hull.
    pub(super) fn solid<'v>(&self, vessel: &'v Vessel) -> &'v Hull {
        if self.outer && vessel.thickness != 0.0 { &vessel.outer } else { &vessel.cavity }
    }

    /// For a closed table ([`HullLut::closed`]) of a solid seen through `at` in another frame
    /// (its heights `offset` above this table's), its error in `cell` at `at`'s tilt on each node
    /// interval, bounded over every level in it ([`Along::spans`]): the intervals
    /// as (lowest and highest height in `at`'s frame, bound).
    pub(super) fn interval_errors(&self, at: &HullAt, offset: f64, cell: &Cell) -> Vec<(f64, f64, f64)> {
        let step = self.step;
        let node_h = |k: i32| -self.radius + k as f64 * step;
        let cols = cell.cols.map(|c| self.columns[c]);
        // Below the lowest band and above the highest both are exact (0, and the total).
        let klo = cols.iter().map(|c| c.first).min().unwrap_or(0);
        let khi = cols.iter().map(|c| c.first + c.len as i32).max().unwrap_or(0).clamp(klo + 1, self.nh - 1);
        let exact = at.below_column(&(klo..=khi).map(|k| node_h(k) + offset).collect::<Vec<f64>>());
        let (lo, hi) = at.extent();
        let along = Along {
            exact: &exact,
            start: node_h(klo),
            step,
            until: f64::INFINITY,
            extent: (lo - offset, hi - offset),
            total: self.total,
            at: |h| at.below(h + offset),
            enough: self.enough(),
        };
        // Halved once at least, so that sums over solids at one level stay close to the errors.
        let spans = along.spans(|k| self.piece(cell, klo + k as i32), 1);
        spans.into_iter().map(|(lo, hi, b)| (lo + offset, hi + offset, b)).collect()
    }

    /// An error this small needs no closer bound: a sixteenth of the tolerance (the stated bound
    /// doubles it), or 10⁻⁴ of the volume for a pure table.
    fn enough(&self) -> f64 {
        self.spec.tolerance.map_or(1e-4 * self.total, |t| t / 16.0)
    }

    /// The largest |blend − v̂| of cell `n` (its `cell`) at its check tilts ([`INSIDE`], and its
    /// corners and edges' from `shared`), over every level.
    fn cell_error(&self, vessel: &Vessel, hull: &Hull, n: usize, cell: &Cell, shared: &Shared) -> f64 {
        let per_row = self.grid.cells_per_row();
        let (i, j) = ((n / per_row) as f64, (n % per_row) as f64);
        let mut worst = shared.worst(cell);
        for (s, t) in INSIDE {
            let here = Cell { cols: cell.cols, w: [(1.0 - s) * (1.0 - t), (1.0 - s) * t, s * (1.0 - t), s * t] };
            worst = worst.max(self.error_at(vessel, hull, &here, i + s, j + t));
        }
        worst + 1e-11 * self.total
    }

    /// The tilt grid (a compound vessel's part tables share one).
    pub(super) fn grid(&self) -> TiltGrid {
        self.grid
    }

    /// The grid steps.
    pub fn spec(&self) -> HullLutSpec {
        self.spec
    }

    /// The tilt range the table covers.
    pub fn range(&self) -> TiltRange {
        self.grid.range()
    }

    /// Bytes held by the table (not counting the vessel kept for stiff cells, which exact
    /// evaluation holds anyway).
    pub fn bytes(&self) -> usize {
        self.columns.len() * std::mem::size_of::<Column>()
            + self.nodes.len() * 8
            + self.mouth.len() * 24
            + self.stiff.len()
            + std::mem::size_of::<Self>()
    }

    /// (v, A) of column `c` at H node `k`.
    #[inline]
    fn node(&self, c: usize, k: i32) -> [f64; 2] {
        let col = &self.columns[c];
        let i = k - col.first;
        if i < 0 {
            [0.0, 0.0]
        } else if (i as u32) < col.len {
            let n = self.nodes[(col.start + i as u32) as usize];
            [n[0] as f64, n[1] as f64]
        } else {
            [self.total, 0.0]
        }
    }

    /// The blended cubic (power basis in t ∈ [0, 1]) between H nodes k and k + 1. A Hermite
    /// piece is linear in its end values and slopes, so the four columns' (v, A) are blended
    /// first and one piece is built from the blend.
    #[inline]
    fn piece(&self, cell: &Cell, k: i32) -> [f64; 4] {
        let (mut p, mut q) = ([0.0; 2], [0.0; 2]);
        for c in 0..4 {
            let (a, b, w) = (self.node(cell.cols[c], k), self.node(cell.cols[c], k + 1), cell.w[c]);
            p[0] += w * a[0];
            p[1] += w * a[1];
            q[0] += w * b[0];
            q[1] += w * b[1];
        }
        hermite(p, q, self.step)
    }

    #[inline]
    fn node_sum(&self, cell: &Cell, k: i32) -> f64 {
        (0..4).map(|c| cell.w[c] * self.node(cell.cols[c], k)[0]).sum()
    }

    /// The blend at height H (cm relative to C), unclamped.
    #[inline]
    pub(super) fn blend(&self, cell: &Cell, height: f64) -> f64 {
        let x = ((height + self.radius) / self.step).clamp(0.0, (self.nh - 1) as f64);
        let k = (x.floor() as i32).min(self.nh - 2);
        horner(&self.piece(cell, k), x - k as f64)
    }

    /// F_y at `tilt` in `cell` (cm relative to C): the sequential search of the paper, over the arc
    /// of the mouth loop between the corners' overflow vertices when that arc is short (the lowest
    /// vertex of a convex loop moves along it monotonically with the tilt), else over all of it.
    fn overflow_in(&self, cell: &Cell, tilt: Tilt) -> f64 {
        let up = tilt.up_in_vessel();
        let n = self.mouth.len();
        let o = cell.cols.map(|c| self.columns[c].overflow as usize);
        // The shortest circular arc holding the four indices: from o[s], going up by `span`.
        let mut best = (0, n);
        for &s in &o {
            let span = o.iter().map(|&x| (x + n - s) % n).max().unwrap_or(0);
            if span < best.1 {
                best = (s, span);
            }
        }
        if best.1 > 16 || n <= 24 {
            return self.mouth.iter().map(|m| up.dot(*m)).fold(f64::INFINITY, f64::min);
        }
        (0..best.1 + 3).map(|d| up.dot(self.mouth[(best.0 + n + d - 1) % n])).fold(f64::INFINITY, f64::min)
    }

    /// F_y at `tilt` (cm relative to C), as the table's clamp uses it.
    pub fn overflow_height(&self, tilt: Tilt) -> f64 {
        self.overflow_in(&self.grid.cell(tilt), tilt)
    }

    /// The stored closed-hull volumes as a dense (θ, φ, H) array over the nodes any column holds
    /// (below a band 0, above it the hull's volume).
    pub fn dense(&self) -> super::Dense {
        let bands: Vec<(i32, usize)> = self.columns.iter().map(|c| (c.first, c.len as usize)).collect();
        super::Dense::gather(&self.grid, &bands, |c, k| self.node(c, k)[0] as f32, -self.radius, self.step)
    }

    /// Whether `tilt` falls in a cell answered by exact evaluation.
    pub fn is_stiff_at(&self, tilt: Tilt) -> bool {
        self.stiff[self.grid.cell(tilt).cols[0]]
    }

    /// Cells of the grid and how many of them answer exactly.
    pub fn stiff_cells(&self) -> (usize, usize) {
        (self.grid.cells(), self.stiff.iter().filter(|&&s| s).count())
    }

    /// The cell of `tilt`, or why the table cannot answer there.
    pub fn cell(&self, tilt: Tilt) -> Result<Cell, TableError> {
        self.grid.cell_within(tilt)
    }

    /// Locate `tilt` in the grid, or say why the table cannot answer there.
    pub fn try_locate(&self, tilt: Tilt) -> Result<Located, TableError> {
        Ok(self.located(self.cell(tilt)?, tilt))
    }

    /// Locate `tilt` (cell, weights and F_y) once for several queries at it; outside the tilt
    /// range the nearest covered columns answer.
    pub fn locate(&self, tilt: Tilt) -> Located {
        self.located(self.grid.cell(tilt), tilt)
    }

    fn located(&self, cell: Cell, tilt: Tilt) -> Located {
        let exact = self.stiff[cell.cols[0]];
        let top = if exact { f64::NAN } else { self.overflow_in(&cell, tilt) };
        Located { tilt, cell, top, exact }
    }

    /// v(θ, φ, H) from the table, cc; `Err` outside the tilt range.
    pub fn try_volume(&self, tilt: Tilt, height: f64) -> Result<f64, TableError> {
        Ok(self.volume_and_area_at(&self.try_locate(tilt)?, height).0)
    }

    /// Vm(θ, φ) from the table, cc; `Err` outside the tilt range.
    pub fn try_max_volume(&self, tilt: Tilt) -> Result<f64, TableError> {
        Ok(self.max_volume_at(&self.try_locate(tilt)?))
    }

    /// dv/dH of the interpolant (cm²; 0 above F_y); `Err` outside the tilt range.
    pub fn try_area(&self, tilt: Tilt, height: f64) -> Result<f64, TableError> {
        Ok(self.volume_and_area_at(&self.try_locate(tilt)?, height).1)
    }

    /// h(θ, φ, V) from the same interpolant, cm; `Err` outside the tilt range.
    pub fn try_height(&self, tilt: Tilt, volume: f64) -> Result<f64, TableError> {
        Ok(self.height_at(&self.try_locate(tilt)?, volume))
    }

    /// v(θ, φ, H), cc; outside the tilt range the nearest covered columns answer.
    pub fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        self.volume_and_area(tilt, height).0
    }

    /// (v, dv/dH) at (θ, φ, H), cc and cm²; outside the tilt range the nearest covered columns answer.
    pub fn volume_and_area(&self, tilt: Tilt, height: f64) -> (f64, f64) {
        self.volume_and_area_at(&self.locate(tilt), height)
    }

    /// Vm(θ, φ), cc; outside the tilt range the nearest covered columns answer.
    pub fn max_volume(&self, tilt: Tilt) -> f64 {
        self.max_volume_at(&self.locate(tilt))
    }

    /// dv/dH of the interpolant, cm²; outside the tilt range the nearest covered columns answer.
    pub fn area(&self, tilt: Tilt, height: f64) -> f64 {
        self.volume_and_area(tilt, height).1
    }

    /// h(θ, φ, V), cm; outside the tilt range the nearest covered columns answer.
    pub fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        self.height_at(&self.locate(tilt), volume)
    }

    /// The vessel kept for stiff cells (present whenever a cell is stiff).
    fn exact_vessel(&self) -> &Vessel {
        self.exact.as_deref().expect("a stiff cell keeps its vessel")
    }

    /// Vm at a located tilt, cc.
    pub fn max_volume_at(&self, at: &Located) -> f64 {
        if at.exact {
            let v = self.exact_vessel().at(at.tilt);
            return if self.outer { v.outer_volume(v.overflow_height()) } else { v.max_volume() };
        }
        self.blend(&at.cell, at.top)
    }

    /// (v, dv/dH) at a located tilt and H (cm relative to C): one blended Hermite piece.
    #[inline]
    pub fn volume_and_area_at(&self, at: &Located, height: f64) -> (f64, f64) {
        if at.exact {
            let v = self.exact_vessel().at(at.tilt);
            return if self.outer { v.outer_volume_and_area(height) } else { v.volume_and_area(height) };
        }
        if height > at.top {
            return (self.blend(&at.cell, at.top), 0.0);
        }
        self.blend_and_slope(&at.cell, height)
    }

    /// (v, dv/dH) of the blend in `cell` at H (cm relative to the table's origin), unclamped: one
    /// Hermite piece, its slope 0 outside the nodes.
    #[inline]
    pub(super) fn blend_and_slope(&self, cell: &Cell, height: f64) -> (f64, f64) {
        let x = (height + self.radius) / self.step;
        let xc = x.clamp(0.0, (self.nh - 1) as f64);
        let k = (xc.floor() as i32).min(self.nh - 2);
        let (c, t) = (self.piece(cell, k), xc - k as f64);
        let inside = x >= 0.0 && x <= (self.nh - 1) as f64;
        let area = if inside { ((3.0 * c[3] * t + 2.0 * c[2]) * t + c[1]) / self.step } else { 0.0 };
        (horner(&c, t), area)
    }

    /// h(θ, φ, V) by inverting the same interpolant: v(h(V)) = V for 0 < V < Vm, and h is
    /// monotone in V (every corner's column is monotone and the tilt weights are positive).
    /// V ≤ 0 gives the lowest level of the blend's rising part, V ≥ Vm gives F_y.
    pub fn height_at(&self, at: &Located, volume: f64) -> f64 {
        if at.exact {
            return self.exact_vessel().at(at.tilt).height(volume);
        }
        let (cell, top) = (&at.cell, at.top);
        let node_h = |k: i32, t: f64| -self.radius + (k as f64 + t) * self.step;
        let ktop = (((top + self.radius) / self.step).floor() as i32).clamp(0, self.nh - 2);
        let klo = cell.cols.iter().map(|&c| self.columns[c].first).min().unwrap_or(0).clamp(0, ktop);
        if !(volume > 0.0) {
            return node_h(klo, 0.0).min(top);
        }
        if volume >= self.blend(cell, top) {
            return top;
        }
        // Nodes klo..=ktop: S(klo) = 0 ≤ V; S(ktop + 1) ≥ v(top) > V. Find S(a) ≤ V < S(a + 1).
        let a = super::last_node_at_most(klo, ktop + 1, volume, |m| self.node_sum(cell, m));
        // The blend is one rising cubic in t on [0, 1]: Newton in a shrinking bracket.
        let c = self.piece(cell, a);
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let mut t = if c[1] > 0.0 { ((volume - c[0]) / c[1]).clamp(0.0, 1.0) } else { 0.5 };
        for _ in 0..60 {
            let f = horner(&c, t) - volume;
            if f < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let slope = (3.0 * c[3] * t + 2.0 * c[2]) * t + c[1];
            let next = if slope > 0.0 { t - f / slope } else { f64::NAN };
            let next = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
            let done = (next - t).abs() <= 1e-15 || hi - lo <= 1e-15;
            t = next;
            if done {
                break;
            }
        }
        node_h(a, t).min(top)
    }

    /// The table's own bound on |v_table − v_exact|, cc (its API: tests hold it to this): twice
    /// the largest error, bounded over every level up to F_y, at the check tilts and corners of a
    /// cell the table answers, with its kink terms, plus f32 rounding of the total. Stiff cells
    /// answer exactly and add nothing; nor does the clamp, which is at the exact F_y.
    pub fn error_bound(&self) -> f64 {
        self.bound
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use crate::vessel::random;

    /// The error bounded along H ([`HullLut::error_at`]) against the largest of 3 000 levels
    /// sampled up to F_y, at random tilts inside random cells and at columns of generated
    /// vessels' tables (every family): never below it, and near it.
    #[test]
    fn the_error_bounded_along_h_holds_at_every_sampled_level_and_is_close_to_the_largest() {
        let spec = HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: None };
        let mut rng = SplitMix64::new(7);
        let mut ratios = Vec::new();
        for k in 0..32 {
            let (v, family) = random::vessel(k, 11);
            let lut = HullLut::build(&v, spec, TiltRange::ALL).unwrap();
            let g = lut.grid;
            for _ in 0..6 {
                let n = rng.below(g.cells() as u64) as usize;
                // Inside the cell, or at its first column.
                let (s, t) = if rng.unit() < 0.3 { (0.0, 0.0) } else { (rng.unit(), rng.unit()) };
                let per_row = g.cells_per_row();
                let (i, j) = ((n / per_row) as f64, (n % per_row) as f64);
                let (_, cell) = g.cell_centre(n);
                let here = Cell { cols: cell.cols, w: [(1.0 - s) * (1.0 - t), (1.0 - s) * t, s * (1.0 - t), s * t] };
                let bound = lut.error_at(&v, &v.cavity, &here, i + s, j + t);
                let up = g.tilt_at(i + s, j + t).up_in_vessel();
                let at = HullAt::new(&v.cavity, up);
                let lo = -lut.radius + cell.cols.iter().map(|&c| lut.columns[c].first).min().unwrap() as f64 * lut.step;
                let top = v.overflow_of(up).1;
                let sampled = (0..=3000)
                    .map(|q| lo + (top - lo) * q as f64 / 3000.0)
                    .map(|h| (lut.blend(&here, h) - at.below(h).0).abs())
                    .fold(0.0, f64::max);
                assert!(
                    bound >= sampled * (1.0 - 1e-9) - 1e-12 * v.cavity.volume,
                    "{} ({family}) cell {n} at ({s:.3}, {t:.3}): bounded {bound:.6e} below the sampled {sampled:.6e}",
                    v.name
                );
                if sampled > 1e-6 * v.cavity.volume {
                    ratios.push(bound / sampled);
                }
            }
        }
        ratios.sort_by(f64::total_cmp);
        let median = ratios[ratios.len() / 2];
        assert!(ratios.len() > 100 && median < 1.2, "median bound / sampled {median:.3} over {}", ratios.len());
    }
}
