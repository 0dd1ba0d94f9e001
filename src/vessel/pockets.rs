//! Bodies of liquid in a compound cavity at one orientation ([`Pockets`]): where liquid poured in
//! comes to rest, where a caught particle lands, and what a turn does to the bodies a vessel
//! holds. The rules are in `src/interaction/README.md` ("Compound vessels").
//!
//! A **body** is a connected piece of the cavity below its own level, in the parts it occupies;
//! its volume is kept exactly (a number, never recomputed from its level), and its level is
//! solved from it. A part belongs to at most one body.

use std::rc::Rc;

use glam::DVec3;

use super::compound::{Compound, Portal};
use super::functions::{HullAt, hull_below};

/// One body of liquid at rest: a connected piece of the cavity below its own level.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Body {
    /// The parts it occupies (indices, ascending).
    pub parts: Vec<usize>,
    /// Its level along the up vector, cm (in the compound's frame).
    pub level: f64,
    /// Its volume, cc.
    pub volume: f64,
}

/// Where liquid poured into an empty compound cavity settles ([`Compound::settle`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Settled {
    /// The bodies, by their lowest point (then by their parts).
    pub bodies: Vec<Body>,
    /// What left through the mouth, cc.
    pub spilled: f64,
}

impl Settled {
    /// The liquid held, cc.
    pub fn held(&self) -> f64 {
        self.bodies.iter().map(|b| b.volume).sum()
    }
}

/// A table of a compound vessel's parts (`tables::PartsLut`): the geometry knows it only
/// through this trait, and evaluates exactly where it gives no answer.
pub trait PartTable: Sync {
    /// The table at orientation `up` (compound frame, unit), if it answers there (inside its tilt
    /// range and not in a cell it hands to exact evaluation).
    fn at(&self, up: DVec3) -> Option<Rc<dyn PartsBelow + '_>>;
}

/// A part table at one orientation.
pub trait PartsBelow: std::fmt::Debug {
    /// (volume, cross-section) below `level` of the parts `mask` marks, summed, cc and cm²:
    /// each part's closed hull, as [`hull_below`] gives it exactly.
    fn below(&self, mask: &dyn Fn(usize) -> bool, level: f64) -> (f64, f64);
}

impl Compound {
    /// Pour `volume` cc into the empty cavity at its lowest point (along `up`) and let it settle
    /// ([`Pockets::pour`]).
    pub fn settle(&self, up: DVec3, volume: f64) -> Settled {
        self.settle_by(up, volume, None)
    }

    /// [`Compound::settle`] with the parts' functions from `lut` where it answers.
    pub fn settle_by(&self, up: DVec3, volume: f64, lut: Option<&dyn PartTable>) -> Settled {
        let mut p = Pockets::empty_by(self, up, lut);
        let spilled = p.pour(p.lowest_part(), volume.max(0.0));
        Settled { bodies: p.into_bodies(), spilled }
    }

    /// The most the cavity holds at this tilt filled from its lowest point, cc.
    pub fn max_volume(&self, up: DVec3) -> f64 {
        self.max_volume_by(up, None)
    }

    /// [`Compound::max_volume`] with the parts' functions from `lut` where it answers.
    pub fn max_volume_by(&self, up: DVec3, lut: Option<&dyn PartTable>) -> f64 {
        self.settle_by(up, f64::MAX, lut).held()
    }
}

/// The liquid in a compound cavity at one orientation: its bodies, with the heights along `up`
/// of each part's lowest point, each portal's lowest point (its saddle) and the mouth's.
#[derive(Clone, Debug)]
pub struct Pockets<'a> {
    c: &'a Compound,
    up: DVec3,
    lows: Vec<f64>,
    saddles: Vec<f64>,
    mouth: f64,
    /// Heights closer than this are one (cm): 1e-9 of the cavity's extent.
    tol: f64,
    /// The bodies; a merged-away body is left with no parts until [`Pockets::into_bodies`].
    bodies: Vec<Body>,
    /// Parts that are walls for the pour under way ([`Pockets::pour_away`]).
    frozen: Vec<bool>,
    /// The parts' functions from a table at this orientation (`None`: exact).
    table: Option<Rc<dyn PartsBelow + 'a>>,
    /// Each part seen along `up`, set up on first use (the exact functions' vertex heights).
    seen: Vec<std::cell::OnceCell<HullAt<'a>>>,
}

fn lowest(pts: &[DVec3], up: DVec3) -> f64 {
    pts.iter().map(|v| up.dot(*v)).fold(f64::INFINITY, f64::min)
}

