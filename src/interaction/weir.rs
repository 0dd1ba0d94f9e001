//! Outflow over the lip as a weir (issue 28): the liquid above a vessel's overflow point F stands
//! as a head h over F and leaves at the rate the wetted rim lets through, instead of all at once.
//!
//! Everything here is in the vessel's frame, with heights along the surface normal `up`
//! measured from F. A rim point at height z < h under a head h passes, per unit of horizontal
//! rim length, the sharp-crested weir's flow `Cd √(2g) ∫_z^h √(h − ζ) dζ = Cd √(2g) (2/3)(h − z)^{3/2}`,
//! so the rate is
//!
//! `q(h) = Cd √(2g) Σ_edges ∫ (2/3) (h − z(s))^{3/2} ds`,
//!
//! s horizontal along the edge, z linear in s: each edge's integral is closed form,
//! `(4/15) ℓ/(z_b − z_a) [(h − z_a)₊^{5/2} − (h − z_b)₊^{5/2}]` (ℓ its horizontal length), which
//! is zero where the rim stands above the surface. A box's low rim edge of width w, level at F,
//! gives the textbook `q = k h^{3/2}`, `k = (2/3) Cd √(2g) w`.
//!
//! The liquid above F stands as a head h with `V − Vm = u(h)`, u the cavity's volume between F
//! and F + h: `A_F h` to first order (the slab the issue describes), and finite where `A_F` → 0
//! (a cup lying on its side, whose section at F is a line). The step is implicit in h
//! ([`solve_head`]): with the excess `e = V − Vm` before this step's outflow, `u(h) + dt q(h) =
//! e`, whose left side increases with h from 0, so it has one root: the outflow `e − u(h)` is
//! never more than the excess (no overshoot) and the head never turns negative (no
//! oscillation), however stiff (`dt q′ ≫ A`). As Cd grows the root goes to 0 and all of e
//! leaves: the paper's instant spill.

use glam::DVec3;

/// How a vessel's liquid above its overflow point leaves it (a session's per-vessel `"outflow"`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Outflow {
    /// The paper's: whatever rises above F spills at once, from F.
    #[default]
    Instant,
    /// Through the wetted rim as a sharp-crested weir with this discharge coefficient.
    Weir {
        /// Cd (a sharp crest measures 0.60–0.62).
        discharge_coefficient: f64,
    },
}

/// Cd when a session gives `{"weir": {}}`.
pub const DEFAULT_DISCHARGE_COEFFICIENT: f64 = 0.6;

/// The largest Cd taken (the limit tests run a weir up to it: the nearer the instant spill).
pub const MAX_DISCHARGE_COEFFICIENT: f64 = 1e6;

/// Whether `cd` is a discharge coefficient decant takes: in (0, [`MAX_DISCHARGE_COEFFICIENT`]].
pub fn takes_discharge_coefficient(cd: f64) -> bool {
    cd > 0.0 && cd <= MAX_DISCHARGE_COEFFICIENT
}

/// One edge of the mouth polygon as the weir sees it.
#[derive(Clone, Copy, Debug)]
pub struct Crest {
    /// Its ends (vessel frame, cm).
    pub a: DVec3,
    /// Its other end.
    pub b: DVec3,
    /// Their heights above F along `up`, cm.
    pub za: f64,
    /// `b`'s height above F.
    pub zb: f64,
    /// Its horizontal length (across `up`), cm.
    pub length: f64,
    /// Its outward horizontal normal (unit; zero for an edge along `up`).
    pub normal: DVec3,
    /// +1 for a lip; −1 for an edge that bounds the flow from above (a mouth turned past
    /// vertical is a window: its edges above its centre are the window's top).
    pub sign: f64,
}

