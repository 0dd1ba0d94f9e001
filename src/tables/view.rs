//! A vessel's functions at one orientation, answered by exact evaluation or by a table.
//!
//! The simulation and the uphold solver ask a [`View`]; which one answers is chosen per vessel
//! and run ([`Method`]). The overflow point F is always the sequential search over the mouth
//! vertices (as in the paper), and the surface polygons drawn in the log always come from the
//! exact geometry ([`View::exact`]). A table built over a session's tilt range answers only
//! inside it: outside, the view falls back to exact evaluation and says so
//! ([`View::fell_back`]).

use std::cell::OnceCell;
use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::parts::{PartsLut, PartsTable};
use super::{HullLut, HullLutSpec, Located, PaperLut, PaperLutSpec, Table, TableError, TiltRange};
use crate::tilt::{self, Tilt};
use crate::vessel::functions::HullAt;
use crate::vessel::pockets::{PartTable, PartsBelow};
use crate::vessel::{HeightSolve, Vessel, VesselAt};

/// How the vessel functions are evaluated: one name on every command (`--method`,
/// `--vessel-functions`), in the plan, the bundle and the recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The exact f64 geometry (the reference).
    Exact,
    /// The paper's trilinear table (`lut` is accepted for it).
    #[serde(alias = "lut")]
    PaperLut,
    /// The closed hull's Hermite table, clamped at the exact overflow point, with stiff cells
    /// answered exactly (error at most one particle, 1/N cc).
    HullLut,
}

impl Method {
    /// The name used on the command line and in recordings.
    pub fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::PaperLut => "paper-lut",
            Method::HullLut => "hull-lut",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Grid steps for the tables of a run: Δθ, Δφ (degrees) and ΔH (r/100).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Steps {
    /// Δθ, degrees.
    pub dtheta: f64,
    /// Δφ, degrees.
    pub dphi: f64,
    /// ΔH, r/100.
    pub dh: f64,
}

/// The tables one vessel uses in a run: the cavity's and, when it can be dipped into another
/// vessel and has walls, the outer hull's (v⁺).
pub struct VesselTables {
    /// Which kind.
    pub method: Method,
    /// v, A, h and Vm.
    pub cavity: Box<dyn Table>,
    /// v⁺ and its slope (`None`: v⁺ = v, or never needed).
    pub outer: Option<Box<dyn Table>>,
    /// The tilt range covered.
    pub range: TiltRange,
    /// Build time, ms.
    pub build_ms: f64,
    /// A compound vessel's part tables: its bodies' functions (`cavity` then answers the
    /// functions filled from the lowest point, [`super::parts::PartsTable`]).
    pub parts: Option<Arc<PartsLut>>,
    /// Tables certified ([`VesselTables::build_certified`]): over the cavity's table and the
    /// outer one (or a compound vessel's part tables), the cells certified and those then
    /// answered exactly.
    pub certified: Option<Certified>,
}

/// What certifying a vessel's tables found ([`super::certify`]).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Certified {
    /// Cells the tables answered from nodes after their build.
    pub cells: usize,
    /// Of those, the cells certified (the others now answer exactly).
    pub certified: usize,
    /// Halvings a cell could take.
    pub depth: u32,
    /// Time taken, ms (part of `build_ms`).
    pub ms: f64,
}

impl std::fmt::Debug for VesselTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VesselTables").field("method", &self.method).field("name", &self.cavity.name()).finish()
    }
}

impl VesselTables {
    /// Build the tables of `method` (not `Exact`) for `vessel` over `range`; `outer` asks for the
    /// v⁺ table too (only built when the vessel has walls). `tolerance` (cc) is the hull table's
    /// limit for stiff cells.
    pub fn build(
        vessel: &Vessel,
        method: Method,
        steps: Steps,
        range: TiltRange,
        outer: bool,
        tolerance: f64,
    ) -> Result<VesselTables, TableError> {
        Self::build_certified(vessel, method, steps, range, outer, tolerance, None)
    }