impl<'a> Pockets<'a> {
    /// An empty cavity seen along `up` (a unit vector in the compound's frame).
    pub fn empty(c: &'a Compound, up: DVec3) -> Pockets<'a> {
        Self::empty_by(c, up, None)
    }

    /// An empty cavity seen along `up`, its parts' functions from `lut` where it answers.
    pub fn empty_by(c: &'a Compound, up: DVec3, lut: Option<&'a dyn PartTable>) -> Pockets<'a> {
        let lows: Vec<f64> = c.parts.iter().map(|h| lowest(&h.vertices, up)).collect();
        let saddles = c.portals.iter().map(|p| lowest(&p.polygon, up)).collect();
        let top = c.extent(up).1;
        let bottom = lows.iter().copied().fold(f64::INFINITY, f64::min);
        let tol = 1e-9 * (top - bottom).abs().max(f64::MIN_POSITIVE);
        let frozen = vec![false; c.parts.len()];
        let table = lut.and_then(|l| l.at(up));
        let seen = vec![std::cell::OnceCell::new(); c.parts.len()];
        let mouth = lowest(&c.mouth, up);
        Pockets { c, up, lows, saddles, mouth, tol, bodies: Vec::new(), frozen, table, seen }
    }

    /// The cavity seen along `up` holding `bodies` (at rest at this orientation, as
    /// [`Pockets::into_bodies`] gave them).
    pub fn with(c: &'a Compound, up: DVec3, bodies: Vec<Body>) -> Pockets<'a> {
        Self::with_by(c, up, bodies, None)
    }

    /// [`Pockets::with`], its parts' functions from `lut` where it answers.
    pub fn with_by(c: &'a Compound, up: DVec3, bodies: Vec<Body>, lut: Option<&'a dyn PartTable>) -> Pockets<'a> {
        Pockets { bodies, ..Pockets::empty_by(c, up, lut) }
    }

    /// The part holding the cavity's lowest point (the first of ties).
    pub fn lowest_part(&self) -> usize {
        (0..self.lows.len()).min_by(|&a, &b| self.lows[a].total_cmp(&self.lows[b])).unwrap_or(0)
    }

    /// Height of the mouth's lowest point (the overflow point F) along `up`, cm.
    pub fn mouth_height(&self) -> f64 {
        self.mouth
    }

    /// The bodies, by their lowest point (then by their parts), merged-away ones dropped.
    pub fn into_bodies(self) -> Vec<Body> {
        let lows = self.lows;
        let mut bodies: Vec<Body> = self.bodies.into_iter().filter(|b| !b.parts.is_empty()).collect();
        let low = |b: &Body| b.parts.iter().map(|&k| lows[k]).fold(f64::INFINITY, f64::min);
        bodies.sort_by(|a, b| low(a).total_cmp(&low(b)).then(a.parts.cmp(&b.parts)));
        bodies
    }

    /// The turning rule: the bodies held before a turn (`old`, at rest seen along `old_up`)
    /// are split into each part's share (the part's own liquid below its body's level there,
    /// the rounding put on the body's largest share so the shares add up to its volume exactly),
    /// and each share is poured again at this orientation at its own part, lowest part first
    /// ([`Pockets::pour`]: it runs downhill from there, joins a body it meets, overflows at
    /// saddles, and what reaches the mouth spills). A cell of a merged body keeps what its rim
    /// holds when a turn lifts the rim above the rest. Returns the bodies and what spilled, cc.
    /// The shares and the pours take the parts' functions from `lut` where it answers.
    pub fn turned(
        c: &'a Compound,
        old: &[Body],
        old_up: DVec3,
        up: DVec3,
        lut: Option<&'a dyn PartTable>,
    ) -> (Pockets<'a>, f64) {
        let mut p = Pockets::empty_by(c, up, lut);
        let before = lut.and_then(|l| l.at(old_up));
        let share = |k: usize, level: f64| match &before {
            Some(t) => t.below(&|q| q == k, level).0,
            None => hull_below(&c.parts[k], old_up, level).0,
        };
        let mut shares: Vec<(usize, f64)> = Vec::new();
        for b in old.iter().filter(|b| b.volume > 0.0 && !b.parts.is_empty()) {
            let first = shares.len();
            shares.extend(b.parts.iter().map(|&k| (k, share(k, b.level))));
            let sum: f64 = shares[first..].iter().map(|s| s.1).sum();
            let largest = (first..shares.len()).max_by(|&x, &y| shares[x].1.total_cmp(&shares[y].1)).unwrap_or(first);
            shares[largest].1 += b.volume - sum;
        }
        let mut order: Vec<usize> = (0..shares.len()).collect();
        order.sort_by(|&x, &y| p.lows[shares[x].0].total_cmp(&p.lows[shares[y].0]).then(x.cmp(&y)));
        let spilled = order.into_iter().map(|i| p.pour(shares[i].0, shares[i].1)).sum();
        (p, spilled)
    }

