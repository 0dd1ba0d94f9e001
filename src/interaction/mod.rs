//! How liquid and vessels interact: catching particles (Eq. 5), interference (Eq. 7, [`dip`]),
//! the uphold level (Eq. 9–10, [`uphold`]), flow-in and skim (Eq. 11–15, [`flow_in`]). Spill
//! (Eq. 16–17) is a stage of the step ([`crate::simulation`]), which owns the particles.

pub mod broad;
pub mod dip;
pub mod flow_in;
pub mod uphold;
pub mod weir;

use glam::DVec3;

use crate::pose::Pose;
use crate::vessel::Vessel;

/// A vessel's motion over one step, for catch tests: poses at both ends and a cheap cull.
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    p0: Pose,
    p1: Pose,
    /// Rotation angle over the step, rad.
    turn: f64,
    radius: f64,
    /// Squared distance from C₁ beyond which no particle path of the step can reach the vessel, cm².
    cull_sq: f64,
    /// World box (min, max) holding the vessel's outer hull all along the step, grown by how far
    /// a path can move: a path ending outside it cannot reach the vessel.
    cull_box: [DVec3; 2],
    /// World box holding the vessel's outer hull all along the step (the cull box without the
    /// particles' move): a path whose own box misses it cannot reach the vessel.
    hull_box: [DVec3; 2],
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
        // The box of the hull's bounding-box corners at both ends, grown by how far a corner can
        // bulge out of it while turning (≤ its distance from C times the turn) and by the path.
        let [lo, hi] = vessel.bounds;
        let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for p in [p0, p1] {
            for k in 0..8 {
                let c = DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                let w = p.to_world(c);
                min = min.min(w);
                max = max.max(w);
            }
        }
        let corner = lo.abs().max(hi.abs()).length();
        let grow = DVec3::splat(max_move + turn * corner + 1e-9 * r);
        let bulge = DVec3::splat(turn * corner + 1e-9 * r);
        Sweep {
            p0,
            p1,
            turn,
            radius: vessel.radius,
            cull_sq,
            cull_box: [min - grow, max + grow],
            hull_box: [min - bulge, max + bulge],
        }
    }

    /// The box holding the vessel all along the step ([`broad`]).
    pub fn hull_box(&self) -> [DVec3; 2] {
        self.hull_box
    }

    /// Whether no path ending at `x1` this step can reach the vessel (a box and a squared distance).
    pub fn out_of_reach(&self, x1: DVec3) -> bool {
        let [lo, hi] = self.cull_box;
        x1.cmplt(lo).any() || x1.cmpgt(hi).any() || (x1 - self.p1.center).length_squared() > self.cull_sq
    }

    /// The vessel's pose at fraction `u` of the step (centre linear, orientation by slerp).
    fn pose_at(&self, u: f64) -> Pose {
        Pose { center: self.p0.center.lerp(self.p1.center, u), rotation: self.p0.rotation.slerp(self.p1.rotation, u) }
    }

    /// Whether a particle that is at `x0` with velocity `v0` (world) at fraction `from` of the step
    /// (0: its start; later for one emitted during it) and moves ballistically (gravity `g` cm/s²
    /// along −y, step `dt` s) to `x1` at the step's end ends in the vessel: inside its cavity at
    /// the end (liquid never leaks through a wall), or through its mouth polygon on the way. The
    /// crossing is solved on the parabola against the mouth plane moving with the vessel, in
    /// pieces of at most 0.02 rad of the vessel's turn, so a long step does not tunnel. Also
    /// returns where, in the vessel frame: the crossing point, or the end point inside.
    #[allow(clippy::too_many_arguments)]
    pub fn catches(
        &self,
        vessel: &Vessel,
        x0: DVec3,
        v0: DVec3,
        x1: DVec3,
        from: f64,
        dt: f64,
        g: f64,
    ) -> Option<(Catch, DVec3)> {
        let r = self.radius;
        let start = if from > 0.0 { self.pose_at(from) } else { self.p0 };
        let turn = self.turn * (1.0 - from);
        // Cull in world space: in the vessel frame the path stays within |Δx − ΔC| + turn·|x₀ − C₀|
        // plus its sag (g·τ²/8) of the chord; it must come within r of C.
        let d1 = (x1 - self.p1.center).length();
        let tau = (1.0 - from) * dt;
        let reach = ((x1 - x0) - (self.p1.center - start.center)).length()
            + turn * (x0 - start.center).length()
            + 0.125 * g.abs() * tau * tau;
        if d1 - reach > r * (1.0 + 1e-9) {
            return None;
        }
        let (n, off) = (vessel.mouth_normal, vessel.mouth_offset());
        let pieces = ((turn / 0.02).ceil() as usize).clamp(1, 64);
        for m in 0..pieces {
            let (ua, ub) =
                (from + (1.0 - from) * m as f64 / pieces as f64, from + (1.0 - from) * (m + 1) as f64 / pieces as f64);
            let (pa, pb) = (self.pose_at(ua), self.pose_at(ub));
            let rot = self.pose_at(0.5 * (ua + ub)).rotation;
            let nw = rot * n;
            let (ta, span) = ((ua - from) * dt, (ub - ua) * dt);
            let xa = x0 + v0 * ta - DVec3::Y * (0.5 * g * ta * ta);
            let va = v0 - DVec3::Y * (g * ta);
            let w = if span > 0.0 { (pb.center - pa.center) / span } else { DVec3::ZERO };
            // f(t) = n·(x(t) − C(t)) − offset = a t² + b t + c over the piece; find where it first
            // falls through 0 (from outside the mouth plane to inside).
            let (a, b, c) = (-0.5 * g * nw.y, nw.dot(va - w), nw.dot(xa - pa.center) - off);
            let Some(t) = first_entry(a, b, c, span) else { continue };
            let x = xa + va * t - DVec3::Y * (0.5 * g * t * t);
            let hit = rot.inverse() * (x - (pa.center + w * t));
            if vessel.mouth_contains(hit) {
                return Some((Catch::Mouth, hit));
            }
        }
        let slack = 1e-9 * r;
        if d1 <= r * (1.0 + 1e-9) {
            let local = self.p1.to_local(x1);
            if vessel.cavity_contains(local, slack) {
                return Some((Catch::Inside, local));
            }
        }
        None
    }
}

/// How a particle was caught.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Catch {
    /// It fell through the mouth polygon (Eq. 5).
    Mouth,
    /// It ended the step inside the cavity without crossing the mouth: a moving wall swept it in
    /// (or it was emitted inside).
    Inside,
}

/// The first t in (0, `span`] where a t² + b t + c falls through zero (its slope there < 0).
fn first_entry(a: f64, b: f64, c: f64, span: f64) -> Option<f64> {
    let mut roots = [f64::NAN; 2];
    if a.abs() <= 1e-300 || (a * span * span).abs() <= 1e-14 * (b * span).abs().max(c.abs()) {
        if b != 0.0 {
            roots[0] = -c / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q != 0.0 {
            roots = [q / a, c / q];
        } else {
            roots = [0.0, -b / a];
        }
        if roots[0] > roots[1] {
            roots.swap(0, 1);
        }
    }
    roots.into_iter().find(|&t| t > 0.0 && t <= span && 2.0 * a * t + b < 0.0)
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