    /// [`VesselTables::build`], and with `certify` a hull table's stated bound certified from the
    /// geometry cell by cell ([`HullLut::certify`], cells split in quarters up to that many
    /// times), the cells it does not certify answered exactly (`decant run --certify`); a
    /// compound vessel's part tables the same ([`PartsLut::certify`]).
    pub fn build_certified(
        vessel: &Vessel,
        method: Method,
        steps: Steps,
        range: TiltRange,
        outer: bool,
        tolerance: f64,
        certify: Option<u32>,
    ) -> Result<VesselTables, TableError> {
        let start = std::time::Instant::now();
        let outer = outer && vessel.thickness > 0.0;
        if let crate::vessel::Kind::Compound(compound) = &vessel.kind {
            // Per part: the paper's table is of a convex cavity's clamped function, so a compound
            // vessel's tables are the hull table's, one per part on one grid.
            if method != Method::HullLut {
                return Err(TableError::CompoundNeedsHullLut { method: method.name() });
            }
            let spec = HullLutSpec { dtheta: steps.dtheta, dphi: steps.dphi, dh: steps.dh, tolerance: Some(tolerance) };
            let mut lut = PartsLut::build(vessel, spec, range, outer)?;
            let certified = match certify {
                Some(depth) => {
                    let c = lut.certify(vessel, depth)?;
                    Some(Certified { cells: c.cells, certified: c.certified, depth, ms: c.seconds * 1e3 })
                }
                None => None,
            };
            let lut = Arc::new(lut);
            let cavity = Box::new(PartsTable { lut: lut.clone(), compound: compound.clone() });
            let build_ms = start.elapsed().as_secs_f64() * 1e3;
            return Ok(VesselTables { method, cavity, outer: None, range, build_ms, parts: Some(lut), certified });
        }
        let mut certified = None;
        let (cavity, outer): (Box<dyn Table>, Option<Box<dyn Table>>) = match method {
            Method::Exact => return Err(TableError::ExactNeedsNoTable),
            Method::PaperLut => {
                let spec = PaperLutSpec { dtheta: steps.dtheta, dphi: steps.dphi, dh: steps.dh };
                let o =
                    if outer { Some(Box::new(PaperLut::build_outer(vessel, spec)?) as Box<dyn Table>) } else { None };
                (Box::new(PaperLut::build(vessel, spec)?), o)
            }
            Method::HullLut => {
                let spec =
                    HullLutSpec { dtheta: steps.dtheta, dphi: steps.dphi, dh: steps.dh, tolerance: Some(tolerance) };
                let mut tables = vec![HullLut::build(vessel, spec, range)?];
                if outer {
                    tables.push(HullLut::build_outer(vessel, spec, range)?);
                }
                if let Some(depth) = certify {
                    let begun = std::time::Instant::now();
                    let (mut cells, mut good) = (0, 0);
                    for t in &mut tables {
                        let c = t.certify(vessel, depth);
                        (cells, good) = (cells + c.cells, good + c.certified);
                    }
                    let ms = begun.elapsed().as_secs_f64() * 1e3;
                    certified = Some(Certified { cells, certified: good, depth, ms });
                }
                let mut tables = tables.into_iter().map(|t| Box::new(t) as Box<dyn Table>);
                let cavity = tables.next().expect("the cavity's table");
                (cavity, tables.next())
            }
        };
        let range = if method == Method::PaperLut { TiltRange::ALL } else { range };
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(VesselTables { method, cavity, outer, range, build_ms, parts: None, certified })
    }

    /// Bytes held by the tables.
    pub fn bytes(&self) -> usize {
        self.cavity.bytes() + self.outer.as_ref().map_or(0, |t| t.bytes())
    }
}

/// One vessel's functions at one orientation (vessel frame, heights relative to C, cm, cc).
#[derive(Clone, Debug)]
pub struct View<'a> {
    vessel: &'a Vessel,
    up: DVec3,
    tilt: Tilt,
    tables: Option<Arc<VesselTables>>,
    /// The tilt located in the cavity table (and the outer table), when a table answers.
    located: Option<(Located, Option<Located>)>,
    fell_back: bool,
    overflow: usize,
    overflow_height: f64,
    exact: OnceCell<VesselAt<'a>>,
    /// A compound container's body this view answers for (its parts and its top).
    body: Option<(Vec<bool>, f64)>,
    /// A compound vessel's part tables (its bodies' and outer solid's functions where they answer).
    parts: Option<Arc<PartsLut>>,
    /// A compound vessel's parts seen along `up` (exact body functions; set up on first use).
    seen: OnceCell<Vec<HullAt<'a>>>,
}

