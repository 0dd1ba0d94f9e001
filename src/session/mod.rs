//! Pose sessions: a scene (vessels, faucets, constants) and the pose stream that drives it.
//!
//! A session file is validated into these types by [`file::load`]; the simulation only reads them.

pub mod bundle;
pub mod expect;
pub mod file;
pub mod spline;

use std::path::PathBuf;

use glam::{DQuat, DVec3};

use crate::vessel::Vessel;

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

/// One vessel of a session.
#[derive(Clone, Debug)]
pub struct SessionVessel {
    /// Its id in the session (unique).
    pub id: String,
    /// The shape file it was loaded from.
    pub shape: PathBuf,
    /// The validated shape, shared by every vessel of the session loaded from the same file (a
    /// bar of identical glasses keeps one copy of the geometry, hot in cache).
    pub vessel: std::sync::Arc<Vessel>,
    /// Liquid it holds at t = 0, cc.
    pub volume: f64,
    /// Its pose over time.
    pub track: PoseTrack,
    /// How its free surface is oriented (level by default, as in the paper).
    pub surface: crate::swing::SurfaceMode,
    /// The smoothing window for the acceleration of a recorded pose stream, s.
    pub smoothing_s: f64,
    /// How liquid above its overflow point leaves (the paper's instant spill by default).
    pub outflow: crate::interaction::weir::Outflow,
}

/// A faucet: emits liquid as particles at a fixed point.
#[derive(Clone, Debug, PartialEq)]
pub struct Faucet {
    /// Its id in the session.
    pub id: String,
    /// Where particles start, world cm.
    pub position: DVec3,
    /// Their initial velocity, cm/s.
    pub velocity: DVec3,
    /// Flow, cc/s.
    pub rate: f64,
    /// When it opens, s.
    pub start: f64,
    /// When it closes, s.
    pub stop: f64,
}

/// A validated session.
#[derive(Clone, Debug)]
pub struct Session {
    /// Its name.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Frames per second; the step is 1/frame_rate s.
    pub frame_rate: f64,
    /// Number of steps to run.
    pub frames: u64,
    /// N: particles per cc.
    pub exchange_rate: f64,
    /// Gravity along −y, cm/s².
    pub gravity: f64,
    /// Particles below this world height are drained, cm.
    pub drain_height: f64,
    /// The vessels.
    pub vessels: Vec<SessionVessel>,
    /// The faucets.
    pub faucets: Vec<Faucet>,
    /// Its own checks on what its recording shows (`"expect"`, run by `decant test`).
    pub expect: Vec<expect::Expectation>,
    /// What loading its vessel files found (a concave mesh cut into slabs or replaced by its
    /// hull), each line naming the vessel.
    pub warnings: Vec<String>,
}

impl Session {
    /// The time step, s.
    pub fn dt(&self) -> f64 {
        1.0 / self.frame_rate
    }

    /// The same scene scaled by `lambda` in length with the same timing: lengths and gravity × λ,
    /// volumes and flows × λ³, particles per cc ÷ λ³ (so every particle count is unchanged).
    pub fn scaled(&self, lambda: f64) -> Session {
        let l3 = lambda.powi(3);
        let mut s = self.clone();
        s.name = format!("{} ×{lambda:e}", self.name);
        s.gravity *= lambda;
        s.drain_height *= lambda;
        s.exchange_rate /= l3;
        // Scaled once per shape, so vessels that shared one still do.
        let mut scaled: Vec<(*const Vessel, std::sync::Arc<Vessel>)> = Vec::new();
        for v in &mut s.vessels {
            let key = std::sync::Arc::as_ptr(&v.vessel);
            v.vessel = match scaled.iter().find(|(k, _)| *k == key) {
                Some((_, done)) => done.clone(),
                None => {
                    let done = std::sync::Arc::new(v.vessel.scaled(lambda));
                    scaled.push((key, done.clone()));
                    done
                }
            };
            v.volume *= l3;
            for p in &mut v.track.poses {
                p.center *= lambda;
            }
        }
        for f in &mut s.faucets {
            f.position *= lambda;
            f.velocity *= lambda;
            f.rate *= l3;
        }
        s
    }
}
