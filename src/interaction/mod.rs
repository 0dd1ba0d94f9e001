//! How liquid and vessels interact: catching particles (Eq. 5) and the uphold level (Eq. 7–10).
//! Flow-in, skim and spill (Eq. 11–17) are applied in [`crate::simulation`], which owns the state.

pub mod uphold;

use glam::DVec3;

use crate::session::Pose;
use crate::vessel::Vessel;

/// A vessel's motion over one step, for catch tests: poses at both ends and a cheap cull.
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    p0: Pose,
    p1: Pose,
    /// Movement of C over the step, cm.
    shift: DVec3,
    /// Rotation angle over the step, rad.
    turn: f64,
    radius: f64,
    /// Squared distance from C₁ beyond which no particle path of the step can reach the vessel, cm².
    cull_sq: f64,
}

impl Sweep {
    /// The sweep of `vessel` from pose `p0` to `p1`, for particles that move at most `max_move` cm.
    pub fn new(vessel: &Vessel, p0: Pose, p1: Pose, max_move: f64) -> Sweep {
        let turn = 2.0 * rotation_between(p0.rotation, p1.rotation).w.clamp(-1.0, 1.0).acos();
        let shift = p1.center - p0.center;
        let r = vessel.radius * (1.0 + 1e-9);
        // |l₁ − l₀| ≤ (1 + turn)(max_move + |ΔC|) + turn·|x₁ − C₁|, so beyond this no path comes within r.
        let cull_sq = if turn < 0.5 {
            ((r + (1.0 + turn) * (max_move + shift.length())) / (1.0 - turn)).powi(2)
        } else {
            f64::INFINITY
        };
        Sweep { p0, p1, shift, turn, radius: vessel.radius, cull_sq }
    }

    /// Whether no path ending at `x1` this step can reach the vessel (one squared distance).
    pub fn out_of_reach(&self, x1: DVec3) -> bool {
        (x1 - self.p1.center).length_squared() > self.cull_sq
    }

    /// Whether a particle moving from `x0` to `x1` (world) over the step ends in the vessel:
    /// inside its cavity at the end (liquid never leaks through a wall), or through its mouth
    /// polygon on the way, both ends taken in the vessel's frame at their own times.
    pub fn catches(&self, vessel: &Vessel, x0: DVec3, x1: DVec3) -> bool {
        let r = self.radius;
        // Cull in world space: in the vessel frame the path is the segment l₀→l₁ with
        // |l₁| = |x₁ − C₁| and |l₁ − l₀| ≤ |Δx − ΔC| + turn·|x₀ − C₀|; it must come within r of C.
        let d1 = (x1 - self.p1.center).length();
        let reach = ((x1 - x0) - self.shift).length() + self.turn * (x0 - self.p0.center).length();
        if d1 - reach > r * (1.0 + 1e-9) {
            return false;
        }
        let slack = 1e-9 * r;
        let l1 = self.p1.to_local(x1);
        if d1 <= r * (1.0 + 1e-9) && vessel.cavity_contains(l1, slack) {
            return true;
        }
        let l0 = self.p0.to_local(x0);
        let (n, off) = (vessel.mouth_normal, vessel.mouth_offset());
        let (s0, s1) = (n.dot(l0) - off, n.dot(l1) - off);
        if !(s0 > 0.0 && s1 <= 0.0) {
            return false;
        }
        let hit = l0 + (l1 - l0) * (s0 / (s0 - s1));
        vessel.mouth_contains(hit)
    }
}

/// The shortest rotation (world frame, w ≥ 0) that turns orientation `from` into `to`.
fn rotation_between(from: glam::DQuat, to: glam::DQuat) -> glam::DQuat {
    let dq = (to * from.inverse()).normalize();
    if dq.w < 0.0 { -dq } else { dq }
}

/// Angular velocity (world, rad/s) that turns `from` into `to` in `dt` s.
pub fn angular_velocity(from: glam::DQuat, to: glam::DQuat, dt: f64) -> DVec3 {
    let (axis, angle) = rotation_between(from, to).to_axis_angle();
    if angle.abs() < 1e-15 { DVec3::ZERO } else { axis * (angle / dt) }
}
