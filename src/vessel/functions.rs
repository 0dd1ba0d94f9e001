//! The exact vessel functions of the paper (Eq. 1–4) at one tilt: v, A, h, F, Vm and v⁺.
//!
//! Everything is in the vessel frame (origin C, cm) with heights measured along the world up
//! vector `n` seen in that frame. See `README.md` in this folder for the derivations.

use std::cell::OnceCell;

use glam::DVec3;

use super::Vessel;
use super::hull::Hull;
use crate::tilt::Tilt;

/// Heights `n·x` of a hull's vertices for one up vector `n`, with their extremes.
#[derive(Clone, Debug)]
struct Heights {
    of: Vec<f64>,
    min: f64,
    max: f64,
    lowest: usize,
    /// Per cluster of the hull, the lowest and highest height of its vertices (empty when the
    /// hull is one cluster: then they are `min` and `max`).
    clusters: Vec<(f64, f64)>,
}

impl Heights {
    fn new(hull: &Hull, up: DVec3) -> Self {
        let of: Vec<f64> = hull.vertices.iter().map(|v| up.dot(*v)).collect();
        let (mut lowest, mut min, mut max) = (0, f64::INFINITY, f64::NEG_INFINITY);
        for (i, &h) in of.iter().enumerate() {
            if h < min {
                min = h;
                lowest = i;
            }
            max = max.max(h);
        }
        let clusters = if hull.clusters.len() == 1 {
            Vec::new()
        } else {
            hull.clusters
                .iter()
                .map(|c| {
                    c.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                        let h = of[i as usize];
                        (lo.min(h), hi.max(h))
                    })
                })
                .collect()
        };
        Heights { of, min, max, lowest, clusters }
    }
}

/// Volume (cc) and cross-section area (cm²) of any closed convex `hull` below the plane
/// `up·x = level` (the clipping behind every exact function; a compound vessel's parts use it).
pub fn hull_below(hull: &Hull, up: DVec3, level: f64) -> (f64, f64) {
    below(hull, &Heights::new(hull, up), up, level)
}

/// A closed convex hull seen along one up vector, its vertices' heights found once for many
/// levels ([`HullAt::below`] is [`hull_below`] without that set-up, bit for bit).
#[derive(Clone, Debug)]
pub struct HullAt<'h> {
    hull: &'h Hull,
    up: DVec3,
    heights: Heights,
}