/// The mouth polygon `mouth` (vessel frame, in order, outward normal `facing`) as crest edges
/// for a surface normal `up` (unit) and an overflow height `f` (`up · F`). While the mouth faces
/// up every edge is a lip; once it is vertical or faces down, it is a window in a wall and the
/// edges above its centre bound the flow from above.
pub fn crest(mouth: &[DVec3], facing: DVec3, up: DVec3, f: f64) -> Vec<Crest> {
    let n = mouth.len();
    if n < 2 {
        return Vec::new();
    }
    let centre = mouth.iter().copied().sum::<DVec3>() / n as f64;
    let window = facing.dot(up) <= 1e-9;
    // Where the edge's own offset from the centre has no horizontal part (a vertical mouth's
    // edges): out through the mouth.
    let ahead = facing - up * facing.dot(up);
    (0..n)
        .map(|i| {
            let (a, b) = (mouth[i], mouth[(i + 1) % n]);
            let t = b - a;
            let th = t - up * t.dot(up);
            let length = th.length();
            let mut normal = if length > 0.0 { up.cross(th / length) } else { DVec3::ZERO };
            let mid = (a + b) * 0.5 - centre;
            let out = mid - up * mid.dot(up);
            let side = normal.dot(out);
            if side < 0.0 || (side.abs() <= 1e-9 * out.length().max(1e-300) && normal.dot(ahead) < 0.0) {
                normal = -normal;
            }
            let sign = if window && up.dot(mid) > 0.0 { -1.0 } else { 1.0 };
            Crest { a, b, za: up.dot(a) - f, zb: up.dot(b) - f, length, normal, sign }
        })
        .collect()
}

/// `∫₀^ℓ (h − z(s))₊^p ds` for z linear from `za` to `zb` over horizontal length `l`, through
/// `P(x) = x₊^{p+1} / (p + 1)`: `ℓ (P(h − za) − P(h − zb)) / (zb − za)`, or ℓ times the
/// midpoint value where the two ends are all but level (the difference quotient's limit).
fn edge_power(za: f64, zb: f64, l: f64, h: f64, p: f64) -> f64 {
    let (a, b) = ((h - za).max(0.0), (h - zb).max(0.0));
    if a == 0.0 && b == 0.0 {
        return 0.0;
    }
    let d = zb - za;
    if d.abs() <= 1e-7 * a.max(b) {
        return l * ((a + b) * 0.5).powf(p);
    }
    let prim = |x: f64| x.powf(p + 1.0) / (p + 1.0);
    l * (prim(a) - prim(b)) / d
}

/// `Σ ∫ (2/3)(h − z)₊^{3/2} ds` over the crest: the rate per `Cd √(2g)`, cm³ / cm^{1/2}.
pub fn flow_integral(crest: &[Crest], h: f64) -> f64 {
    (crest.iter().map(|c| c.sign * edge_power(c.za, c.zb, c.length, h, 1.5)).sum::<f64>() * (2.0 / 3.0)).max(0.0)
}

/// Its derivative in h: `Σ ∫ (h − z)₊^{1/2} ds`.
fn flow_integral_dh(crest: &[Crest], h: f64) -> f64 {
    crest.iter().map(|c| c.sign * edge_power(c.za, c.zb, c.length, h, 0.5)).sum::<f64>().max(0.0)
}

/// The outflow rate under a head `h`, cc/s: `Cd √(2g) ·` [`flow_integral`].
pub fn rate(crest: &[Crest], h: f64, cd: f64, g: f64) -> f64 {
    cd * (2.0 * g).sqrt() * flow_integral(crest, h)
}

