//! Tables for compound vessels, one per part (issue 13): each convex part's closed hull
//! tabulated as the hull table tabulates a convex cavity (v̂ and its slope A at the H nodes,
//! Hermite in H, bilinear over (θ, φ)), about the part's own centre (so a tilt turns it about
//! itself and the blend errs by its own size, not by its distance from C), on one tilt grid and
//! one H step for the whole vessel; a body's functions are the sum of its parts' pieces, each at
//! its own height above its centre.
//! The bodies, saddles and the mouth stay exact geometry ([`crate::vessel::pockets`]); only the
//! parts' volumes below a level come from here. See `src/tables/README.md` ("Compound vessels").

use std::rc::Rc;

use glam::DVec3;
use rayon::prelude::*;

use super::grid::{Cell, TiltGrid, TiltRange};
use super::{HullLut, HullLutSpec, TableError};
use crate::tilt::Tilt;
use crate::vessel::compound::Compound;
use crate::vessel::functions::HullAt;
use crate::vessel::pockets::{PartTable, PartsBelow};
use crate::vessel::{Hull, Vessel};

/// One closed convex solid's table, about the solid's own centre.
#[derive(Clone, Debug)]
pub(super) struct Solid {
    pub(super) table: HullLut,
    /// The centre it is tabulated about (vessel frame relative to C, cm).
    pub(super) center: DVec3,
    /// +1, or −1 for an outer solid counted negatively (an overlap of grown parts).
    pub(super) sign: f64,
}

/// The part tables of one compound vessel: its parts' and, when asked and it has walls, its
/// outer solids' ([`Compound::outer_solids`], signed).
#[derive(Clone, Debug)]
pub struct PartsLut {
    spec: HullLutSpec,
    grid: TiltGrid,
    parts: Vec<Solid>,
    /// The outer solids (empty: v⁺ from the parts, thin walls, or not asked).
    outer: Vec<Solid>,
    /// Per cell (indexed by its first column): answered by exact evaluation.
    stiff: Vec<bool>,
    bound: f64,
}

/// A part table located at one tilt: the cell and its weights, and each solid's centre height.
#[derive(Clone, Debug)]
pub struct PartsAt<'a> {
    lut: &'a PartsLut,
    cell: Cell,
    /// up·centre of each part, then of each outer solid, cm.
    offsets: Vec<f64>,
}

/// A solid about its own centre (its minimal enclosing sphere's): the moved hull, the centre and
/// the radius about it.
pub(super) fn about_centre(h: &Hull) -> (Hull, DVec3, f64) {
    let sphere = crate::vessel::sphere::minimal_enclosing_sphere(&h.vertices);
    let local = h.relative_to(sphere.center);
    let radius = local.vertices.iter().map(|v| v.length()).fold(sphere.radius, f64::max);
    (local, sphere.center, radius)
}

fn solid(h: &Hull, sign: f64, step: f64, spec: HullLutSpec, range: TiltRange) -> Result<Solid, TableError> {
    let (local, center, radius) = about_centre(h);
    Ok(Solid { table: HullLut::closed(&local, radius, step, spec, range)?, center, sign })
}

impl PartsLut {
    /// Build the tables of compound `vessel`'s parts over `range` (and of its outer solids with
    /// `outer`, when it has walls), each about its own centre with H nodes ΔH = dh·r/100 apart
    /// (r the vessel's), then check every cell at its centre tilt against the exact hulls: a
    /// cell whose stated error could exceed `spec.tolerance`, or where a face of any solid is
    /// level within the cell's diagonal, is answered exactly.
    pub fn build(vessel: &Vessel, spec: HullLutSpec, range: TiltRange, outer: bool) -> Result<PartsLut, TableError> {
        if !super::grid::divides(spec.dh, 200.0) {
            return Err(TableError::HeightStep { what: "height", step: spec.dh, rule: "divide 200" });
        }
        let Some(c) = vessel.compound() else { return Err(TableError::NotCompound { name: vessel.name.clone() }) };
        let step = spec.dh * vessel.radius / 100.0;
        let parts = c.parts.iter().map(|h| solid(h, 1.0, step, spec, range)).collect::<Result<Vec<_>, _>>()?;
        let outer = match (&c.walls, outer) {
            (Some(_), true) => c
                .outer_solids()
                .into_iter()
                .map(|(h, less)| solid(h, if less { -1.0 } else { 1.0 }, step, spec, range))
                .collect::<Result<Vec<_>, _>>()?,
            _ => Vec::new(),
        };
        let grid = parts[0].table.grid();
        let mut lut = PartsLut { spec, grid, parts, outer, stiff: Vec::new(), bound: 0.0 };
        lut.check(c);
        Ok(lut)
    }

