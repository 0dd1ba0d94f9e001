//! The hull table's error at one tilt bounded over every level, not sampled at some: from the
//! exact (v̂, A) at the H nodes alone, since √A is concave in H (Brunn–Minkowski) and v̂ rises.
//! See `src/tables/README.md` ("Along H: derived").

use super::hull::horner;

/// The largest value of the cubic `c` (power basis in t) on [a, b].
fn cubic_max(c: [f64; 4], a: f64, b: f64) -> f64 {
    let at = |t: f64| horner(&c, t);
    let mut best = at(a).max(at(b));
    // c′ = 3c₃t² + 2c₂t + c₁.
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut root = |t: f64| {
        if t > a && t < b {
            best = best.max(at(t));
        }
    };
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let s = disc.sqrt();
            root((-qb + s) / (2.0 * qa));
            root((-qb - s) / (2.0 * qa));
        }
    } else if qb.abs() > 1e-300 {
        root(-qc / qb);
    }
    best
}

/// The cubic (in t) v₀ + h ∫₀ᵗ (α + βτ)² dτ, or with `from_end` v₁ − h ∫ₜ¹ (α + βτ)² dτ.
fn swept(v: f64, alpha: f64, beta: f64, h: f64, from_end: bool) -> [f64; 4] {
    let f = [0.0, h * alpha * alpha, h * alpha * beta, h * beta * beta / 3.0];
    if from_end {
        let whole = f[1] + f[2] + f[3];
        [v - whole, f[1], f[2], f[3]]
    } else {
        [v, f[1], f[2], f[3]]
    }
}

fn minus(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// Pieces each node interval is split into when bounding it (every bound is taken at its best
/// on each piece).
const PIECES: usize = 2;

/// Up to `N` cubics, without allocating.
struct Few<const N: usize> {
    items: [[f64; 4]; N],
    len: usize,
}

impl<const N: usize> Few<N> {
    fn of(first: [f64; 4]) -> Self {
        let mut items = [[0.0; 4]; N];
        items[0] = first;
        Few { items, len: 1 }
    }

    fn push(&mut self, c: [f64; 4]) {
        self.items[self.len] = c;
        self.len += 1;
    }

    fn all(&self) -> &[[f64; 4]] {
        &self.items[..self.len]
    }
}

/// One tilt's exact volume function seen from a table: what [`Along::spans`] needs.
///
/// Between two samples v̂ is bracketed by integrating bounds on A: √A is concave where A > 0
/// (Brunn–Minkowski), so between two samples inside the hull it lies above their chord, and
/// everywhere below the chord through a sample and its outer neighbour, extended; the hull's
/// lowest and highest points, where √A ≥ 0, stand in for a sample outside it. Each bracket is
/// taken from both ends of the span, piece by piece, and the best kept; the blend's difference
/// with each is a cubic, maximised exactly. A span whose bound is well above its ends' errors
/// (which are exact) and above `enough` is halved at a new exact sample.
pub(super) struct Along<'a, E: Fn(f64) -> (f64, f64)> {
    /// The exact (v̂, A) at H nodes `step` apart from `start`.
    pub exact: &'a [(f64, f64)],
    /// Height of the first node, cm.
    pub start: f64,
    /// Node spacing, cm.
    pub step: f64,
    /// Levels above this are not asked (F_y, where the clamp takes over).
    pub until: f64,
    /// The hull's lowest and highest points (below, v̂ = 0; above, `total`).
    pub extent: (f64, f64),
    /// The hull's volume, cc.
    pub total: f64,
    /// The exact (v̂, A) at any height, for the intervals that need a point more.
    pub at: E,
    /// A bound this small needs no refining.
    pub enough: f64,
}

/// A sample of the exact function: height, v̂, A.
#[derive(Clone, Copy)]
struct Point {
    h: f64,
    v: f64,
    a: f64,
}

/// How many times an interval may be halved to tighten its brackets.
const HALVINGS: u32 = 4;