impl<'h> HullAt<'h> {
    /// `hull` seen along `up` (unit).
    pub fn new(hull: &'h Hull, up: DVec3) -> HullAt<'h> {
        HullAt { hull, up, heights: Heights::new(hull, up) }
    }

    /// (volume, cross-section) below `level`, cc and cm², as [`hull_below`].
    pub fn below(&self, level: f64) -> (f64, f64) {
        below(self.hull, &self.heights, self.up, level)
    }

    /// The lowest and highest heights of its vertices, cm.
    pub fn extent(&self) -> (f64, f64) {
        (self.heights.min, self.heights.max)
    }

    /// (volume, cross-section) below each of `levels` (ascending): [`HullAt::below_many`] when
    /// the hull has at most [`PER_LEVEL`] triangles a level (a cup's 188 over a column's 100
    /// nodes: its walls cross every level, and clipping them level by level was most of a part
    /// table's build), else [`HullAt::below`] at each (a fine mesh's clusters skip most of it at
    /// every level: an 8 190-triangle bowl built 2.5× slower in one pass).
    pub fn below_column(&self, levels: &[f64]) -> Vec<(f64, f64)> {
        if self.hull.triangles.len() <= PER_LEVEL * levels.len() {
            self.below_many(levels)
        } else {
            levels.iter().map(|&l| self.below(l)).collect()
        }
    }

    /// (volume, cross-section) below each of `levels` (ascending), as [`HullAt::below`] gives
    /// them to rounding, in one pass over the triangles rather than one a level: a table's column
    /// of nodes. Below a level each triangle counts a share f of its tetrahedron and area vector
    /// that is 0, then a quadratic in the level between its corners' heights, then 1 (README.md
    /// here). A share spanning [`SPAN`] levels or more goes in as its quadratic, expanded about
    /// the level where it starts and taken out, expanded about the level where it ends; the sum of
    /// those in force is carried from level to level as a quadratic about the current one (a
    /// Taylor shift), so no term is larger than the share it stands for. A shorter one (a
    /// sliver's quadratic, with large coefficients) is added level by level.
    pub fn below_many(&self, levels: &[f64]) -> Vec<(f64, f64)> {
        let (hull, hs, up) = (self.hull, &self.heights, self.up);
        let n = levels.len();
        debug_assert!(levels.windows(2).all(|w| w[0] <= w[1]), "levels ascending");
        // Per level, what starts or ends there: for Σ f·α and Σ f·q (α = (x − lowest)·N, q = up·N)
        // the value, slope and curvature about that level; and what is added there alone.
        let mut change = vec![[[0.0f64; 3]; 2]; n + 1];
        let mut direct = vec![[0.0f64; 2]; n];
        // The first level at or above h: guessed from the mean spacing (exact for a table's
        // evenly spaced nodes), then walked to it.
        let (l0, inv) = match levels {
            [a, .., b] if b > a => (*a, (n - 1) as f64 / (b - a)),
            _ => (levels.first().copied().unwrap_or(0.0), 0.0),
        };
        let first_at = |h: f64| {
            let mut k = ((h - l0) * inv).ceil().clamp(0.0, n as f64) as usize;
            while k > 0 && levels[k - 1] >= h {
                k -= 1;
            }
            while k < n && levels[k] < h {
                k += 1;
            }
            k
        };
        let lowest = hull.vertices[hs.lowest];
        for (t, nv) in hull.triangles.iter().zip(&hull.areas) {
            let [i, j, k] = t.map(|i| i as usize);
            let (mut h0, mut h1, mut h2) = (hs.of[i], hs.of[j], hs.of[k]);
            if h0 > h1 {
                std::mem::swap(&mut h0, &mut h1);
            }
            if h1 > h2 {
                std::mem::swap(&mut h1, &mut h2);
            }
            if h0 > h1 {
                std::mem::swap(&mut h0, &mut h1);
            }
            let w = [(hull.vertices[i] - lowest).dot(*nv), up.dot(*nv)];
            let (k0, k2) = (first_at(h0), first_at(h2));
            if k0 == k2 {
                // No level between its corners: all of it from there on.
                change[k2][0][0] += w[0];
                change[k2][1][0] += w[1];
                continue;
            }
            let k1 = first_at(h1);
            // One corner below on [h0, h1): f = s(H − h0)² with s = 1 / ((h1 − h0)(h2 − h0));
            // two on [h1, h2): f = 1 − s(h2 − H)², s = 1 / ((h2 − h0)(h2 − h1)); from h2: 1.
            // A piece `s(H − c)²` (or its negative) about level `at`: value, slope, curvature.
            let taylor = |s: f64, c: f64, at: f64| [s * (at - c) * (at - c), 2.0 * s * (at - c), s];
            let mut piece = |from: usize, to: usize, s: f64, c: f64| {
                if to - from >= SPAN {
                    let (a, b) = (taylor(s, c, levels[from]), (to < n).then(|| taylor(s, c, levels[to])));
                    for (m, wm) in w.iter().enumerate() {
                        for p in 0..3 {
                            change[from][m][p] += a[p] * wm;
                            if let Some(b) = b {
                                change[to][m][p] -= b[p] * wm;
                            }
                        }
                    }
                } else {
                    for (l, d) in levels[from..to].iter().zip(&mut direct[from..to]) {
                        let f = s * (l - c) * (l - c);
                        d[0] += f * w[0];
                        d[1] += f * w[1];
                    }
                }
            };
            if k1 > k0 {
                piece(k0, k1, 1.0 / ((h1 - h0) * (h2 - h0)), h0);
            }
            if k2 > k1 {
                piece(k1, k2, -1.0 / ((h2 - h0) * (h2 - h1)), h2);
            }
            // The constant 1 from h1 on (the last piece, and every level from h2 on).
            let from = if k2 > k1 { k1 } else { k2 };
            change[from][0][0] += w[0];
            change[from][1][0] += w[1];
        }
        // The shares in force, as a quadratic about the current level.
        let mut sum = [[0.0f64; 3]; 2];
        let mut at = levels.first().copied().unwrap_or(0.0);
        (0..n)
            .map(|m| {
                let level = levels[m];
                let d = level - at;
                for c in &mut sum {
                    c[0] += d * (c[1] + d * c[2]);
                    c[1] += 2.0 * d * c[2];
                }
                at = level;
                for (c, ch) in sum.iter_mut().zip(&change[m]) {
                    for p in 0..3 {
                        c[p] += ch[p];
                    }
                }
                if level <= hs.min {
                    return (0.0, 0.0);
                }
                if level >= hs.max {
                    return (hull.volume, 0.0);
                }
                let (sa, sq) = (sum[0][0] + direct[m][0], sum[1][0] + direct[m][1]);
                ((sa - (level - hs.min) * sq) / 6.0, (-sq / 2.0).max(0.0))
            })
            .collect()
    }
}

/// Triangles a level at most for [`HullAt::below_column`] to take them in one pass.
pub const PER_LEVEL: usize = 4;

/// Levels a triangle's share of [`HullAt::below_many`] spans at least to go in as its
/// quadratic (fewer: level by level).
pub const SPAN: usize = 4;

/// Volume (cc) and cross-section area (cm²) of `hull` below the plane `n·x = level`.
///
/// Each triangle is clipped to `n·x ≤ level` and its signed tetrahedron summed from an apex on
/// the plane, so the cap adds nothing. A clipped triangle's tetrahedron and vector area are the
/// whole triangle's times `t_b·t_c` (one corner below) or `1 − t_b·t_c` (two below), t being where
/// the cut falls on the two edges from the odd corner. The area is `−n·S`, with S the vector area
/// of the clipped triangles (the clipped solid is closed). See README.md here.
fn below(hull: &Hull, hs: &Heights, up: DVec3, level: f64) -> (f64, f64) {
    if level <= hs.min {
        return (0.0, 0.0);
    }
    if level >= hs.max {
        return (hull.volume, 0.0);
    }
    let apex = hull.vertices[hs.lowest] + (level - hs.min) * up;
    let (mut six, mut s_up) = (0.0, 0.0);
    let (x, of) = (&hull.vertices, &hs.of);
    let one = [(hs.min, hs.max)];
    let ranges: &[(f64, f64)] = if hs.clusters.is_empty() { &one } else { &hs.clusters };
    for (cl, &(lo, hi)) in hull.clusters.iter().zip(ranges) {
        if lo > level {
            continue; // the whole run is above the plane
        }
        if hi <= level {
            // The whole run is below: Σ (xₜ − apex)·Nₜ = moment − apex·area.
            six += cl.moment - apex.dot(cl.area);
            s_up += up.dot(cl.area);
            continue;
        }
        let range = cl.range.clone();
        for (t, n) in hull.triangles[range.clone()].iter().zip(&hull.areas[range]) {
            let [i, j, k] = t.map(|i| i as usize);
            let d = [of[i] - level, of[j] - level, of[k] - level];
            let mask = (d[0] <= 0.0) as usize | ((d[1] <= 0.0) as usize) << 1 | ((d[2] <= 0.0) as usize) << 2;
            let f = match mask {
                0 => continue,
                7 => 1.0,
                _ => {
                    // The odd corner (alone on its side) and the other two.
                    let (a, below_one) = match mask {
                        1 => (0, true),
                        2 => (1, true),
                        4 => (2, true),
                        6 => (0, false),
                        5 => (1, false),
                        _ => (2, false),
                    };
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let tt = d[a] / (d[a] - d[b]) * (d[a] / (d[a] - d[c]));
                    if below_one { tt } else { 1.0 - tt }
                }
            };
            six += f * (x[i] - apex).dot(*n);
            s_up += f * up.dot(*n);
        }
    }
    (six / 6.0, (-s_up / 2.0).max(0.0))
}

/// A height solve: the level found and how many clipping passes (v evaluations) it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightSolve {
    /// Level H relative to C, cm.
    pub height: f64,
    /// Number of evaluations of v (each one clipping pass over the hull).
    pub evaluations: u32,
    /// A at the last level evaluated (cm²; 0 when nothing was evaluated): the slope for a warm start.
    pub area: f64,
}