    /// The error of each cell at its check tilts (inside, the middles of its edges, its corners;
    /// an edge's and a corner's made once for the cells that share it): at each level, the sum
    /// over the parts of each one's |table − exact| bounded over the part of its node interval
    /// holding that level (a body holds at most all of them), and the same over the outer solids;
    /// the largest over all levels. Stated: twice that, plus f32 rounding of the totals.
    fn check(&mut self, c: &Compound) {
        let g = self.grid;
        let level = g.level_cos();
        let outer: Vec<(&Hull, bool)> = if self.outer.is_empty() { Vec::new() } else { c.outer_solids() };
        let planes: Vec<DVec3> = c
            .planes
            .iter()
            .flatten()
            .map(|p| p.normal)
            .chain(outer.iter().flat_map(|(h, _)| h.planes()).map(|p| p.normal))
            .collect();
        let parts: Vec<&Hull> = c.parts.iter().collect();
        let outer_hulls: Vec<&Hull> = outer.iter().map(|o| o.0).collect();
        // At each level a body errs by at most the sum of its parts' errors there: each part's
        // bounded over each of its node intervals, summed where they overlap.
        let worst = |solids: &[Solid], hulls: &[&Hull], up: DVec3, cell: &Cell| -> f64 {
            let mut events: Vec<(f64, f64)> = Vec::new();
            for (s, h) in solids.iter().zip(hulls) {
                let at = HullAt::new(h, up);
                for (lo, hi, b) in s.table.interval_errors(&at, up.dot(s.center), cell) {
                    events.extend([(lo, b), (hi, -b)]);
                }
            }
            // An interval's bound holds on it closed: at a shared end one of the two is enough.
            events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let (mut sum, mut most) = (0.0f64, 0.0f64);
            for (_, b) in events {
                sum += b;
                most = most.max(sum);
            }
            most
        };
        let both = |tilt: Tilt, cell: &Cell| -> f64 {
            let up = tilt.up_in_vessel();
            worst(&self.parts, &parts, up, cell).max(worst(&self.outer, &outer_hulls, up, cell))
        };
        // The cells with no level face, and the checks they share, as the convex table's.
        let open: Vec<bool> = (0..g.cells())
            .map(|n| {
                let up = g.cell_centre(n).0.up_in_vessel();
                planes.iter().all(|p| p.dot(up).abs() < level)
            })
            .collect();
        let shared = super::hull::Shared::of(&g, &open, |i, j, cell| both(g.tilt_at(i, j), cell));
        let errors: Vec<(usize, f64)> = (0..g.cells())
            .into_par_iter()
            .map(|n| {
                let cell = g.cell_centre(n).1;
                if !open[n] {
                    return (cell.cols[0], f64::INFINITY);
                }
                let mut most = shared.worst(&cell);
                for (s, t) in super::hull::INSIDE {
                    let (tilt, cell) = g.cell_point(n, s, t);
                    most = most.max(both(tilt, &cell));
                }
                (cell.cols[0], most)
            })
            .collect();
        let total: f64 = c.volume + outer.iter().map(|(h, _)| h.volume).sum::<f64>();
        (self.stiff, self.bound) = super::hull::certify(errors, g.len(), self.spec.tolerance, total);
    }

    /// Certify the stated bound from the geometry ([`super::certify::certify_parts`]), each
    /// part's cells split into quarters up to `depth` times, and answer exactly every cell it does
    /// not certify, as [`HullLut::certify`] does for a convex vessel's table.
    pub fn certify(&mut self, vessel: &Vessel, depth: u32) -> Result<super::certify::Certificate, TableError> {
        let certificate = super::certify::certify_parts(vessel, self, depth)?;
        if self.spec.tolerance.is_some() {
            let g = self.grid;
            for &(n, _) in &certificate.failed {
                self.stiff[g.cell_centre(n).1.cols[0]] = true;
            }
        }
        Ok(certificate)
    }

    /// What a certificate reads ([`super::certify::certify_parts`]): the tilt grid, the parts'
    /// solids and the outer ones, and whether a cell (by its first column) answers exactly.
    pub(super) fn grid(&self) -> TiltGrid {
        self.grid
    }

    /// See [`PartsLut::grid`].
    pub(super) fn solids(&self) -> (&[Solid], &[Solid]) {
        (&self.parts, &self.outer)
    }

    /// See [`PartsLut::grid`].
    pub(super) fn is_stiff_cell(&self, c: usize) -> bool {
        self.stiff[c]
    }

    /// The steps and the tolerance.
    pub fn spec(&self) -> HullLutSpec {
        self.spec
    }

    /// The tilt range covered.
    pub fn range(&self) -> TiltRange {
        self.grid.range()
    }

    /// The bound on |v_table − v_exact| of any body (any set of parts) and of the outer solid,
    /// cc: twice the largest sum over the solids of their errors at one level (each bounded over
    /// the part of its node interval holding that level) at a cell's check tilts, plus f32
    /// rounding. Stiff cells answer exactly and add nothing.
    pub fn error_bound(&self) -> f64 {
        self.bound
    }

    /// Cells of the grid and how many answer exactly.
    pub fn stiff_cells(&self) -> (usize, usize) {
        (self.grid.cells(), self.stiff.iter().filter(|&&s| s).count())
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.parts.iter().chain(&self.outer).map(|s| s.table.bytes()).sum::<usize>()
            + self.stiff.len()
            + std::mem::size_of::<Self>()
    }