    /// A particle's worth (`volume` cc) caught at `x` (compound frame: where it crossed the mouth,
    /// or where it was found inside): it falls straight down (along −up) through the part it is
    /// in and the portals it meets, onto the first body whose part it enters or onto a wall,
    /// and runs downhill from there ([`Pockets::pour`]). Returns what spilled, cc.
    pub fn catch(&mut self, x: DVec3, volume: f64) -> f64 {
        let part = self.landing(x);
        self.pour(part, volume)
    }

    /// The part where something dropped at `x` comes down: the part it falls into a body in, or
    /// the part whose wall it lands on.
    pub fn landing(&self, x: DVec3) -> usize {
        let (mut part, mut x) = (self.c.part_at(x), x);
        for _ in 0..=self.c.parts.len() {
            if self.owner(part).is_some() {
                break;
            }
            match self.c.drop_through(part, x, self.up) {
                Some((next, y)) => (part, x) = (next, y),
                None => break,
            }
        }
        part
    }

    /// Pour `volume` cc in at part `part`: it runs down from that part's lowest point through
    /// portals lying there into lower parts, onto the body it meets or into a new body; the body
    /// rises; at a saddle (the lowest point of a portal into a part it has not reached) beyond
    /// which the cavity falls, the overflow runs into that basin at once (recursively) while the
    /// body stays at the saddle; a basin filled to the saddle merges with it; a saddle beyond
    /// which the cavity rises is passed; a body reaching the mouth's lowest point keeps that
    /// level and the rest spills. Returns what spilled, cc.
    pub fn pour(&mut self, part: usize, volume: f64) -> f64 {
        self.pour_below(part, volume, f64::INFINITY).1
    }

    /// Pour `volume` cc in at part `q` away from the body holding part `from`: that body's parts
    /// are walls for this pour (liquid lifted over its saddle by an uphold runs on into the basin
    /// beyond, not back). Returns what spilled, cc.
    pub fn pour_away(&mut self, q: usize, volume: f64, from: usize) -> f64 {
        let Some(b) = self.owner(from) else { return self.pour(q, volume) };
        for &k in &self.bodies[b].parts {
            self.frozen[k] = true;
        }
        let spilled = self.pour(q, volume);
        self.frozen.iter_mut().for_each(|f| *f = false);
        spilled
    }

    /// The body owning part `q`, if any.
    fn owner(&self, q: usize) -> Option<usize> {
        holding(&self.bodies, q)
    }

    /// Where liquid let in at part `q` comes to rest first: `q` if a body owns it, else on
    /// through a portal at `q`'s lowest point into a lower part, and so on.
    fn drain(&self, mut q: usize) -> usize {
        for _ in 0..=self.c.parts.len() {
            if self.owner(q).is_some() {
                return q;
            }
            let next = self.c.portals.iter().enumerate().find_map(|(k, p)| {
                let other = other_side(p, q)?;
                (!self.frozen[other]
                    && self.saddles[k] <= self.lows[q] + self.tol
                    && self.lows[other] < self.lows[q] - self.tol)
                    .then_some(other)
            });
            match next {
                Some(o) => q = o,
                None => return q,
            }
        }
        q
    }

    /// Pour into the basin part `q` drains to, rising at most to `ceiling`: (what is left over at
    /// the ceiling, what spilled through the mouth).
    fn pour_below(&mut self, q: usize, volume: f64, ceiling: f64) -> (f64, f64) {
        if !(volume > 0.0) {
            return (0.0, 0.0);
        }
        let q = self.drain(q);
        let b = match self.owner(q) {
            Some(b) => b,
            None => {
                self.bodies.push(Body { parts: vec![q], level: self.lows[q], volume: 0.0 });
                self.bodies.len() - 1
            }
        };
        self.bodies[b].volume += volume;
        self.rise(b, ceiling)
    }