/// A vessel at one tilt: the paper's functions with the tilt fixed (vessel frame, cm, cc).
#[derive(Clone, Debug)]
pub struct VesselAt<'a> {
    vessel: &'a Vessel,
    up: DVec3,
    cavity: Heights,
    outer: OnceCell<Heights>,
    overflow: usize,
    overflow_height: f64,
    max_volume: OnceCell<f64>,
}

impl Vessel {
    /// The vessel at tilt (θ, φ).
    pub fn at(&self, tilt: Tilt) -> VesselAt<'_> {
        self.at_up(tilt.up_in_vessel())
    }

    /// The overflow point for world up `up` (vessel frame): which mouth vertex (index into
    /// `mouth`) and F_y (cm relative to C), by the paper's sequential search. Ties within 1e-9·r
    /// go to the first in mouth order, so the choice is deterministic.
    pub fn overflow_of(&self, up: DVec3) -> (usize, f64) {
        let tie = 1e-9 * self.radius;
        let (mut overflow, mut lowest, mut overflow_height) = (0, f64::INFINITY, f64::INFINITY);
        for (k, &m) in self.mouth.iter().enumerate() {
            let h = up.dot(self.cavity.vertices[m as usize]);
            overflow_height = overflow_height.min(h);
            if k == 0 || h < lowest - tie {
                overflow = k;
                lowest = h;
            }
        }
        (overflow, overflow_height)
    }

    /// The vessel with world up `up` (unit vector, vessel frame), e.g. from `tilt::up_in_vessel(q)`.
    pub fn at_up(&self, up: DVec3) -> VesselAt<'_> {
        let cavity = Heights::new(&self.cavity, up);
        let (overflow, overflow_height) = self.overflow_of(up);
        VesselAt {
            vessel: self,
            up,
            cavity,
            outer: OnceCell::new(),
            overflow,
            overflow_height,
            max_volume: OnceCell::new(),
        }
    }
}

