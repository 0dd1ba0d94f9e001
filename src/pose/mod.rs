//! A vessel's pose over time: its centre C and orientation ([`Pose`]), and the stream of them
//! that drives a session ([`PoseTrack`]: keyframes, sensor samples, or one fixed pose).
//! Orientation conventions (tilt θ, φ and heading ψ) are in [`crate::tilt`].

pub mod spline;

use std::path::PathBuf;

use glam::{DQuat, DVec3};

/// A vessel's pose: centre C (world, cm) and orientation (vessel frame → world axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// C in the world, cm.
    pub center: DVec3,
    /// Rotation from the vessel frame to world-aligned axes.
    pub rotation: DQuat,
}

impl Pose {
    /// World position of a vessel-frame point, cm.
    pub fn to_world(&self, local: DVec3) -> DVec3 {
        self.center + self.rotation * local
    }

    /// Vessel-frame position of a world point, cm.
    pub fn to_local(&self, world: DVec3) -> DVec3 {
        self.rotation.inverse() * (world - self.center)
    }
}

/// Where a pose stream comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum PoseSource {
    /// One pose for the whole session.
    Fixed,
    /// Keyframes in the session file.
    Scripted,
    /// Sensor samples from a CSV file.
    Recorded(PathBuf),
}

/// A pose stream: samples at increasing times (s), interpolated (centre linearly, orientation by
/// slerp) and held before the first and after the last.
#[derive(Clone, Debug)]
pub struct PoseTrack {
    /// Sample times, s, strictly increasing.
    pub times: Vec<f64>,
    /// Poses at those times.
    pub poses: Vec<Pose>,
    /// Where the samples came from.
    pub source: PoseSource,
    /// Scripted keys with `"interpolation": "cubic"`: the centre follows this spline.
    pub spline: Option<std::sync::Arc<spline::Spline>>,
}

impl PoseTrack {
    /// The pose at time `t` (s).
    pub fn at(&self, t: f64) -> Pose {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.poses[0];
        }
        if t >= self.times[n - 1] {
            return self.poses[n - 1];
        }
        let k = self.times.partition_point(|&s| s <= t); // times[k-1] <= t < times[k]
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let u = (t - t0) / (t1 - t0);
        let (a, b) = (self.poses[k - 1], self.poses[k]);
        let center = match &self.spline {
            Some(s) => s.at(t).0,
            None => a.center.lerp(b.center, u),
        };
        Pose { center, rotation: a.rotation.slerp(b.rotation, u).normalize() }
    }
}