impl<'a> View<'a> {
    /// `vessel` turned by `q` (vessel → world), answered by `tables` where they cover the tilt.
    pub fn new(vessel: &'a Vessel, q: DQuat, tables: Option<&Arc<VesselTables>>) -> View<'a> {
        Self::along(vessel, q, tilt::UP, tables)
    }

    /// `vessel` turned by `q` with its free surface perpendicular to `normal` (world, unit)
    /// instead of world up: a swinging surface ([`crate::swing`]).
    pub fn along(vessel: &'a Vessel, q: DQuat, normal: DVec3, tables: Option<&Arc<VesselTables>>) -> View<'a> {
        let up = q.inverse() * normal;
        let tilt = Tilt::from_up_in_vessel(up);
        let (overflow, overflow_height) = vessel.overflow_of(up);
        // A compound vessel's tables answer its bodies (through `parts`), not the convex path.
        let compound = vessel.is_compound();
        let covers = tables.is_some_and(|t| t.cavity.covers(tilt));
        let covered = tables.filter(|_| !compound && covers);
        // A stiff cell is answered exactly by design: through this view's own exact functions,
        // whose set-up is then paid once per orientation rather than once per query.
        let answering = covered.filter(|t| !t.cavity.exact_at(tilt));
        let located = answering.map(|t| (t.cavity.locate(tilt), t.outer.as_ref().map(|o| o.locate(tilt))));
        View {
            vessel,
            up,
            tilt,
            tables: answering.cloned(),
            located,
            fell_back: tables.is_some() && !covers,
            overflow,
            overflow_height,
            exact: OnceCell::new(),
            body: None,
            parts: tables.and_then(|t| t.parts.clone()),
            seen: OnceCell::new(),
        }
    }

    /// Compound `vessel` turned by `q`, as the container of one of its bodies: the functions of
    /// the body's parts (`parts[k]`), exactly, up to `top` (the body's lowest saddle out, or the
    /// mouth: its overflow height, where it stops rising as one body).
    /// Heights are along `normal` (world, unit: world up for a level surface). The parts'
    /// functions come from `tables` where they answer.
    pub fn body(
        vessel: &'a Vessel,
        q: DQuat,
        normal: DVec3,
        parts: Vec<bool>,
        top: f64,
        tables: Option<&Arc<VesselTables>>,
    ) -> View<'a> {
        View { body: Some((parts, top)), overflow_height: top, ..View::along(vessel, q, normal, tables) }
    }

    /// The part tables, as the geometry asks for them.
    fn part_table(&self) -> Option<&dyn PartTable> {
        self.parts.as_deref().map(|l| l as &dyn PartTable)
    }

    /// The body's (v(H), A(H)), clamped at its top (body views only).
    fn body_volume_and_area(&self, height: f64) -> Option<(f64, f64)> {
        let (parts, top) = self.body.as_ref()?;
        let vessel: &'a Vessel = self.vessel;
        let c = vessel.compound()?;
        let h = height.min(*top);
        let (v, a) = match self.part_table().and_then(|l| l.at(self.up)) {
            Some(t) => t.below(&|k| parts[k], h),
            None => {
                let seen = self.seen.get_or_init(|| c.parts.iter().map(|p| HullAt::new(p, self.up)).collect());
                seen.iter().zip(parts).filter(|(_, m)| **m).fold((0.0, 0.0), |(v, a), (s, _)| {
                    let (dv, da) = s.below(h);
                    (v + dv, a + da)
                })
            }
        };
        Some((v, if height > *top { 0.0 } else { a }))
    }

    /// The body's h(V) (body views only): its level for `volume`, at most its top.
    fn body_height(&self, volume: f64) -> Option<HeightSolve> {
        let (parts, top) = self.body.as_ref()?;
        let c = self.vessel.compound()?;
        let height = crate::vessel::pockets::level_in(c, self.up, parts, volume, *top, self.part_table());
        Some(HeightSolve { height, evaluations: 0, area: self.body_volume_and_area(height)?.1 })
    }

    /// The exact functions at this orientation (built on first use).
    pub fn exact(&self) -> &VesselAt<'a> {
        self.exact.get_or_init(|| self.vessel.at_up(self.up))
    }

    /// The table answering, if any.
    pub fn table(&self) -> Option<&dyn Table> {
        self.tables.as_ref().map(|t| t.cavity.as_ref())
    }