/// The head after a step of `dt` s that starts `excess` cc above the overflow volume: the root
/// of `u(h) + dt q(h) = e` (backward Euler in h; bracketed Newton, bisection where Newton leaves
/// the bracket), where `above(h)` gives u(h), the cavity's volume between F and F + h, and its
/// area at F + h (the slab `A_F h` to first order; it stays finite where `A_F` → 0, a cup
/// lying on its side). Both terms grow with h from 0, so the root is unique and in
/// `[0, h_e]`, `u(h_e) ≥ e`: the outflow `e − u(h)` is in `[0, e]`. 0 when nothing is above F.
pub fn solve_head(crest: &[Crest], excess: f64, above: impl Fn(f64) -> (f64, f64), dt: f64, cd: f64, g: f64) -> f64 {
    if excess <= 0.0 {
        return 0.0;
    }
    let c = cd * (2.0 * g).sqrt() * dt;
    let f = |h: f64| above(h).0 + c * flow_integral(crest, h) - excess;
    // The bracket: the slab's head at F's own area, doubled until the equation is met.
    let a0 = above(0.0).1;
    let rim: f64 = crest.iter().map(|e| e.length).sum();
    // The head at which the step's outflow alone, over the whole rim level at F, takes all of it.
    let outflow_alone = (1.5 * excess / (c * rim).max(1e-300)).powf(2.0 / 3.0);
    let mut hi = if a0 > 0.0 { excess / a0 } else { outflow_alone };
    let mut lo = 0.0;
    let mut grown = 0;
    while f(hi) < 0.0 && grown < 200 {
        lo = hi;
        hi *= 2.0;
        grown += 1;
    }
    // Start where the outflow alone would take all of it, if lower.
    let mut h = (0.5 * (lo + hi)).min(hi.min(lo.max(outflow_alone)));
    for _ in 0..100 {
        let v = f(h);
        if v.abs() <= 1e-14 * excess {
            return h;
        }
        if v > 0.0 {
            hi = h;
        } else {
            lo = h;
        }
        let d = above(h).1 + c * flow_integral_dh(crest, h);
        let next = h - v / d;
        h = if d > 0.0 && next > lo && next < hi { next } else { 0.5 * (lo + hi) };
        if hi - lo <= 1e-15 * hi.max(1e-300) {
            break;
        }
    }
    h
}

/// The stretches of the crest's lips under a head `h` (each edge's part below the surface, z
/// linear along it): where the liquid runs over the rim.
pub fn wetted(crest: &[Crest], h: f64) -> Vec<[DVec3; 2]> {
    crest
        .iter()
        .filter(|c| c.sign > 0.0 && c.za.min(c.zb) < h)
        .map(|c| {
            let at = |z: f64| if c.zb != c.za { ((z - c.za) / (c.zb - c.za)).clamp(0.0, 1.0) } else { 0.0 };
            let (t0, t1) = match (c.za < h, c.zb < h) {
                (true, true) => (0.0, 1.0),
                (true, false) => (0.0, at(h)),
                _ => (at(h), 1.0),
            };
            [c.a + (c.b - c.a) * t0, c.a + (c.b - c.a) * t1]
        })
        .collect()
}

/// The flow under a head `h` along a crest, edge by edge (over the lips: a window's top is left
/// out), for placing the particles of a frame: made once, asked once per particle.
pub struct Spread<'c> {
    crest: &'c [Crest],
    h: f64,
    /// Each edge's share of the flow, `∫ (h − z)₊^{3/2} ds`.
    per: Vec<f64>,
    total: f64,
}