    /// Body `b` (its volume just grown) rises to its level, overflowing as [`Pockets::pour`] says.
    fn rise(&mut self, b: usize, ceiling: f64) -> (f64, f64) {
        let n = self.c.parts.len();
        loop {
            let mut comp = vec![false; n];
            for &k in &self.bodies[b].parts {
                comp[k] = true;
            }
            let h = self.bodies[b].level;
            // The next event: the lowest saddle out of the body, the ceiling, or the mouth.
            let exit = (0..self.c.portals.len())
                .filter(|&k| {
                    let [x, y] = self.c.portals[k].parts;
                    comp[x] != comp[y] && !self.frozen[x] && !self.frozen[y] && self.saddles[k] >= h - self.tol
                })
                .min_by(|&x, &y| self.saddles[x].total_cmp(&self.saddles[y]).then(x.cmp(&y)));
            let saddle = exit.map_or(f64::INFINITY, |k| self.saddles[k].max(h));
            let mouth = if comp[self.c.mouth_part] { self.mouth } else { f64::INFINITY };
            let top = saddle.min(ceiling).min(mouth);
            let v = self.bodies[b].volume;
            let cap = if top.is_finite() { self.volume(&comp, top) } else { f64::INFINITY };
            if v <= cap {
                // Exactly full to the top (a saddle, the mouth): the top, not a solve near it.
                self.bodies[b].level = if v == cap { top } else { self.level_of(&comp, v, h.min(top), top) };
                return (0.0, 0.0);
            }
            let excess = v - cap;
            self.bodies[b].level = top;
            self.bodies[b].volume = cap;
            if top == mouth {
                return (0.0, excess);
            }
            if top == ceiling {
                return (excess, 0.0);
            }
            let k = exit.expect("a finite top that is neither the mouth nor the ceiling is a saddle");
            let [x, y] = self.c.portals[k].parts;
            let q = if comp[x] { y } else { x };
            let (left, spilled) = match self.owner(q) {
                // Beyond the saddle a body stands at it already: they are one.
                Some(o) if self.bodies[o].level >= saddle - self.tol => (excess, 0.0),
                // Beyond it the cavity rises: the body passes the saddle.
                None if self.lows[q] >= saddle - self.tol => {
                    let parts = &mut self.bodies[b].parts;
                    parts.push(q);
                    parts.sort_unstable();
                    self.bodies[b].volume += excess;
                    continue;
                }
                // Beyond it the cavity falls: the overflow runs into that basin.
                _ => self.pour_below(q, excess, saddle),
            };
            if spilled > 0.0 {
                return (0.0, spilled);
            }
            if !(left > 0.0) {
                return (0.0, 0.0);
            }
            // The basin beyond is full to the saddle: it merges with the body, which rises on.
            let o = self.owner(q).expect("a basin full to its saddle holds a body");
            let merged = std::mem::take(&mut self.bodies[o].parts);
            let (ov, body) = (self.bodies[o].volume, &mut self.bodies[b]);
            body.parts.extend(merged);
            body.parts.sort_unstable();
            body.volume += ov + left;
            self.bodies[o].volume = 0.0;
        }
    }

    /// Exact volume below `level` of the parts marked in `comp`, cc.
    fn volume(&self, comp: &[bool], level: f64) -> f64 {
        self.volume_and_area(comp, level).0
    }

    fn volume_and_area(&self, comp: &[bool], level: f64) -> (f64, f64) {
        if let Some(t) = &self.table {
            return t.below(&|k| comp[k] && level > self.lows[k], level);
        }
        let mut out = (0.0, 0.0);
        for (k, h) in self.c.parts.iter().enumerate() {
            if comp[k] && level > self.lows[k] {
                let (v, a) = self.seen[k].get_or_init(|| HullAt::new(h, self.up)).below(level);
                out = (out.0 + v, out.1 + a);
            }
        }
        out
    }

    /// The level in `[lo, hi]` at which the parts in `comp` hold `volume`: Newton steps on the
    /// exact volume with its slope (the surface area), kept inside a shrinking bracket (a
    /// bisection where a step would leave it).
    fn level_of(&self, comp: &[bool], volume: f64, lo: f64, hi: f64) -> f64 {
        let hi = if hi.is_finite() {
            hi
        } else {
            let top =
                |h: &crate::vessel::Hull| h.vertices.iter().map(|v| self.up.dot(*v)).fold(f64::NEG_INFINITY, f64::max);
            self.c.parts.iter().enumerate().filter(|(k, _)| comp[*k]).map(|(_, h)| top(h)).fold(lo, f64::max)
        };
        if !(volume > 0.0) {
            return lo;
        }
        let (mut a, mut b) = (lo, hi);
        let mut x = 0.5 * (a + b);
        for _ in 0..100 {
            let (v, area) = self.volume_and_area(comp, x);
            let err = v - volume;
            if err.abs() <= 1e-13 * volume {
                return x;
            }
            if err < 0.0 {
                a = x
            } else {
                b = x
            }
            if !(b - a > self.tol * 1e-4) {
                break;
            }
            let step = if area > 0.0 { x - err / area } else { f64::NAN };
            x = if step > a && step < b { step } else { 0.5 * (a + b) };
        }
        x
    }