impl VesselAt<'_> {
    /// World up in the vessel frame (unit).
    pub fn up(&self) -> DVec3 {
        self.up
    }

    /// Height of the cavity's lowest point relative to C, cm (where v starts to grow).
    pub fn bottom(&self) -> f64 {
        self.cavity.min
    }

    /// Height of the cavity's highest point relative to C, cm.
    pub fn top(&self) -> f64 {
        self.cavity.max
    }

    /// F_y: height of the overflow point relative to C, cm (the lowest mouth vertex).
    pub fn overflow_height(&self) -> f64 {
        self.overflow_height
    }

    /// Which mouth vertex is the overflow point (index into `Vessel::mouth`); ties within
    /// 1e-9·r go to the first in mouth order, so the choice is deterministic.
    pub fn overflow_index(&self) -> usize {
        self.overflow
    }

    /// The overflow point in the vessel frame, cm.
    pub fn overflow_local(&self) -> DVec3 {
        self.vessel.cavity.vertices[self.vessel.mouth[self.overflow] as usize]
    }

    /// Vm(θ, φ) = v(F_y): the most the vessel holds at this tilt, cc.
    pub fn max_volume(&self) -> f64 {
        *self.max_volume.get_or_init(|| below(&self.vessel.cavity, &self.cavity, self.up, self.overflow_height).0)
    }

    /// v(H): cavity volume below the level H (relative to C), clamped to Vm above F_y, cc.
    pub fn volume(&self, height: f64) -> f64 {
        self.volume_and_area(height).0
    }

    /// A(H) = dv/dH: area of the free surface at level H, cm²; 0 above F_y (v is constant there).
    pub fn area(&self, height: f64) -> f64 {
        self.volume_and_area(height).1
    }

    /// (v(H), A(H)) from one clipping pass.
    pub fn volume_and_area(&self, height: f64) -> (f64, f64) {
        if height > self.overflow_height {
            return (self.max_volume(), 0.0);
        }
        below(&self.vessel.cavity, &self.cavity, self.up, height)
    }

    /// Cavity volume and cross-section below H without the overflow clamp (the closed hull), cc and cm².
    pub fn volume_and_area_unclamped(&self, height: f64) -> (f64, f64) {
        below(&self.vessel.cavity, &self.cavity, self.up, height)
    }

    /// v⁺(H): volume below H of the outer hull (walls included), clamped at F_y, cc.
    pub fn outer_volume(&self, height: f64) -> f64 {
        self.outer_volume_and_area(height).0
    }

    /// (v⁺(H), dv⁺/dH): outer-hull volume (cc) and cross-section (cm²) below H, clamped at F_y.
    pub fn outer_volume_and_area(&self, height: f64) -> (f64, f64) {
        let v = self.vessel;
        if v.thickness == 0.0 {
            return self.volume_and_area(height);
        }
        let hs = self.outer.get_or_init(|| Heights::new(&v.outer, self.up));
        if height > self.overflow_height {
            return (below(&v.outer, hs, self.up, self.overflow_height).0, 0.0);
        }
        below(&v.outer, hs, self.up, height)
    }

    /// Height of the outer hull's lowest point relative to C, cm (where v⁺ starts to grow).
    pub fn outer_bottom(&self) -> f64 {
        let v = self.vessel;
        if v.thickness == 0.0 {
            return self.cavity.min;
        }
        self.outer.get_or_init(|| Heights::new(&v.outer, self.up)).min
    }

    /// (v⁺(H), dv⁺/dH) of the closed outer hull without the overflow clamp, cc and cm².
    pub fn outer_volume_and_area_unclamped(&self, height: f64) -> (f64, f64) {
        let v = self.vessel;
        if v.thickness == 0.0 {
            return self.volume_and_area_unclamped(height);
        }
        let hs = self.outer.get_or_init(|| Heights::new(&v.outer, self.up));
        below(&v.outer, hs, self.up, height)
    }

    /// h(V): the level holding volume V, cm relative to C; bottom for V ≤ 0, F_y for V ≥ Vm.
    pub fn height(&self, volume: f64) -> f64 {
        self.height_near(volume, None).height
    }

    /// h(V) by safeguarded Newton (derivative A, bisection fallback), started at `guess` if given.
    ///
    /// Stops when the residual is below 1e-13·V and 1e-13·r·A (so H is right to 1e-13·r), or when
    /// it can get there without another pass: between two vertex heights v is an exact cubic, so
    /// two evaluations in one such piece give it by Hermite interpolation; and v″ is bounded through
    /// the concavity of √A, so a Newton step can be known to land before it is evaluated.
    pub fn height_near(&self, volume: f64, guess: Option<f64>) -> HeightSolve {
        let (bottom, top) = (self.cavity.min, self.overflow_height);
        if !(volume > 0.0) || top <= bottom {
            return HeightSolve { height: bottom, evaluations: 0, area: 0.0 };
        }
        if let Some(vm) = self.max_volume.get()
            && volume >= *vm
        {
            return HeightSolve { height: top, evaluations: 0, area: 0.0 };
        }
        let r = self.vessel.radius;
        let tol_h = 4.0 * f64::EPSILON * r;
        let (mut lo, mut hi) = (bottom, top);
        let mut top_checked = false;
        let mut h = guess.unwrap_or(0.5 * (bottom + top)).clamp(bottom, top);
        let mut evaluations = 0;
        let mut prev: Option<Sample> = None;
        for _ in 0..200 {
            let (v, a) = below(&self.vessel.cavity, &self.cavity, self.up, h);
            evaluations += 1;
            if h == top {
                top_checked = true;
                let _ = self.max_volume.set(v);
                if v <= volume {
                    return HeightSolve { height: top, evaluations, area: a };
                }
            }
            let res = v - volume;
            if res.abs() <= 1e-13 * volume.min(r * a) {
                return HeightSolve { height: h, evaluations, area: a };
            }
            if res < 0.0 {
                lo = h;
            } else {
                hi = h;
            }
            let here = Sample { h, v, a, piece: self.piece(h) };
            if let Some(p) = prev.filter(|p| p.piece == here.piece && p.h != h) {
                let (from, to) = (lo.max(here.piece.0), hi.min(here.piece.1));
                if let Some(root) = hermite_root(&p, &here, volume, from, to, tol_h) {
                    return HeightSolve { height: root, evaluations, area: a };
                }
            }
            // At the lowest or highest point the clipping gives A = 0 whatever the face there (a
            // flat bottom's A is its area just above): not a slope to interpolate with.
            prev = (h > self.cavity.min && h < self.cavity.max).then_some(here);
            let step = if a > 0.0 { -res / a } else { f64::NAN };
            let next = h + step;
            if next > lo && next < hi {
                // |v″| = |A′| ≤ 2A/dist by concavity of √A; doubled for safety across vertex heights.
                let room = (h - self.cavity.min).min(self.cavity.max - h).max(f64::MIN_POSITIVE);
                let predicted = 2.0 * a / room * step * step;
                if predicted <= 1e-13 * volume.min(r * a) || step.abs() <= tol_h {
                    return HeightSolve { height: next, evaluations, area: a };
                }
                h = next;
            } else if next >= hi && hi == top && !top_checked {
                h = top;
            } else {
                h = 0.5 * (lo + hi);
            }
            if hi - lo <= tol_h {
                return HeightSolve { height: 0.5 * (lo + hi), evaluations, area: a };
            }
        }
        HeightSolve { height: h, evaluations, area: 0.0 }
    }

    /// The vertex heights just at-or-below and just above `h`: inside, v is one cubic.
    fn piece(&self, h: f64) -> (f64, f64) {
        let (mut below, mut above) = (f64::NEG_INFINITY, f64::INFINITY);
        for &x in &self.cavity.of {
            if x <= h {
                below = below.max(x);
            } else {
                above = above.min(x);
            }
        }
        (below, above)
    }
}

