//! The uphold level (Eq. 10): vessels dipped into a container's liquid raise its surface.
//!
//! Solved as the one monotone equation it is, for the surface height s (world, cm):
//! `F(s) = v₂(s − C₂y) − Σᵢ v⁺ᵢ(s − Cᵢy) − V₂ = 0`, with `F′ = A₂ − Σ A⁺ᵢ` (the free surface).
//! The paper's fixed-point iteration (Eq. 18) is kept for comparison.

use crate::tables::View;

/// Which uphold solver runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Bracketed Newton on F(s): cannot diverge, a few iterations even when stiff.
    Newton,
    /// The paper's Eq. 18: H ← h₂(V₂ + Σ v⁺ᵢ(C₂y + H − Cᵢy)).
    FixedPoint,
}

/// One iterate of a solve: surface height (world, cm), residual F(s) (cc), step taken (cm).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Iterate {
    /// Surface height tried, world cm.
    pub surface: f64,
    /// F(s) there, cc: 0 at the answer.
    pub residual: f64,
    /// The step to the next iterate, cm (0 on the last).
    pub step: f64,
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// Converged inside the container.
    Converged,
    /// The surface reaches the container's overflow point: it spills.
    Overflows,
    /// Some dipped vessel's cross-section exceeds the container's free surface (F′ < 0).
    DoesNotFit,
    /// Ran out of iterations.
    NotConverged,
}

/// A solved uphold: the surface, what it cost, and every iterate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Solve {
    /// Which method ran.
    pub method: Method,
    /// Final surface height, world cm.
    pub surface: f64,
    /// Displaced volume Σ v⁺ᵢ at that surface, cc.
    pub displaced: f64,
    /// How it ended.
    pub ending: Ending,
    /// Every iterate, in order.
    pub iterates: Vec<Iterate>,
}

/// A vessel dipped into the container: its functions at its tilt and its centre height (world, cm).
pub struct Dipped<'a, 'v> {
    /// The dipped vessel at its current tilt.
    pub at: &'a View<'v>,
    /// Its C's world height, cm.
    pub center_y: f64,
}

/// Most iterations the fixed-point method may take before it is reported as not converged.
pub const FIXED_POINT_LIMIT: usize = 200_000;

fn displaced(dips: &[Dipped], s: f64) -> (f64, f64) {
    dips.iter().fold((0.0, 0.0), |(v, a), d| {
        let (dv, da) = d.at.outer_volume_and_area(s - d.center_y);
        (v + dv, a + da)
    })
}

/// Solve for the surface of `volume` cc in `container` (C at height `center_y`) with `dips` in it.
pub fn solve(
    method: Method,
    container: &View,
    center_y: f64,
    volume: f64,
    dips: &[Dipped],
    radius: f64,
    guess: Option<f64>,
) -> Solve {
    match method {
        Method::Newton => newton(container, center_y, volume, dips, radius, guess),
        Method::FixedPoint => fixed_point(container, center_y, volume, dips, radius),
    }
}

fn newton(container: &View, cy: f64, volume: f64, dips: &[Dipped], r: f64, guess: Option<f64>) -> Solve {
    let f = |s: f64| {
        let (v2, a2) = container.volume_and_area(s - cy);
        let (u, au) = displaced(dips, s);
        (v2 - u - volume, a2 - au, u, au > a2)
    };
    let tol_v = 1e-12 * volume.max(1e-6 * r * r * r);
    let tol_s = 8.0 * f64::EPSILON * r.max(cy.abs());
    let mut iterates = Vec::new();
    let mut lo = cy + container.height(volume);
    let hi_top = cy + container.overflow_height();
    let mut hi = hi_top;
    let (f_hi, _, u_hi, _) = f(hi);
    if f_hi <= 0.0 {
        iterates.push(Iterate { surface: hi, residual: f_hi, step: 0.0 });
        return Solve { method: Method::Newton, surface: hi, displaced: u_hi, ending: Ending::Overflows, iterates };
    }
    let mut s = guess.filter(|g| *g > lo && *g < hi).unwrap_or(lo);
    // A warm start far from the answer (a dipped vessel just lifted out) can send Newton out of
    // the bracket: then restart once from the undisturbed level, a lower bound, before bisecting.
    let mut restarted = s == lo;
    for _ in 0..100 {
        let (res, slope, u, misfit) = f(s);
        let done = |ending, iterates| Solve { method: Method::Newton, surface: s, displaced: u, ending, iterates };
        if res.abs() <= tol_v {
            iterates.push(Iterate { surface: s, residual: res, step: 0.0 });
            return done(Ending::Converged, iterates);
        }
        if misfit {
            iterates.push(Iterate { surface: s, residual: res, step: 0.0 });
            return done(Ending::DoesNotFit, iterates);
        }
        if res < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let mut next = s - res / slope;
        if !(slope > 0.0 && next > lo && next < hi) {
            next = if restarted || lo >= s { 0.5 * (lo + hi) } else { lo };
            restarted = true;
        }
        iterates.push(Iterate { surface: s, residual: res, step: next - s });
        if (next - s).abs() <= tol_s || hi - lo <= tol_s {
            let (res, _, u, _) = f(next);
            iterates.push(Iterate { surface: next, residual: res, step: 0.0 });
            return Solve { method: Method::Newton, surface: next, displaced: u, ending: Ending::Converged, iterates };
        }
        s = next;
    }
    let (_, _, u, _) = f(s);
    Solve { method: Method::Newton, surface: s, displaced: u, ending: Ending::NotConverged, iterates }
}

fn fixed_point(container: &View, cy: f64, volume: f64, dips: &[Dipped], r: f64) -> Solve {
    let top = container.overflow_height();
    let mut h = container.height(volume);
    let mut iterates = Vec::new();
    for _ in 0..FIXED_POINT_LIMIT {
        let (u, _) = displaced(dips, cy + h);
        let next = container.height_near(volume + u, Some(h)).height;
        let residual = container.volume(h) - u - volume;
        iterates.push(Iterate { surface: cy + h, residual, step: next - h });
        if (next - h).abs() <= 1e-12 * r {
            let (u, _) = displaced(dips, cy + next);
            let ending =
                if next >= top && volume + u >= container.max_volume() { Ending::Overflows } else { Ending::Converged };
            return Solve { method: Method::FixedPoint, surface: cy + next, displaced: u, ending, iterates };
        }
        h = next;
    }
    let (u, _) = displaced(dips, cy + h);
    Solve { method: Method::FixedPoint, surface: cy + h, displaced: u, ending: Ending::NotConverged, iterates }
}
