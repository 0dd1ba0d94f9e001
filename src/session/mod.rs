//! Pose sessions: a scene (vessels, faucets, constants) and the pose stream that drives it.
//!
//! A session file is validated into these types by [`file::load`]; the simulation only reads them.

pub mod expect;
pub mod file;

use std::path::PathBuf;

use glam::DVec3;

use crate::pose::PoseTrack;
use crate::vessel::Vessel;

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
