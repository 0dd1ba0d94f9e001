//! Swinging liquid (issue 14; the authors' follow-up to the paper): the held liquid's surface is
//! perpendicular to the effective gravity g_eff = g − a instead of world up, at once
//! (`quasi-static`) or as a damped pendulum driven by it (`swinging`). The maths and the rules
//! are in `README.md` here. Nothing here knows the world: it takes a pose track and gives the
//! acceleration of C, the surface normal it drives, and how that normal moves over a step.

use glam::DVec3;

use crate::pose::{PoseSource, PoseTrack};

/// How a vessel's free surface is oriented.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceMode {
    /// Level (the paper): perpendicular to world up.
    Level,
    /// At once perpendicular to g_eff = g − a.
    QuasiStatic,
    /// A damped pendulum driven by g_eff.
    Swinging {
        /// Its natural frequency, Hz (`None`: the first sloshing mode of the free surface).
        frequency_hz: Option<f64>,
        /// Its damping ratio ζ.
        damping: f64,
    },
}

/// The recorded-pose smoothing window by default, s: chosen on the 63 iflow demonstrations
/// (README.md here): below it the sample jitter dominates the acceleration.
pub const DEFAULT_SMOOTHING_S: f64 = 0.15;

/// The acceleration of C at time `t` (cm/s², world): the spline's second derivative for cubic
/// keys; for a recording the second derivative of a least-squares quadratic through the samples
/// within ±`smoothing`/2 s of `t` (at least the three nearest); otherwise the central second
/// difference over `dt` (linear keys: a spike at each key, as their path has a kink there).
pub fn acceleration(track: &PoseTrack, t: f64, dt: f64, smoothing: f64) -> DVec3 {
    acceleration_without(track, t, dt, smoothing, &[])
}

/// [`acceleration`] with the recorded samples `skip` (glitches, ascending) left out of the fit.
pub fn acceleration_without(track: &PoseTrack, t: f64, dt: f64, smoothing: f64, skip: &[usize]) -> DVec3 {
    if let Some(s) = &track.spline {
        return s.at(t).2;
    }
    let n = track.times.len();
    if n < 3 {
        return DVec3::ZERO;
    }
    if matches!(track.source, PoseSource::Recorded(_)) {
        if t < track.times[0] || t > track.times[n - 1] {
            return DVec3::ZERO; // held before and after the recording
        }
        let (a, b) = window(&track.times, t, smoothing, 3);
        if skip.iter().any(|&k| k >= a && k < b) {
            let (times, poses): (Vec<f64>, Vec<crate::pose::Pose>) =
                (a..b).filter(|k| skip.binary_search(k).is_err()).map(|k| (track.times[k], track.poses[k])).unzip();
            if times.len() >= 3 {
                return quadratic_fit(&times, &poses, t);
            }
        }
        return quadratic_fit(&track.times[a..b], &track.poses[a..b], t);
    }
    let c = |s: f64| track.at(s).center;
    (c(t + dt) - 2.0 * c(t) + c(t - dt)) / (dt * dt)
}

/// A glitch: a recorded sample this far (cm) off the quadratic through its neighbours within the
/// window. 3 cm: above the largest such distance among all 9 270 samples of the 63 iflow
/// demonstrations (1.9 cm; their jitter), below "a jump of centimetres in one sample".
pub const GLITCH_CM: f64 = 3.0;

/// The samples of a recorded track that jump off their neighbours' trend by more than
/// [`GLITCH_CM`]: (index, how far, cm), ascending. Each is judged against the least-squares
/// quadratic through the other samples within ±`smoothing`/2 s (at least three).
pub fn glitches(track: &PoseTrack, smoothing: f64) -> Vec<(usize, f64)> {
    if !matches!(track.source, PoseSource::Recorded(_)) || track.times.len() < 4 {
        return Vec::new();
    }
    let n = track.times.len();
    let mut out = Vec::new();
    for i in 0..n {
        let t = track.times[i];
        let (a, b) = window(&track.times, t, smoothing, 4);
        let (times, poses): (Vec<f64>, Vec<crate::pose::Pose>) =
            (a..b).filter(|&k| k != i).map(|k| (track.times[k], track.poses[k])).unzip();
        let off = track.poses[i].center.distance(quadratic_value(&times, &poses, t));
        if off > GLITCH_CM {
            out.push((i, off));
        }
    }
    out
}

