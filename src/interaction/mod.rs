//! How liquid and vessels interact: catching particles (Eq. 5) and the uphold level (Eq. 7–10).
//! Flow-in, skim and spill (Eq. 11–17) are applied in [`crate::simulation`], which owns the state.

pub mod uphold;

use glam::DVec3;

use crate::session::Pose;
use crate::vessel::Vessel;

/// Whether a particle moving from `x0` (at pose `p0`) to `x1` (at pose `p1`) ends in `vessel`:
/// inside its cavity at the end (liquid never leaks through a wall), or through its mouth polygon
/// on the way, both ends taken in the vessel's frame at their own times.
pub fn catches(vessel: &Vessel, p0: &Pose, p1: &Pose, x0: DVec3, x1: DVec3) -> bool {
    let r = vessel.radius;
    let l1 = p1.to_local(x1);
    let slack = 1e-9 * r;
    if l1.length_squared() <= r * r * (1.0 + 1e-9) && vessel.cavity_contains(l1, slack) {
        return true;
    }
    let l0 = p0.to_local(x0);
    // Cull: the segment must come within r of C.
    let d = l1 - l0;
    let t = if d.length_squared() > 0.0 { (-l0.dot(d) / d.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    if (l0 + d * t).length_squared() > r * r * (1.0 + 1e-9) {
        return false;
    }
    let (n, off) = (vessel.mouth_normal, vessel.mouth_offset());
    let (s0, s1) = (n.dot(l0) - off, n.dot(l1) - off);
    if !(s0 > 0.0 && s1 <= 0.0) {
        return false;
    }
    let hit = l0 + d * (s0 / (s0 - s1));
    vessel.mouth_contains(hit)
}

/// Angular velocity (world, rad/s) that turns `from` into `to` in `dt` s.
pub fn angular_velocity(from: glam::DQuat, to: glam::DQuat, dt: f64) -> DVec3 {
    let mut dq = to * from.inverse();
    if dq.w < 0.0 {
        dq = -dq;
    }
    let (axis, angle) = dq.normalize().to_axis_angle();
    if angle.abs() < 1e-15 { DVec3::ZERO } else { axis * (angle / dt) }
}