/// The cubic `c` (power basis in t) restricted to t ∈ [ta, tb], in the power basis of u ∈ [0, 1]
/// (t = ta + (tb − ta) u).
fn restrict(c: [f64; 4], ta: f64, tb: f64) -> [f64; 4] {
    let d = tb - ta;
    let d1 = (3.0 * c[3] * ta + 2.0 * c[2]) * ta + c[1];
    let d2 = 3.0 * c[3] * ta + c[2];
    [horner(&c, ta), d1 * d, d2 * d * d, c[3] * d * d * d]
}

impl<E: Fn(f64) -> (f64, f64)> Along<'_, E> {
    /// A bound on |blend(H) − v̂(H)| over every H from the first node up to `until`, with `piece(i)`
    /// the blend's cubic (power basis in t ∈ [0, 1]) between nodes i and i + 1, on parts of each
    /// node interval, each halved at least `fine` times: (lowest and highest height, bound), in
    /// order.
    pub fn spans(&self, piece: impl Fn(usize) -> [f64; 4], fine: u32) -> Vec<(f64, f64, f64)> {
        let mut spans = Vec::new();
        for i in 0..self.exact.len().saturating_sub(1) {
            self.interval(i, piece(i), fine, &mut spans);
        }
        spans
    }

    fn interval(&self, i: usize, c: [f64; 4], fine: u32, out: &mut Vec<(f64, f64, f64)>) {
        let n = self.exact.len();
        let point = |i: usize| Point { h: self.start + i as f64 * self.step, v: self.exact[i].0, a: self.exact[i].1 };
        if point(i).h >= self.until {
            return;
        }
        let outer = |j: Option<usize>| j.filter(|&j| j < n).map(point);
        let span = Span { c, ta: 0.0, tb: 1.0, p: point(i), q: point(i + 1) };
        self.span(span, outer(i.checked_sub(1)), outer(Some(i + 2)), HALVINGS.max(fine), fine, out);
    }

    /// The bound on `s`, pushed to `out` as one span or its halves' spans: halved `fine` times,
    /// then up to `halvings` in all while its brackets are loose; `left` and `right` are the
    /// samples just outside it (for the extended chords). Returns the largest bound pushed.
    fn span(
        &self,
        s: Span,
        left: Option<Point>,
        right: Option<Point>,
        halvings: u32,
        fine: u32,
        out: &mut Vec<(f64, f64, f64)>,
    ) -> f64 {
        let whole = self.bracket(&s, left, right);
        let ends = (s.c_at(0.0) - s.p.v).abs().max((s.c_at(1.0) - s.q.v).abs());
        // Loose brackets are halved; so, `fine` times, are spans whose bound could matter in a sum.
        let tight = whole <= self.enough || whole <= 1.5 * ends;
        let split = if fine > 0 { whole > self.enough / 4.0 } else { !tight };
        if halvings == 0 || !split || s.q.h - s.p.h < 1e-9 * self.step {
            out.push((s.p.h, s.q.h, whole));
            return whole;
        }
        let (tm, hm) = ((s.ta + s.tb) / 2.0, (s.p.h + s.q.h) / 2.0);
        let (v, a) = (self.at)(hm);
        let m = Point { h: hm, v, a };
        let lower = Span { tb: tm, q: m, ..s };
        let upper = Span { ta: tm, p: m, ..s };
        let (start, fine) = (out.len(), fine.saturating_sub(1));
        let most = self.span(lower, left, Some(s.q), halvings - 1, fine, out).max(self.span(
            upper,
            Some(s.p),
            right,
            halvings - 1,
            fine,
            out,
        ));
        if most <= whole {
            most
        } else {
            out.truncate(start);
            out.push((s.p.h, s.q.h, whole));
            whole
        }
    }

    /// The bound on one span from its brackets (see [`Along`]).
    fn bracket(&self, s: &Span, left: Option<Point>, right: Option<Point>) -> f64 {
        let (p, q) = (s.p, s.q);
        let h = q.h - p.h;
        let c = restrict(s.c, s.ta, s.tb);
        let root = |x: &Point| x.a.max(0.0).sqrt();
        let inside = |x: &Point| x.a > 0.0;
        let (s0, s1) = (root(&p), root(&q));
        // Where the hull starts and ends, and where queries stop, as fractions of the span.
        let u_lo = (self.extent.0 - p.h) / h;
        let u_hi = (self.extent.1 - p.h) / h;
        let u_end = (self.until - p.h) / h;
        // Upper bounds on √A (valid everywhere): the chord from each outer sample, extended.
        let up_left = left.filter(|l| inside(l) && inside(&p)).map(|l| {
            let slope = (s0 - root(&l)) / (p.h - l.h) * h;
            (s0, slope)
        });
        let up_right = right.filter(|r| inside(r) && inside(&q)).map(|r| {
            let slope = (root(&r) - s1) / (r.h - q.h) * h;
            (s1 - slope, slope)
        });
        // A span already halved is not cut again: its halves would be the next halving's.
        let pieces = if s.tb - s.ta < 1.0 { 1 } else { PIECES };
        let mut cuts = [0.0f64; PIECES + 4];
        let mut n = 0;
        for t in (0..=pieces).map(|k| k as f64 / pieces as f64).chain([u_lo, u_hi, u_end]) {
            if (0.0..=1.0).contains(&t) {
                cuts[n] = t;
                n += 1;
            }
        }
        let cuts = &mut cuts[..n];
        cuts.sort_by(f64::total_cmp);
        let mut worst: f64 = 0.0;
        for w in cuts.windows(2) {
            let (ta, tb) = (w[0], w[1]);
            if tb <= ta || ta >= u_end {
                continue;
            }
            // Outside the hull v̂ is known.
            if u_lo > 0.0 && tb <= u_lo {
                worst = worst.max(cubic_max(c, ta, tb)).max(-cubic_min(c, ta, tb));
                continue;
            }
            if u_hi < 1.0 && ta >= u_hi {
                let d = minus(c, [self.total, 0.0, 0.0, 0.0]);
                worst = worst.max(cubic_max(d, ta, tb)).max(-cubic_min(d, ta, tb));
                continue;
            }
            // v̂ lies above each of `lowers` and below each of `uppers` on [ta, tb].
            let (mut lowers, mut uppers) = (Few::<5>::of([p.v, 0.0, 0.0, 0.0]), Few::<5>::of([q.v, 0.0, 0.0, 0.0]));
            // Lower bounds on √A on [ta, tb] and beyond it to one end: the chord between the
            // ends, or from where the hull starts or ends.
            if inside(&p) && inside(&q) {
                lowers.push(swept(p.v, s0, s1 - s0, h, false));
                uppers.push(swept(q.v, s0, s1 - s0, h, true));
            }
            if !inside(&p) && inside(&q) && u_lo < 1.0 && ta >= u_lo {
                // √A ≥ s1 (u − u_lo)/(1 − u_lo) on [u_lo, 1].
                let beta = s1 / (1.0 - u_lo);
                uppers.push(swept(q.v, -beta * u_lo, beta, h, true));
            }
            if inside(&p) && !inside(&q) && u_hi > 0.0 && tb <= u_hi {
                // √A ≥ s0 (u_hi − u)/u_hi on [0, u_hi].
                lowers.push(swept(p.v, s0, -s0 / u_hi, h, false));
            }
            for (a, b) in [up_left, up_right].into_iter().flatten() {
                uppers.push(swept(p.v, a, b, h, false));
                lowers.push(swept(q.v, a, b, h, true));
            }
            // The best bracket on each side; once one is within what this span already has,
            // the others cannot raise it.
            for (bounds, sign) in [(lowers.all(), 1.0), (uppers.all(), -1.0)] {
                let mut best = f64::INFINITY;
                for b in bounds.iter().rev() {
                    best = best.min(cubic_max(minus(c, *b).map(|x| sign * x), ta, tb));
                    if best <= worst {
                        break;
                    }
                }
                worst = worst.max(best);
            }
        }
        worst
    }
}