    /// Body `b` once its surface has fallen to `surface` (with what is dipped in it, which stands
    /// in part `kept`): where the surface fell below a saddle inside the body that joined pockets
    /// only through it, the pockets cut off from `kept`'s stay full to that saddle (their parts'
    /// volume there, nothing dipped in them) as bodies of their own, and body `b` keeps the rest of
    /// its volume in the pocket holding `kept`, its parts that fell dry dropped. Highest saddle
    /// first, so a pocket cut off lower down keeps its lower saddle. Returns whether it split
    /// (not when `kept` is dry or not in `b`, or when the pockets cut off would hold more than `b`).
    pub fn separate(&mut self, b: usize, surface: f64, kept: usize) -> bool {
        let mut parts = self.bodies[b].parts.clone();
        let mut cut: Vec<Body> = Vec::new();
        let mut floor = f64::INFINITY;
        'down: loop {
            if !parts.contains(&kept) {
                return false;
            }
            let inside = |q: usize| parts.contains(&q);
            let mut inner: Vec<usize> = (0..self.c.portals.len())
                .filter(|&k| {
                    let [x, y] = self.c.portals[k].parts;
                    inside(x) && inside(y) && self.saddles[k] > surface + self.tol
                })
                .collect();
            inner.sort_by(|&x, &y| self.saddles[y].total_cmp(&self.saddles[x]).then(x.cmp(&y)));
            for k in inner {
                let s = self.saddles[k];
                let pockets = self.pockets_below(&parts, s);
                if pockets.len() < 2 {
                    continue;
                }
                let Some(home) = pockets.iter().position(|q| q.contains(&kept)) else { return false };
                for (i, q) in pockets.iter().enumerate() {
                    if i != home {
                        let mask = self.c.mask(q);
                        cut.push(Body { parts: q.clone(), level: s, volume: self.volume(&mask, s) });
                    }
                }
                parts = pockets[home].clone();
                floor = s;
                continue 'down;
            }
            break;
        }
        let rest = self.bodies[b].volume - cut.iter().map(|q| q.volume).sum::<f64>();
        if cut.is_empty() || !(rest >= 0.0) {
            return false;
        }
        let mask = self.c.mask(&parts);
        let lo = parts.iter().map(|&k| self.lows[k]).fold(f64::INFINITY, f64::min);
        let full = self.volume(&mask, floor);
        let level = if rest >= full { floor } else { self.level_of(&mask, rest, lo, floor) };
        self.bodies[b] = Body { parts, level, volume: rest };
        self.bodies.extend(cut);
        true
    }

    /// The pockets of `parts` below height `s`: its parts wet there (lowest point below `s`),
    /// joined through the portals between them whose saddles are below `s` (each pocket's parts
    /// ascending, pockets by their first part).
    fn pockets_below(&self, parts: &[usize], s: f64) -> Vec<Vec<usize>> {
        let wet: Vec<usize> = parts.iter().copied().filter(|&k| self.lows[k] < s - self.tol).collect();
        let mut pocket: Vec<usize> = (0..wet.len()).collect();
        let find = |pocket: &mut Vec<usize>, mut i: usize| {
            while pocket[i] != i {
                pocket[i] = pocket[pocket[i]];
                i = pocket[i];
            }
            i
        };
        for (k, portal) in self.c.portals.iter().enumerate() {
            let [x, y] = portal.parts;
            if let (Some(i), Some(j)) = (wet.iter().position(|&q| q == x), wet.iter().position(|&q| q == y))
                && self.saddles[k] < s - self.tol
            {
                let (a, b) = (find(&mut pocket, i), find(&mut pocket, j));
                pocket[a.max(b)] = a.min(b);
            }
        }
        let mut out: Vec<Vec<usize>> = Vec::new();
        let mut root_of: Vec<(usize, usize)> = Vec::new();
        for (i, &k) in wet.iter().enumerate() {
            let r = find(&mut pocket, i);
            match root_of.iter().find(|(root, _)| *root == r) {
                Some(&(_, o)) => out[o].push(k),
                None => {
                    root_of.push((r, out.len()));
                    out.push(vec![k]);
                }
            }
        }
        out
    }

    /// Where body `b` stops rising as one body: its lowest saddle out (and the part beyond), or
    /// the mouth's lowest point if it holds the mouth's part and that is lower (no part).
    pub fn top_of(&self, b: &Body) -> (f64, Option<usize>) {
        let inside = |k: usize| b.parts.contains(&k);
        let saddle = (0..self.c.portals.len())
            .filter(|&k| inside(self.c.portals[k].parts[0]) != inside(self.c.portals[k].parts[1]))
            .min_by(|&x, &y| self.saddles[x].total_cmp(&self.saddles[y]).then(x.cmp(&y)))
            .map(|k| {
                let [x, y] = self.c.portals[k].parts;
                (self.saddles[k].max(b.level), Some(if inside(x) { y } else { x }))
            });
        let mouth = inside(self.c.mouth_part).then_some((self.mouth, None));
        match (saddle, mouth) {
            (Some(s), Some(m)) if m.0 <= s.0 => m,
            (Some(s), _) => s,
            (None, Some(m)) => m,
            (None, None) => (f64::INFINITY, None),
        }
    }

    /// The body (index into [`Pockets::bodies`]'s order) whose part holds `x`, if any.
    pub fn body_at(&self, x: DVec3) -> Option<usize> {
        let part = self.c.part_at(x);
        self.bodies().position(|b| b.parts.contains(&part))
    }

    /// The bodies as they stand (merged-away ones have no parts).
    pub fn bodies(&self) -> impl Iterator<Item = &Body> {
        self.bodies.iter().filter(|b| !b.parts.is_empty())
    }
}

