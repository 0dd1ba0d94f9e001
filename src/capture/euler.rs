//! Euler angle orders as SciPy spells them: three axis letters, lower case for extrinsic
//! rotations (about the fixed axes, the first applied first), upper case for intrinsic ones
//! (about the moving axes). `xyz` with angles (a, b, c) is R = Rz(c)·Ry(b)·Rx(a); `XYZ` is
//! R = Rx(a)·Ry(b)·Rz(c). So extrinsic `xyz` (a, b, c) equals intrinsic `ZYX` (c, b, a).

use glam::{DQuat, DVec3};

/// A validated Euler order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Order {
    /// The three axes (0 = x, 1 = y, 2 = z), in the order the angles are given.
    pub axes: [usize; 3],
    /// Extrinsic (lower case) or intrinsic (upper case).
    pub extrinsic: bool,
}

/// The twelve orders, lower case (extrinsic); upper case is the same set intrinsic.
pub const ORDERS: [&str; 12] = ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz"];

impl Order {
    /// Parse an order (`xyz`, `ZYX`, `zxz`, ...); `None` if it is not one of the twelve in one case.
    pub fn parse(s: &str) -> Option<Order> {
        let lower = s.chars().all(|c| c.is_ascii_lowercase());
        let upper = s.chars().all(|c| c.is_ascii_uppercase());
        if s.len() != 3 || !(lower || upper) || !ORDERS.contains(&s.to_ascii_lowercase().as_str()) {
            return None;
        }
        let mut axes = [0; 3];
        for (k, c) in s.to_ascii_lowercase().chars().enumerate() {
            axes[k] = (c as u8 - b'x') as usize;
        }
        Some(Order { axes, extrinsic: lower })
    }

    /// The rotation for angles (radians) given in this order's axis order.
    pub fn rotation(self, angles: [f64; 3]) -> DQuat {
        let r = |k: usize| DQuat::from_axis_angle(DVec3::AXES[self.axes[k]], angles[k]);
        if self.extrinsic { r(2) * r(1) * r(0) } else { r(0) * r(1) * r(2) }
    }
}