impl<'c> Spread<'c> {
    /// The flow along `crest` under `h`; `None` when nothing flows.
    pub fn over(crest: &'c [Crest], h: f64) -> Option<Spread<'c>> {
        let per: Vec<f64> =
            crest.iter().map(|c| if c.sign > 0.0 { edge_power(c.za, c.zb, c.length, h, 1.5) } else { 0.0 }).collect();
        let total: f64 = per.iter().sum();
        (total > 0.0).then_some(Spread { crest, h, per, total })
    }

    /// Where a share `u ∈ [0, 1)` of the flow leaves: the point with that share of the flow
    /// before it along the rim (each edge inverted in closed form), its height above F and its
    /// edge's outward normal.
    pub fn at(&self, u: f64) -> (DVec3, f64, DVec3) {
        let (crest, h, per) = (self.crest, self.h, &self.per);
        let mut left = u.clamp(0.0, 1.0) * self.total;
        let k = per.iter().position(|&w| {
            if left < w {
                true
            } else {
                left -= w;
                false
            }
        });
        let k = k.unwrap_or_else(|| per.iter().rposition(|&w| w > 0.0).unwrap_or(0));
        let c = &crest[k];
        let w = per[k];
        let left = left.min(w);
        // ∫₀^s (h − z)^{3/2} ds = left along edge k, z = za + (zb − za) s/ℓ.
        let (a, d) = ((h - c.za).max(0.0), c.zb - c.za);
        let t = if d.abs() <= 1e-7 * a.max((h - c.zb).max(0.0)) || c.length <= 0.0 {
            if w > 0.0 { left / w } else { 0.5 }
        } else {
            // u = h − z(t) where the share is reached; from the edge's start, unclipped (an edge
            // that starts above the surface and falls is wetted from where it meets it).
            let x = (a.powf(2.5) - left * 2.5 * d / c.length).max(0.0).powf(0.4);
            (((h - c.za) - x) / d).clamp(0.0, 1.0)
        };
        // Rising edges end where the surface meets them; the share never lands above it.
        let p = c.a + (c.b - c.a) * t;
        let z = (c.za + d * t).min(h);
        (p, z, c.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slanted edge's flow integral against a midpoint-rule quadrature of `(2/3)(h − z)₊^{3/2}`.
    #[test]
    fn an_edges_integral_is_its_quadrature() {
        let up = DVec3::Y;
        for (a, b, h) in [
            (DVec3::new(0.0, 0.0, 0.0), DVec3::new(4.0, 1.0, 0.0), 0.6),
            (DVec3::new(0.0, 0.3, 1.0), DVec3::new(-2.0, -0.2, 3.0), 0.5),
            (DVec3::new(1.0, 0.0, 0.0), DVec3::new(3.0, 0.0, 0.0), 0.25),
        ] {
            let mouth = [a, b, DVec3::new(0.0, 5.0, -9.0)];
            let c = &crest(&mouth, DVec3::Y, up, 0.0)[0..1];
            let n = 200_000;
            let mut q = 0.0;
            for i in 0..n {
                let t = (i as f64 + 0.5) / n as f64;
                let z = a.y + (b.y - a.y) * t;
                q += (2.0 / 3.0) * (h - z).max(0.0).powf(1.5) * c[0].length / n as f64;
            }
            let got = flow_integral(c, h);
            assert!((got - q).abs() <= 1e-6 * q, "{got} vs {q}");
        }
    }

    /// A level edge of width w: q = (2/3) Cd √(2g) w h^{3/2}; the implicit head solves its
    /// equation; the point a share of the flow leaves at is spread evenly along a level edge.
    #[test]
    fn a_level_edge_is_the_textbook_weir() {
        let w = 10.0;
        let mouth =
            [DVec3::new(0.0, 0.0, 0.0), DVec3::new(w, 0.0, 0.0), DVec3::new(w, 3.0, -5.0), DVec3::new(0.0, 3.0, -5.0)];
        let c = crest(&mouth, DVec3::Y, DVec3::Y, 0.0);
        let (cd, g, h): (f64, f64, f64) = (0.6, 980.665, 0.4);
        let k = 2.0 / 3.0 * cd * (2.0 * g).sqrt() * w;
        let q = rate(&c[0..1], h, cd, g);
        assert!((q - k * h.powf(1.5)).abs() < 1e-9 * q);
        assert!(c[0].normal.dot(DVec3::Z) > 0.99, "{:?}", c[0].normal);
        let (e, area, dt) = (30.0, 80.0, 0.05);
        let hh = solve_head(&c[0..1], e, |h| (area * h, area), dt, cd, g);
        assert!((area * hh + dt * k * hh.powf(1.5) - e).abs() < 1e-10 * e);
        let (p, z, _) = Spread::over(&c[0..1], h).unwrap().at(0.25);
        assert!((p.x - 2.5).abs() < 1e-9 && z.abs() < 1e-12, "{p:?} {z}");
    }

    /// The point a share u of the flow leaves at has that share of the flow before it, on edges
    /// that rise, fall and start above the surface.
    #[test]
    fn a_share_of_the_flow_leaves_where_that_share_is_behind_it() {
        let h = 0.5;
        for (a, b) in [
            (DVec3::new(0.0, -0.4, 0.0), DVec3::new(3.0, 0.9, 0.0)),
            (DVec3::new(0.0, 0.8, 0.0), DVec3::new(3.0, -0.3, 1.0)),
        ] {
            let mouth = [a, b, DVec3::new(1.0, 2.0, -6.0)];
            let c = &crest(&mouth, DVec3::Y, DVec3::Y, 0.0)[0..1];
            let total = flow_integral(c, h);
            for u in [0.1, 0.5, 0.9] {
                let (p, z, _) = Spread::over(c, h).unwrap().at(u);
                assert!(z < h);
                let part = crest(&[a, p, DVec3::new(1.0, 2.0, -6.0)], DVec3::Y, DVec3::Y, 0.0);
                let before = flow_integral(&part[0..1], h);
                assert!((before - u * total).abs() < 1e-9 * total, "{u}: {before} of {total}");
            }
        }
    }

    /// The wetted rim: a level edge whole, a rising edge up to where it meets the surface
    /// (height h, a fraction h / Δz along it), an edge above the surface not at all.
    #[test]
    fn the_wetted_rim_is_the_rim_below_the_surface() {
        let mouth = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(4.0, 2.0, -4.0),
            DVec3::new(0.0, 2.0, -4.0),
        ];
        let c = crest(&mouth, DVec3::Y, DVec3::Y, 0.0);
        let h = 0.5;
        let w = wetted(&c, h);
        assert_eq!(w.len(), 3, "{w:?}");
        assert_eq!(w[0], [mouth[0], mouth[1]]);
        // Edge 1 rises 2 cm over its length: wetted for its first quarter.
        assert!((w[1][1] - (mouth[1] + (mouth[2] - mouth[1]) * 0.25)).length() < 1e-12, "{w:?}");
        // Edge 3 falls from 2 cm to 0: wetted for its last quarter.
        assert!((w[2][0] - (mouth[3] + (mouth[0] - mouth[3]) * 0.75)).length() < 1e-12 && w[2][1] == mouth[0], "{w:?}");
    }

    /// Stiff steps: the head stays in [0, e/A], the outflow never exceeds the excess, and a huge
    /// Cd lets all of it go at once (the instant spill).
    #[test]
    fn a_stiff_step_neither_overshoots_nor_holds_back_in_the_limit() {
        let mouth: Vec<DVec3> = (0..24)
            .map(|i| {
                DVec3::new(
                    (i as f64 * 0.2618).cos() * 4.0,
                    (i as f64 * 0.2618).cos() * 2.0,
                    (i as f64 * 0.2618).sin() * 4.0,
                )
            })
            .collect();
        let up = DVec3::Y;
        let f = mouth.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let c = crest(&mouth, up, up, f);
        for (e, area, dt, cd) in
            [(1e-6, 40.0, 1.0, 0.6), (100.0, 1e-3, 10.0, 0.6), (5.0, 40.0, 1e-4, 0.6), (5.0, 40.0, 1.0 / 24.0, 1e9)]
        {
            let h = solve_head(&c, e, |h| (area * h, area), dt, cd, 980.0);
            let out = e - area * h;
            assert!(h >= 0.0 && h <= e / area * (1.0 + 1e-12) && out >= -1e-12 * e, "{e} {area} {dt} {cd}: {h}");
            if cd > 1e6 {
                assert!(out > 0.998 * e, "{out} of {e}");
            }
        }
        // What stays back falls as Cd grows (the instant spill is the limit).
        let back: Vec<f64> = [1.0, 1e3, 1e6, 1e9]
            .iter()
            .map(|&cd| 40.0 * solve_head(&c, 5.0, |h| (40.0 * h, 40.0), 1.0 / 24.0, cd, 980.0))
            .collect();
        assert!(back.windows(2).all(|w| w[1] < 0.5 * w[0]), "{back:?}");
    }
}