/// The body (index into `bodies`) that holds part `part`, if any.
pub fn holding(bodies: &[Body], part: usize) -> Option<usize> {
    bodies.iter().position(|b| b.parts.contains(&part))
}

/// (volume, surface area) below `level` of the parts of `c` marked in `parts`, seen along `up`:
/// the functions of a body as a container; from `lut` where it answers, else exact.
pub fn volume_and_area(c: &Compound, up: DVec3, parts: &[bool], level: f64, lut: Option<&dyn PartTable>) -> (f64, f64) {
    if let Some(t) = lut.and_then(|l| l.at(up)) {
        return t.below(&|k| parts[k], level);
    }
    c.parts.iter().zip(parts).filter(|(_, in_body)| **in_body).fold((0.0, 0.0), |(v, a), (h, _)| {
        let (dv, da) = hull_below(h, up, level);
        (v + dv, a + da)
    })
}

/// (volume, surface area) of the liquid filling `c` from its lowest point up to `level` (along
/// `up`): [`volume_and_area`] of the parts [`Compound::reached`] below it.
pub fn fill_below(c: &Compound, up: DVec3, level: f64, lut: Option<&dyn PartTable>) -> (f64, f64) {
    volume_and_area(c, up, &c.reached(up, level), level, lut)
}

/// The level at which the parts of `c` marked in `parts` hold `volume`, at most `top` (and at
/// least their lowest point); the parts' functions from `lut` where it answers.
pub fn level_in(c: &Compound, up: DVec3, parts: &[bool], volume: f64, top: f64, lut: Option<&dyn PartTable>) -> f64 {
    let p = Pockets::empty_by(c, up, lut);
    let lo = (0..parts.len()).filter(|&k| parts[k]).map(|k| p.lows[k]).fold(f64::INFINITY, f64::min);
    if !(volume > 0.0) || !lo.is_finite() {
        return lo.min(top);
    }
    if volume >= p.volume(parts, top) {
        return top;
    }
    p.level_of(parts, volume, lo, top)
}