/// The value at `t` of the least-squares quadratic through the centres at `times`.
fn quadratic_value(times: &[f64], poses: &[crate::pose::Pose], t: f64) -> DVec3 {
    let (m, r) = moments(times, poses, t);
    let d = det3(m);
    if d.abs() < 1e-300 {
        return poses.iter().map(|p| p.center).sum::<DVec3>() / poses.len().max(1) as f64;
    }
    let c0 = |axis: usize| {
        let col = [r[0][axis], r[1][axis], r[2][axis]];
        det3([[col[0], m[0][1], m[0][2]], [col[1], m[1][1], m[1][2]], [col[2], m[2][1], m[2][2]]]) / d
    };
    DVec3::new(c0(0), c0(1), c0(2))
}

/// The normal equations of a least-squares quadratic in τ = tᵢ − t: the matrix of Σ τ^(j+k) and
/// the right-hand sides Σ τ^k p.
fn moments(times: &[f64], poses: &[crate::pose::Pose], t: f64) -> ([[f64; 3]; 3], [DVec3; 3]) {
    let mut s = [0.0f64; 5];
    let mut r = [DVec3::ZERO; 3];
    for (ti, p) in times.iter().zip(poses) {
        let tau = ti - t;
        let mut pk = 1.0;
        for k in 0..5 {
            s[k] += pk;
            if k < 3 {
                r[k] += p.center * pk;
            }
            pk *= tau;
        }
    }
    ([[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]], r)
}

fn det3(m: [[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// The samples (`times[a..b]`) within ±`smoothing`/2 s of `t`, widened to the nearest ones until
/// there are at least `least` (of at least as many samples).
fn window(times: &[f64], t: f64, smoothing: f64, least: usize) -> (usize, usize) {
    let n = times.len();
    let (lo, hi) = (t - 0.5 * smoothing, t + 0.5 * smoothing);
    let mut a = times.partition_point(|&s| s < lo);
    let mut b = times.partition_point(|&s| s <= hi);
    while b - a < least {
        if a > 0 && (b >= n || t - times[a - 1] <= times[b] - t) {
            a -= 1;
        } else {
            b += 1;
        }
    }
    (a, b)
}

/// Twice the quadratic coefficient of the least-squares quadratic through the centres at `times`
/// (about `t`): the acceleration.
fn quadratic_fit(times: &[f64], poses: &[crate::pose::Pose], t: f64) -> DVec3 {
    // Solve the normal equations for c₂ (Cramer's rule).
    let (m, r) = moments(times, poses, t);
    let d = det3(m);
    if d.abs() < 1e-300 {
        return DVec3::ZERO;
    }
    let c2 = |axis: usize| {
        let col = [r[0][axis], r[1][axis], r[2][axis]];
        det3([[m[0][0], m[0][1], col[0]], [m[1][0], m[1][1], col[1]], [m[2][0], m[2][1], col[2]]]) / d
    };
    2.0 * DVec3::new(c2(0), c2(1), c2(2))
}

/// The surface normal g_eff drives: −g_eff/|g_eff| with g_eff = −g ŷ − a; `None` in free fall
/// (|g_eff| below 10⁻⁶ g), where the liquid keeps its last normal.
pub fn target(a: DVec3, g: f64) -> Option<DVec3> {
    let up = DVec3::new(a.x, g + a.y, a.z);
    (up.length() > 1e-6 * g.abs().max(f64::MIN_POSITIVE)).then(|| up.normalize())
}

/// The first sloshing mode of a free surface of area `area` (cm²) over a depth `depth` (cm),
/// as for an upright cylinder of the same area: ω² = (g·1.841/R)·tanh(1.841·h/R), R = √(A/π).
/// Returns ω, rad/s (`None` without a surface).
pub fn sloshing_omega(area: f64, depth: f64, g: f64) -> Option<f64> {
    if !(area > 0.0 && depth > 0.0) {
        return None;
    }
    let r = (area / std::f64::consts::PI).sqrt();
    Some((g * 1.841 / r * (1.841 * depth / r).tanh()).sqrt())
}

/// The normal of a swinging surface and its rate (world, unit and tangent), one step of `dt` s
/// toward `target` with natural frequency `omega` (rad/s) and damping ratio `zeta`: n̈ =
/// −ω²(n − n*) − 2ζω ṅ, semi-implicit Euler in substeps of at most 0.05/ω, n kept unit and ṅ
/// tangent to it.
pub fn swing(normal: DVec3, rate: DVec3, target: DVec3, omega: f64, zeta: f64, dt: f64) -> (DVec3, DVec3) {
    let steps = ((omega * dt / 0.05).ceil() as usize).clamp(1, 10_000);
    let h = dt / steps as f64;
    let (mut n, mut v) = (normal, rate);
    for _ in 0..steps {
        v += h * (-omega * omega * (n - target) - 2.0 * zeta * omega * v);
        n = (n + h * v).normalize();
        v -= v.dot(n) * n;
    }
    (n, v)
}