/// One evaluation of v during a height solve.
#[derive(Clone, Copy, Debug)]
struct Sample {
    h: f64,
    v: f64,
    a: f64,
    piece: (f64, f64),
}

/// Solve the cubic Hermite interpolant of two samples for `volume` within [from, to], if it is there.
fn hermite_root(p: &Sample, q: &Sample, volume: f64, from: f64, to: f64, tol_h: f64) -> Option<f64> {
    let d = q.h - p.h;
    let s = (q.v - p.v) / d;
    let c2 = (3.0 * s - 2.0 * p.a - q.a) / d;
    let c3 = (p.a + q.a - 2.0 * s) / (d * d);
    let f = |h: f64| {
        let t = h - p.h;
        (p.v + t * (p.a + t * (c2 + t * c3)) - volume, p.a + t * (2.0 * c2 + 3.0 * t * c3))
    };
    let (mut lo, mut hi) = (from, to);
    if !(lo < hi) || f(lo).0 > 0.0 || f(hi).0 < 0.0 {
        return None;
    }
    let mut h = q.h.clamp(lo, hi);
    for _ in 0..100 {
        let (res, slope) = f(h);
        if res < 0.0 {
            lo = h;
        } else {
            hi = h;
        }
        let next = h - res / slope;
        let next = if slope > 0.0 && next >= lo && next <= hi { next } else { 0.5 * (lo + hi) };
        if (next - h).abs() <= tol_h || hi - lo <= tol_h {
            return Some(next);
        }
        h = next;
    }
    Some(h)
}