/// The part across portal `p` from part `q` (`None` if `p` does not touch `q`).
fn other_side(p: &Portal, q: usize) -> Option<usize> {
    match p.parts {
        [a, b] if a == q => Some(b),
        [a, b] if b == q => Some(a),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64 as Rng;
    use crate::vessel::compound::tests::cuboid;

    /// A tray: 3 × 2 cells 9 × 5 × 9 under a head space 30 × 10 × 20 open at the top.
    fn tray() -> Compound {
        let mut parts = vec![cuboid([0.0, 5.0, 0.0], [30.0, 15.0, 20.0])];
        for i in 0..3 {
            for j in 0..2 {
                let (x, z) = (10.0 * i as f64 + 0.5, 10.0 * j as f64 + 0.5);
                parts.push(cuboid([x, 0.0, z], [x + 9.0, 5.0, z + 9.0]));
            }
        }
        Compound::build(&parts, 0, &[2, 3, 7, 6]).unwrap()
    }

    /// Two boxes joined by a pipe high up (y 8..10), open at the first's top.
    fn high_pipe() -> Compound {
        let parts = vec![
            cuboid([0.0, 0.0, 0.0], [10.0, 10.0, 10.0]),
            cuboid([10.0, 8.0, 4.0], [20.0, 10.0, 6.0]),
            cuboid([20.0, 0.0, 0.0], [30.0, 10.0, 10.0]),
        ];
        Compound::build(&parts, 0, &[2, 3, 7, 6]).unwrap()
    }

    #[test]
    fn a_drop_lands_in_the_cell_below_it_or_on_the_body_it_falls_onto() {
        let c = tray();
        let mut p = Pockets::empty(&c, DVec3::Y);
        // Over cell (1, 1) (part 4: x 10.5..19.5, z 10.5..19.5), from the mouth.
        assert_eq!(p.landing(DVec3::new(15.0, 15.0, 15.0)), 4);
        // Over the wall between cells: it lands on the head space's floor.
        assert_eq!(p.landing(DVec3::new(10.2, 15.0, 15.0)), 0);
        p.catch(DVec3::new(15.0, 15.0, 15.0), 100.0);
        let b: Vec<Body> = p.clone().into_bodies();
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].parts, vec![4]);
        assert!((b[0].level - 100.0 / 81.0).abs() < 1e-12, "{b:?}");
        // Filled past the head space's floor, a drop over another cell falls onto that body.
        p.catch(DVec3::new(15.0, 15.0, 15.0), 6.0 * 405.0 - 100.0 + 600.0);
        assert_eq!(p.landing(DVec3::new(5.0, 15.0, 5.0)), 0, "{:?}", p.bodies().collect::<Vec<_>>());
    }

    #[test]
    fn liquid_at_a_saddle_stays_until_a_drop_more_runs_over_it() {
        let c = high_pipe();
        // Exactly to the saddle (y = 8): 800 cc in the first box, nothing beyond.
        let s = c.settle(DVec3::Y, 800.0);
        assert_eq!(s.bodies.len(), 1, "{s:?}");
        assert!((s.bodies[0].level - 8.0).abs() < 1e-12 && s.bodies[0].parts == vec![0], "{s:?}");
        let mut p = Pockets::with(&c, DVec3::Y, s.bodies);
        p.catch(DVec3::new(5.0, 10.0, 5.0), 1.0);
        let b = p.into_bodies();
        assert_eq!(b.len(), 2, "{b:?}");
        let far = b.iter().find(|b| b.parts == vec![2]).expect("a body in the far box");
        assert!((far.volume - 1.0).abs() < 1e-12 && (far.level - 0.01).abs() < 1e-12, "{far:?}");
    }

    #[test]
    fn a_surface_falling_below_saddles_leaves_each_pocket_full_to_the_saddle_that_cut_it_off() {
        // Boxes A, B, C (10 × 10 × 10) in a row; a pipe from A to B at y 4..5, one from B to C at
        // y 7..8 (2 cm wide, 10 long: 20 cc each); the mouth is A's top.
        let parts = vec![
            cuboid([0.0, 0.0, 0.0], [10.0, 10.0, 10.0]),
            cuboid([10.0, 4.0, 4.0], [20.0, 5.0, 6.0]),
            cuboid([20.0, 0.0, 0.0], [30.0, 10.0, 10.0]),
            cuboid([30.0, 7.0, 4.0], [40.0, 8.0, 6.0]),
            cuboid([40.0, 0.0, 0.0], [50.0, 10.0, 10.0]),
        ];
        let c = Compound::build(&parts, 0, &[2, 3, 7, 6]).unwrap();
        let one = |volume: f64| vec![Body { parts: vec![0, 1, 2, 3, 4], level: 9.0, volume }];
        // Drawn down to 1300 cc from A with the surface at y = 2: C was cut off at y = 7 (700 cc),
        // B at y = 4 (400 cc), and A keeps 200 cc, at y = 2; the dry pipes belong to none.
        let mut p = Pockets::with(&c, DVec3::Y, one(1300.0));
        assert!(p.separate(0, 2.0, 0));
        let b = p.into_bodies();
        let find = |k: usize| b.iter().find(|x| x.parts == vec![k]).unwrap_or_else(|| panic!("{b:?}"));
        for (k, level, volume) in [(0, 2.0, 200.0), (2, 4.0, 400.0), (4, 7.0, 700.0)] {
            let x = find(k);
            assert!((x.level - level).abs() < 1e-9 && (x.volume - volume).abs() < 1e-9, "{b:?}");
        }
        assert_eq!(b.len(), 3, "{b:?}");
        // Drawn down from B instead: A and C are cut off at their saddles.
        let mut p = Pockets::with(&c, DVec3::Y, one(1300.0));
        assert!(p.separate(0, 2.0, 2));
        let b = p.into_bodies();
        let find = |k: usize| b.iter().find(|x| x.parts == vec![k]).unwrap_or_else(|| panic!("{b:?}"));
        assert!((find(0).volume - 400.0).abs() < 1e-9 && (find(4).volume - 700.0).abs() < 1e-9, "{b:?}");
        assert!((find(2).volume - 200.0).abs() < 1e-9 && (find(2).level - 2.0).abs() < 1e-9, "{b:?}");
        // The surface still above every saddle, or pockets that would hold more than the body: no split.
        assert!(!Pockets::with(&c, DVec3::Y, one(2000.0)).separate(0, 8.5, 0));
        assert!(!Pockets::with(&c, DVec3::Y, one(1000.0)).separate(0, 2.0, 0));
    }

    /// The invariants after any pour or turn: volume exact, parts owned once, no body above a
    /// saddle out of it, none above the mouth.
    fn check(c: &Compound, p: &Pockets, poured: f64, spilled: f64) {
        let bodies: Vec<&Body> = p.bodies().collect();
        let held: f64 = bodies.iter().map(|b| b.volume).sum();
        assert!(
            (held + spilled - poured).abs() <= 1e-9 * poured.max(1.0),
            "held {held} + spilled {spilled} ≠ {poured}"
        );
        let mut owned = vec![false; c.parts.len()];
        for b in &bodies {
            for &k in &b.parts {
                assert!(!owned[k], "part {k} in two bodies: {bodies:?}");
                owned[k] = true;
            }
            let tol = 1e-9 * 30.0;
            for (k, portal) in c.portals.iter().enumerate() {
                let [x, y] = portal.parts;
                if b.parts.contains(&x) != b.parts.contains(&y) {
                    assert!(b.level <= p.saddles[k] + tol, "{b:?} above saddle {k} at {}", p.saddles[k]);
                }
            }
            if b.parts.contains(&c.mouth_part) {
                assert!(b.level <= p.mouth + tol, "{b:?} above the mouth {}", p.mouth);
            }
            let v = p.volume(&c.mask(&b.parts), b.level);
            assert!((v - b.volume).abs() <= 1e-9 * b.volume.max(1.0), "level {} holds {v}, not {}", b.level, b.volume);
        }
    }

    #[test]
    fn random_pours_turns_and_drains_keep_the_volume_exact_and_no_body_above_a_saddle() {
        let (profile, segments) = ([[3.0, 0.0], [4.0, 2.0], [4.0, 12.0], [1.5, 15.0], [1.2, 19.0]], 16);
        let (parts, mouth) = super::super::compound::lathe(&profile, segments).unwrap();
        let bottle = Compound::build(&parts, parts.len() - 1, &mouth).unwrap();
        let mut rng = Rng::new(13);
        let mut splits = 0;
        for c in [tray(), high_pipe(), bottle] {
            let mut up = DVec3::Y;
            let mut bodies: Vec<Body> = Vec::new();
            let (mut poured, mut spilled) = (0.0, 0.0);
            for _ in 0..300 {
                let what = rng.unit();
                if what < 0.25 && !bodies.is_empty() {
                    // Part of a body drawn out from one of its parts, its surface falling with it.
                    let b = ((rng.unit() * bodies.len() as f64) as usize).min(bodies.len() - 1);
                    let n = bodies[b].parts.len();
                    let kept = bodies[b].parts[((rng.unit() * n as f64) as usize).min(n - 1)];
                    let keep = rng.unit() * bodies[b].volume;
                    poured -= bodies[b].volume - keep;
                    let top = bodies[b].level;
                    bodies[b].level = level_in(&c, up, &c.mask(&bodies[b].parts), keep, top, None);
                    bodies[b].volume = keep;
                    let surface = bodies[b].level;
                    let mut p = Pockets::with(&c, up, std::mem::take(&mut bodies));
                    splits += p.separate(b, surface, kept) as usize;
                    check(&c, &p, poured, spilled);
                    bodies = p.into_bodies();
                } else if what < 0.6 {
                    // A turn of up to 10° about a random axis.
                    let axis = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                    let q = glam::DQuat::from_axis_angle(axis.normalize(), rng.range(0.0, 10f64.to_radians()));
                    let next = (q * up).normalize();
                    let (p, out) = Pockets::turned(&c, &bodies, up, next, None);
                    spilled += out;
                    check(&c, &p, poured, spilled);
                    (up, bodies) = (next, p.into_bodies());
                } else {
                    let mut p = Pockets::with(&c, up, std::mem::take(&mut bodies));
                    let v = rng.range(0.0, 0.2 * c.volume);
                    let x = c.parts[c.mouth_part].centroid();
                    poured += v;
                    spilled += p.catch(x, v);
                    check(&c, &p, poured, spilled);
                    bodies = p.into_bodies();
                }
            }
        }
        assert!(splits >= 5, "drains split bodies {splits} times");
    }
}
