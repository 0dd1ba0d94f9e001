//! Orientation conventions of the paper: tilt (θ, φ) and heading ψ.
//!
//! A vessel's pose is its centre C (world, cm) and a rotation `R = Ry(ψ)·Rz(θ)·Rx(φ)` about
//! world-aligned axes through C, so that `world = C + R·local`. Internally orientation is a
//! quaternion; (θ, φ, ψ) in degrees is the file, command-line and table convention.

use glam::{DQuat, DVec3};

/// World "up" (+y), in world coordinates.
pub const UP: DVec3 = DVec3::Y;

/// Tilt of a vessel: θ about world z and φ about world x, radians.
///
/// Heights inside a vessel depend only on the tilt, never on ψ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tilt {
    /// θ, radians: rotation about world z (applied after φ).
    pub theta: f64,
    /// φ, radians: rotation about world x (applied first).
    pub phi: f64,
}

impl Tilt {
    /// Tilt from θ and φ in degrees.
    pub fn from_degrees(theta_deg: f64, phi_deg: f64) -> Self {
        Self { theta: theta_deg.to_radians(), phi: phi_deg.to_radians() }
    }

    /// World up seen in the vessel frame (unit vector): `n = Rᵀ·ŷ = (sin θ, cos θ cos φ, −cos θ sin φ)`.
    pub fn up_in_vessel(self) -> DVec3 {
        let (st, ct) = self.theta.sin_cos();
        let (sp, cp) = self.phi.sin_cos();
        DVec3::new(st, ct * cp, -ct * sp)
    }

    /// The tilt whose up vector (vessel frame) is `n` (normalised here); θ ∈ [−90°, 90°], φ ∈ (−180°, 180°].
    pub fn from_up_in_vessel(n: DVec3) -> Self {
        let n = n / n.length();
        Self { theta: n.x.clamp(-1.0, 1.0).asin(), phi: (-n.z).atan2(n.y) }
    }
}

/// Rotation `R = Ry(ψ)·Rz(θ)·Rx(φ)` (vessel frame → world-aligned axes) from angles in radians.
pub fn rotation(tilt: Tilt, psi: f64) -> DQuat {
    DQuat::from_rotation_y(psi) * DQuat::from_rotation_z(tilt.theta) * DQuat::from_rotation_x(tilt.phi)
}

/// World up seen in the vessel frame for any orientation `q` (vessel → world): `q⁻¹·ŷ`.
pub fn up_in_vessel(q: DQuat) -> DVec3 {
    q.inverse() * UP
}

/// Decompose an orientation into (tilt, ψ in radians) with `q = Ry(ψ)·Rz(θ)·Rx(φ)`.
///
/// At the chart's poles (θ = ±90°) φ is taken from the up vector and ψ absorbs the rest.
pub fn angles(q: DQuat) -> (Tilt, f64) {
    let tilt = Tilt::from_up_in_vessel(up_in_vessel(q));
    // Ry(ψ) = q · (Rz(θ)·Rx(φ))⁻¹; read ψ from where it sends x.
    let rest = q * (DQuat::from_rotation_z(tilt.theta) * DQuat::from_rotation_x(tilt.phi)).inverse();
    let x = rest * DVec3::X;
    (tilt, (-x.z).atan2(x.x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_vector_matches_the_rotation() {
        for &(t, p, s) in &[(0.0, 0.0, 0.0), (20.0, 0.0, 0.0), (10.0, -35.0, 70.0), (-80.0, 170.0, -20.0)] {
            let tilt = Tilt::from_degrees(t, p);
            let q = rotation(tilt, f64::to_radians(s));
            let n = up_in_vessel(q);
            assert!((n - tilt.up_in_vessel()).length() < 1e-15, "{t} {p} {s}");
        }
    }

    #[test]
    fn angles_round_trip() {
        for &(t, p, s) in &[(0.0, 0.0, 0.0), (20.0, 10.0, 30.0), (-45.0, -170.0, 120.0), (89.0, 60.0, -150.0)] {
            let q = rotation(Tilt::from_degrees(t, p), f64::to_radians(s));
            let (tilt, psi) = angles(q);
            assert!((tilt.theta.to_degrees() - t).abs() < 1e-9);
            assert!((tilt.phi.to_degrees() - p).abs() < 1e-9);
            assert!((psi.to_degrees() - s).abs() < 1e-9);
        }
    }
}