    /// Whether the table covers `tilt` (inside its range).
    pub fn covers(&self, tilt: Tilt) -> bool {
        self.grid.cell_within(tilt).is_ok()
    }

    /// Whether `tilt` falls in a cell answered exactly.
    pub fn is_stiff_at(&self, tilt: Tilt) -> bool {
        self.stiff[self.grid.cell(tilt).cols[0]]
    }

    /// The table located at `tilt`, if it answers there (covered, not stiff).
    pub fn locate(&self, tilt: Tilt) -> Option<PartsAt<'_>> {
        let cell = self.grid.cell_within(tilt).ok()?;
        if self.stiff[cell.cols[0]] {
            return None;
        }
        let up = tilt.up_in_vessel();
        let offsets = self.parts.iter().chain(&self.outer).map(|s| up.dot(s.center)).collect();
        Some(PartsAt { lut: self, cell, offsets })
    }
}

impl PartsAt<'_> {
    /// Σ sign·(v̂, A) of the solids `which` marks (from `first` in the offsets) below `height`:
    /// each solid's Hermite piece at its own height, cubic and slope summed.
    fn sum(&self, solids: &[Solid], first: usize, which: &dyn Fn(usize) -> bool, height: f64) -> (f64, f64) {
        let (mut v, mut a) = (0.0, 0.0);
        for (k, s) in solids.iter().enumerate().filter(|(k, _)| which(*k)) {
            let (dv, da) = s.table.blend_and_slope(&self.cell, height - self.offsets[first + k]);
            v += s.sign * dv;
            a += s.sign * da;
        }
        (v, a)
    }

    /// (v⁺, dv⁺/dH) of the outer solid below `height` (unclamped), or `None` when the table holds
    /// no outer solids (thin walls: the parts are the outer solid).
    pub fn outer(&self, height: f64) -> Option<(f64, f64)> {
        let o = &self.lut.outer;
        (!o.is_empty()).then(|| self.sum(o, self.lut.parts.len(), &|_| true, height))
    }
}

impl PartsBelow for PartsAt<'_> {
    fn below(&self, mask: &dyn Fn(usize) -> bool, level: f64) -> (f64, f64) {
        self.sum(&self.lut.parts, 0, mask, level)
    }
}

impl PartTable for PartsLut {
    fn at(&self, up: DVec3) -> Option<Rc<dyn PartsBelow + '_>> {
        self.locate(Tilt::from_up_in_vessel(up)).map(|p| Rc::new(p) as Rc<dyn PartsBelow>)
    }
}

/// A compound vessel's part tables as a [`super::Table`] of the whole cavity: its functions
/// filled from the lowest point (v(H) the volume below H of the piece that fills from there,
/// Vm the most it holds, h(V) the level of the body that holds the lowest point), as
/// `decant vessel query` answers them for a compound vessel.
#[derive(Clone, Debug)]
pub struct PartsTable {
    /// The part tables.
    pub lut: std::sync::Arc<PartsLut>,
    /// The cavity, vessel frame relative to C.
    pub compound: std::sync::Arc<Compound>,
}

impl PartsTable {
    fn filled(&self, tilt: Tilt, height: f64) -> (f64, f64) {
        crate::vessel::pockets::fill_below(&self.compound, tilt.up_in_vessel(), height, Some(self.lut.as_ref()))
    }
}

impl super::Table for PartsTable {
    fn name(&self) -> String {
        let s = self.lut.spec;
        let t = s.tolerance.map_or(String::new(), |t| format!(" ≤{t}cc"));
        format!("hull-lut per part ({} parts) {}°×{}°×{}r/100{t}", self.lut.parts.len(), s.dtheta, s.dphi, s.dh)
    }
    fn volume(&self, tilt: Tilt, height: f64) -> f64 {
        self.filled(tilt, height).0
    }
    fn height(&self, tilt: Tilt, volume: f64) -> f64 {
        let s = self.compound.settle_by(tilt.up_in_vessel(), volume, Some(self.lut.as_ref()));
        s.bodies.first().map_or(f64::NAN, |b| b.level)
    }
    fn area(&self, tilt: Tilt, height: f64) -> f64 {
        self.filled(tilt, height).1
    }
    fn max_volume(&self, tilt: Tilt) -> f64 {
        self.compound.max_volume_by(tilt.up_in_vessel(), Some(self.lut.as_ref()))
    }
    fn bytes(&self) -> usize {
        self.lut.bytes()
    }
    fn error_bound(&self) -> Option<f64> {
        Some(self.lut.error_bound())
    }
    fn covers(&self, tilt: Tilt) -> bool {
        self.lut.covers(tilt)
    }
    fn exact_at(&self, tilt: Tilt) -> bool {
        self.lut.is_stiff_at(tilt)
    }
    fn exact_fraction(&self) -> f64 {
        let (cells, stiff) = self.lut.stiff_cells();
        stiff as f64 / cells.max(1) as f64
    }
}
