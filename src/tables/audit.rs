//! A table's stated bound held against exact evaluation at random samples: what `report
//! accuracy` and `report bounds` print and the property tests assert.

use super::{Table, TableError};
use crate::rng::SplitMix64;
use crate::tilt::Tilt;
use crate::vessel::Vessel;

/// The worst error of a table over random samples against the bound it states.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Audit {
    /// Samples taken.
    pub samples: usize,
    /// The worst |v_table − v_exact| seen, cc.
    pub worst: f64,
    /// Where: θ, φ (degrees) and H (cm from C).
    pub worst_at: [f64; 3],
    /// The table's stated bound, cc (NaN when it states none).
    pub bound: f64,
    /// The share of tilt cells answered exactly.
    pub exact_cells: f64,
}

impl Audit {
    /// Whether a sample exceeded the stated bound.
    pub fn exceeded(&self) -> bool {
        self.worst > self.bound
    }

    /// worst / bound.
    pub fn ratio(&self) -> f64 {
        self.worst / self.bound
    }
}

/// A random tilt over the whole sphere of up vectors (uniform on it, not in θ and φ).
pub fn random_tilt(rng: &mut SplitMix64) -> Tilt {
    let (z, a) = (rng.range(-1.0, 1.0), rng.range(0.0, std::f64::consts::TAU));
    let s = (1.0 - z * z).sqrt();
    Tilt::from_up_in_vessel(glam::DVec3::new(s * a.cos(), z, s * a.sin()))
}

/// A tilt uniform in θ and φ over `range` (a table over part of the sphere: where it answers).
pub fn random_tilt_in(rng: &mut SplitMix64, range: super::TiltRange) -> Tilt {
    let theta = rng.range(range.theta[0], range.theta[1]);
    let phi = range.phi_start + rng.range(0.0, range.phi_span.min(360.0));
    Tilt::from_degrees(theta, (phi + 180.0).rem_euclid(360.0) - 180.0)
}

/// `samples` fixed-seed (tilt, level) samples of `table` for `vessel`'s cavity: tilts over the
/// whole sphere, levels uniform over the cavity's whole height at that tilt (a little past both
/// ends, where the clamps act).
pub fn audit(vessel: &Vessel, table: &dyn Table, samples: usize, seed: u64) -> Audit {
    let mut rng = SplitMix64::new(seed);
    let (mut worst, mut worst_at) = (0.0f64, [0.0; 3]);
    for _ in 0..samples {
        let tilt = random_tilt(&mut rng);
        let at = vessel.at(tilt);
        let (lo, hi) = (at.bottom(), at.top());
        let margin = 0.02 * (hi - lo);
        let h = rng.range(lo - margin, hi + margin);
        let e = (table.volume(tilt, h) - at.volume(h)).abs();
        if e > worst || e.is_nan() {
            worst = if e.is_nan() { f64::INFINITY } else { e };
            worst_at = [tilt.theta.to_degrees(), tilt.phi.to_degrees(), h];
        }
    }
    Audit {
        samples,
        worst,
        worst_at,
        bound: table.error_bound().unwrap_or(f64::NAN),
        exact_cells: table.exact_fraction(),
    }
}

/// `samples` fixed-seed samples of a compound vessel's part tables: at tilts over the tables'
/// range (the whole sphere, or uniform in θ and φ over part of it) that they answer (not stiff),
/// any set of parts (each in with probability 0.6: a body is one) at a level over the cavity's
/// height, against the exact parts' volumes below it; and the outer solid's, when tabulated.
pub fn audit_parts(vessel: &Vessel, table: &super::PartsLut, samples: usize, seed: u64) -> Result<Audit, TableError> {
    use crate::vessel::pockets::{PartsBelow, volume_and_area};
    let Some(c) = vessel.compound() else { return Err(TableError::NotCompound { name: vessel.name.clone() }) };
    let mut rng = SplitMix64::new(seed);
    let (mut worst, mut worst_at) = (0.0f64, [0.0; 3]);
    let range = table.range();
    for _ in 0..samples {
        let tilt = if range.is_all() { random_tilt(&mut rng) } else { random_tilt_in(&mut rng, range) };
        let up = tilt.up_in_vessel();
        let Some(at) = table.locate(tilt) else { continue };
        let mask: Vec<bool> = (0..c.parts.len()).map(|_| rng.unit() < 0.6).collect();
        let (lo, hi) = c.extent(up);
        let level = rng.range(lo - 0.02 * (hi - lo), hi + 0.02 * (hi - lo));
        let exact = volume_and_area(c, up, &mask, level, None).0;
        let mut e = (at.below(&|k| mask[k], level).0 - exact).abs();
        if let Some((v, _)) = at.outer(level) {
            e = e.max((v - c.outer_below(up, level).0).abs());
        }
        if e > worst || e.is_nan() {
            worst = if e.is_nan() { f64::INFINITY } else { e };
            worst_at = [tilt.theta.to_degrees(), tilt.phi.to_degrees(), level];
        }
    }
    Ok(Audit {
        samples,
        worst,
        worst_at,
        bound: table.error_bound(),
        exact_cells: {
            let (cells, stiff) = table.stiff_cells();
            stiff as f64 / cells.max(1) as f64
        },
    })
}