    /// The cavity table answering here with the tilt located in it.
    fn located(&self) -> Option<(&dyn Table, &Located)> {
        Some((self.tables.as_ref()?.cavity.as_ref(), &self.located.as_ref()?.0))
    }

    /// Whether a table was meant to answer but the tilt is outside its range (exact answers).
    pub fn fell_back(&self) -> bool {
        self.fell_back
    }

    /// The tilt, radians.
    pub fn tilt(&self) -> Tilt {
        self.tilt
    }

    /// World up in the vessel frame (unit).
    pub fn up(&self) -> DVec3 {
        self.up
    }

    /// F_y, cm relative to C.
    pub fn overflow_height(&self) -> f64 {
        self.overflow_height
    }

    /// The overflow point F, vessel frame, cm.
    pub fn overflow_local(&self) -> DVec3 {
        self.vessel.cavity.vertices[self.vessel.mouth[self.overflow] as usize]
    }

    /// Vm, cc (a compound vessel's: filled from its lowest point, [`crate::vessel::compound::Compound::max_volume`]).
    pub fn max_volume(&self) -> f64 {
        if let Some(&(_, top)) = self.body.as_ref() {
            return self.volume(top);
        }
        if let Some(c) = self.vessel.compound() {
            return c.max_volume_by(self.up, self.part_table());
        }
        match self.located() {
            Some((t, at)) => t.max_volume_at(at),
            None => self.exact().max_volume(),
        }
    }

    /// v(H), cc.
    pub fn volume(&self, height: f64) -> f64 {
        if let Some((v, _)) = self.body_volume_and_area(height) {
            return v;
        }
        match self.located() {
            Some((t, at)) => t.volume_at(at, height),
            None => self.exact().volume(height),
        }
    }

    /// A(H) = dv/dH, cm².
    pub fn area(&self, height: f64) -> f64 {
        self.volume_and_area(height).1
    }

    /// (v(H), A(H)).
    pub fn volume_and_area(&self, height: f64) -> (f64, f64) {
        if let Some(va) = self.body_volume_and_area(height) {
            return va;
        }
        match self.located() {
            Some((t, at)) => t.volume_and_area_at(at, height),
            None => self.exact().volume_and_area(height),
        }
    }

    /// (v⁺(H), dv⁺/dH), clamped at F_y. A compound vessel's is its outer solid's below min(H, F_y):
    /// its parts' with thin walls (exact); with walls, the grown parts' less their overlaps'
    /// ([`crate::vessel::compound::Walls`]: exact up to its stated bound).
    pub fn outer_volume_and_area(&self, height: f64) -> (f64, f64) {
        if let Some(c) = self.vessel.compound() {
            let (h, clamped) = (height.min(self.overflow_height), height > self.overflow_height);
            // The part tables' outer solids (with walls, when built) or parts (thin walls).
            let table = self.parts.as_deref().and_then(|l| l.locate(self.tilt)).and_then(|p| match c.walls {
                Some(_) => p.outer(h),
                None => Some(p.below(&|_| true, h)),
            });
            let (v, a) = table.unwrap_or_else(|| c.outer_below(self.up, h));
            return (v, if clamped { 0.0 } else { a });
        }
        match (&self.tables, &self.located) {
            (Some(t), Some((at, _))) if self.vessel.thickness == 0.0 => t.cavity.volume_and_area_at(at, height),
            (Some(t), Some((_, Some(at)))) if let Some(o) = &t.outer => o.volume_and_area_at(at, height),
            _ => self.exact().outer_volume_and_area(height),
        }
    }

    /// h(V), cm.
    pub fn height(&self, volume: f64) -> f64 {
        if let Some(h) = self.body_height(volume) {
            return h.height;
        }
        match self.located() {
            Some((t, at)) => t.height_at(at, volume),
            None => self.exact().height(volume),
        }
    }

    /// h(V) started at `guess` (exact: safeguarded Newton; a table: its own inverse, no v passes).
    pub fn height_near(&self, volume: f64, guess: Option<f64>) -> HeightSolve {
        if let Some(h) = self.body_height(volume) {
            return h;
        }
        match self.located() {
            Some((t, at)) => {
                let height = t.height_at(at, volume);
                HeightSolve { height, evaluations: 0, area: t.volume_and_area_at(at, height).1 }
            }
            None => self.exact().height_near(volume, guess),
        }
    }
}
