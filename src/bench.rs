//! Benchmarks as plain data: each returns medians measured in the same run as its baseline.

use std::hint::black_box;
use std::time::Instant;

use crate::pose::Tilt;
use crate::rng::SplitMix64;
use crate::vessel::Vessel;

/// How long to measure: batches × calls per batch.
#[derive(Clone, Copy, Debug)]
pub struct Effort {
    /// Timed batches; the median over them is reported.
    pub batches: usize,
    /// Calls per batch (each on a different fixed-seed sample).
    pub calls: usize,
}

impl Effort {
    /// The default: 31 batches of 2 000 calls.
    pub const FULL: Effort = Effort { batches: 31, calls: 2000 };
    /// A quick pass for smoke tests: 5 batches of 200 calls.
    pub const QUICK: Effort = Effort { batches: 5, calls: 200 };
}

/// Exact vessel-function speed on one vessel (ns are medians over batches).
#[derive(Clone, Debug, serde::Serialize)]
pub struct GeometryBench {
    /// Vessel name.
    pub vessel: String,
    /// Triangles of the cavity hull.
    pub triangles: usize,
    /// Planar faces of the cavity hull.
    pub faces: usize,
    /// v(θ, φ, H) at a new tilt per call (tilt set-up included), ns.
    pub v_ns: f64,
    /// v(H) at a tilt already set up (one clipping pass), ns.
    pub v_same_tilt_ns: f64,
    /// Baseline: one pass over the same triangles summing whole tetrahedra (no clipping), ns.
    pub baseline_ns: f64,
    /// `v_same_tilt_ns / baseline_ns`.
    pub v_vs_baseline: f64,
    /// h(V) warm-started from a level 1% of r away, ns.
    pub h_warm_ns: f64,
    /// Mean v evaluations per warm-started h.
    pub h_warm_evaluations: f64,
    /// Mean v evaluations per h started cold (mid-height).
    pub h_cold_evaluations: f64,
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn time_batches(effort: Effort, mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut per_call = Vec::with_capacity(effort.batches);
    for _ in 0..effort.batches {
        let start = Instant::now();
        let mut acc = 0.0;
        for i in 0..effort.calls {
            acc += f(i);
        }
        black_box(acc);
        per_call.push(start.elapsed().as_nanos() as f64 / effort.calls as f64);
    }
    median(per_call)
}

/// Measure the exact functions on `vessel` with fixed-seed tilts (|θ|, |φ| ≤ 60°) and levels.
pub fn geometry(vessel: &Vessel, effort: Effort) -> GeometryBench {
    let mut rng = SplitMix64::new(2);
    let samples: Vec<(Tilt, f64, f64)> = (0..effort.calls)
        .map(|_| {
            let tilt = Tilt::from_degrees(rng.range(-60.0, 60.0), rng.range(-60.0, 60.0));
            let at = vessel.at(tilt);
            let h = rng.range(at.bottom(), at.overflow_height());
            (tilt, h, at.volume(h))
        })
        .collect();
    let views: Vec<_> = samples.iter().map(|s| vessel.at(s.0)).collect();
    let v_ns = time_batches(effort, |i| vessel.at(samples[i].0).volume(black_box(samples[i].1)));
    let v_same_tilt_ns = time_batches(effort, |i| views[i].volume(black_box(samples[i].1)));
    let cavity = &vessel.cavity;
    let baseline_ns = time_batches(effort, |i| {
        let o = black_box(samples[i].1) * views[i].up();
        let mut six = 0.0;
        for t in &cavity.triangles {
            let [a, b, c] = t.map(|k| cavity.vertices[k as usize] - o);
            six += a.dot(b.cross(c));
        }
        six
    });
    let nearby = 0.01 * vessel.radius;
    let h_warm_ns =
        time_batches(effort, |i| views[i].height_near(black_box(samples[i].2), Some(samples[i].1 + nearby)).height);
    let evals = |guess: &dyn Fn(usize) -> Option<f64>| {
        let total: u32 = (0..samples.len()).map(|i| views[i].height_near(samples[i].2, guess(i)).evaluations).sum();
        total as f64 / samples.len() as f64
    };
    GeometryBench {
        vessel: vessel.name.clone(),
        triangles: cavity.triangles.len(),
        faces: vessel.faces,
        v_ns,
        v_same_tilt_ns,
        baseline_ns,
        v_vs_baseline: v_same_tilt_ns / baseline_ns,
        h_warm_ns,
        h_warm_evaluations: evals(&|i| Some(samples[i].1 + nearby)),
        h_cold_evaluations: evals(&|_| None),
    }
}