impl VesselAt<'_> {
    /// The free surface at level H: the cavity's cross-section polygon in the vessel frame (cm),
    /// counter-clockwise seen from above; empty outside (bottom, top). Its area is A(H).
    pub fn section(&self, height: f64) -> Vec<DVec3> {
        section_of(&self.vessel.cavity, &self.cavity, self.up, height)
    }

    /// The outer hull's cross-section at level H (vessel frame, cm), counter-clockwise from above.
    pub fn outer_section(&self, height: f64) -> Vec<DVec3> {
        let v = self.vessel;
        if v.thickness == 0.0 {
            return self.section(height);
        }
        let hs = self.outer.get_or_init(|| Heights::new(&v.outer, self.up));
        section_of(&v.outer, hs, self.up, height)
    }
}

/// Any closed convex `hull`'s cross-section at the plane `up·x = level`, counter-clockwise seen
/// from above; empty outside (a compound vessel's bodies draw their surface with it).
pub fn hull_section(hull: &Hull, up: DVec3, level: f64) -> Vec<DVec3> {
    section_of(hull, &Heights::new(hull, up), up, level)
}

fn section_of(hull: &Hull, hs: &Heights, up: DVec3, level: f64) -> Vec<DVec3> {
    if level <= hs.min || level >= hs.max {
        return Vec::new();
    }
    let mut pts: Vec<DVec3> = Vec::new();
    // Only runs of triangles whose height range holds the level can have edges crossing it; each
    // edge is taken once, from the triangle where it runs from the smaller index to the larger.
    let one = [(hs.min, hs.max)];
    let ranges: &[(f64, f64)] = if hs.clusters.is_empty() { &one } else { &hs.clusters };
    let crossing = hull.clusters.iter().zip(ranges).filter(|(_, (lo, hi))| *lo <= level && *hi > level);
    for &t in crossing.flat_map(|(cl, _)| &hull.triangles[cl.range.clone()]) {
        for e in 0..3 {
            let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
            if a > b {
                continue;
            }
            let (da, db) = (hs.of[a] - level, hs.of[b] - level);
            if (da <= 0.0) != (db <= 0.0) {
                let (xa, xb) = (hull.vertices[a], hull.vertices[b]);
                let p = xa + (xb - xa) * (da / (da - db));
                pts.push(p + up * (level - up.dot(p))); // exactly on the plane
            }
        }
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let u = up.any_orthonormal_vector();
    let w = up.cross(u);
    let mut keyed: Vec<(f64, DVec3)> =
        pts.iter().map(|p| (pseudo_angle((*p - c).dot(u), (*p - c).dot(w)), *p)).collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pts: Vec<DVec3> = keyed.into_iter().map(|(_, p)| p).collect();
    let scale = pts.iter().map(|p| (*p - c).length()).fold(0.0, f64::max);
    pts.dedup_by(|a, b| (*a - *b).length() <= 1e-12 * scale);
    if pts.len() > 1 && (pts[0] - pts[pts.len() - 1]).length() <= 1e-12 * scale {
        pts.pop();
    }
    // Drop corners where the outline runs straight on (a face's edge crossed next to a diagonal
    // of the same face): same polygon, same area, fewer points.
    let n = pts.len();
    if n > 3 {
        let keep: Vec<bool> = (0..n)
            .map(|k| {
                let (a, b, c) = (pts[(k + n - 1) % n], pts[k], pts[(k + 1) % n]);
                (b - a).cross(c - b).length() > 1e-12 * scale * scale
            })
            .collect();
        if keep.iter().filter(|k| **k).count() >= 3 {
            let mut k = 0;
            pts.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
    }
    pts
}

/// A number in [0, 4) that grows with the angle of (x, y) like `atan2` does, without trigonometry.
fn pseudo_angle(x: f64, y: f64) -> f64 {
    let r = x.abs() + y.abs();
    if r == 0.0 {
        return 0.0;
    }
    match (x >= 0.0, y >= 0.0) {
        (true, true) => y / r,
        (false, true) => 1.0 - x / r,
        (false, false) => 2.0 - y / r,
        (true, false) => 3.0 + x / r,
    }
}

/// Area of a planar polygon (cm²) given in order, with normal `up`.
pub fn polygon_area(pts: &[DVec3], up: DVec3) -> f64 {
    let n = pts.len();
    if n < 3 {
        return 0.0;
    }
    let mut s = DVec3::ZERO;
    for k in 0..n {
        s += (pts[k] - pts[0]).cross(pts[(k + 1) % n] - pts[0]);
    }
    0.5 * up.dot(s)
}