/// A part of a node interval: the node piece `c` (in t of the whole interval) over t ∈ [ta, tb],
/// with the exact samples at its ends.
#[derive(Clone, Copy)]
struct Span {
    c: [f64; 4],
    ta: f64,
    tb: f64,
    p: Point,
    q: Point,
}

impl Span {
    /// The blend at fraction u of the span.
    fn c_at(&self, u: f64) -> f64 {
        horner(&self.c, self.ta + (self.tb - self.ta) * u)
    }
}

/// The smallest value of the cubic `c` on [a, b].
fn cubic_min(c: [f64; 4], a: f64, b: f64) -> f64 {
    -cubic_max(c.map(|x| -x), a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_is_maximised_at_its_turning_point_or_an_end() {
        // (t − ½)² − 1 on [0, 1] peaks at the ends; −(t − ½)² at ½.
        assert!((cubic_max([-0.75, -1.0, 1.0, 0.0], 0.0, 1.0) + 0.75).abs() < 1e-15);
        assert!(cubic_max([-0.25, 1.0, -1.0, 0.0], 0.0, 1.0).abs() < 1e-15);
        // t³ − t on [0, 1]: the ends give 0, the turning point 1/√3 gives −0.385; max 0.
        assert!(cubic_max([0.0, -1.0, 0.0, 1.0], 0.0, 1.0).abs() < 1e-15);
        // −(t³ − t) peaks at 1/√3 with 2/(3√3).
        let peak = 2.0 / (3.0 * 3f64.sqrt());
        assert!((cubic_max([0.0, 1.0, 0.0, -1.0], 0.0, 1.0) - peak).abs() < 1e-12);
    }

    #[test]
    fn the_swept_volume_is_the_integral_of_the_squared_line() {
        // (1 + 2τ)² over [0, t] is t + 2t² + 4t³/3; from the end, v₁ minus it over [t, 1].
        let c = swept(5.0, 1.0, 2.0, 1.0, false);
        assert_eq!(c, [5.0, 1.0, 2.0, 4.0 / 3.0]);
        let e = swept(5.0, 1.0, 2.0, 1.0, true);
        let at = |c: [f64; 4], t: f64| c[0] + c[1] * t + c[2] * t * t + c[3] * t * t * t;
        assert!((at(e, 1.0) - 5.0).abs() < 1e-15);
        assert!((at(e, 0.0) - (5.0 - (1.0 + 2.0 + 4.0 / 3.0))).abs() < 1e-14);
    }

    /// What the brackets rest on: √A is concave in H wherever A > 0, on generated vessels of
    /// every family at random tilts (second differences of √A at 400 levels across the hull,
    /// none above rounding), while A itself is not (a cone's A = c·H² has positive ones).
    #[test]
    fn the_square_root_of_a_convex_hulls_section_is_concave_in_height() {
        use crate::rng::SplitMix64;
        use crate::vessel::functions::HullAt;
        let mut rng = SplitMix64::new(3);
        let (mut checked, mut convex_a) = (0, 0);
        for k in 0..48 {
            let (v, _) = crate::vessel::random::vessel(k, 9);
            for _ in 0..5 {
                let tilt = crate::tilt::Tilt::from_degrees(rng.range(-90.0, 90.0), rng.range(-180.0, 180.0));
                let at = HullAt::new(&v.cavity, tilt.up_in_vessel());
                let (lo, hi) = at.extent();
                let d = (hi - lo) / 401.0;
                let a: Vec<f64> = (1..=400).map(|q| at.below(lo + q as f64 * d).1).collect();
                let scale = a.iter().copied().fold(0.0, f64::max).sqrt();
                for w in a.windows(3) {
                    let second = w[0].sqrt() - 2.0 * w[1].sqrt() + w[2].sqrt();
                    assert!(second <= 1e-9 * scale, "{}: √A bends up by {second:e} (scale {scale})", v.name);
                    checked += 1;
                    convex_a += usize::from(w[0] - 2.0 * w[1] + w[2] > 1e-9 * scale * scale);
                }
            }
        }
        assert!(checked > 90_000 && convex_a > 1000, "{checked} triples, A bent up at {convex_a}");
    }
}
