//! Random convex vessels, for checking what decant states (a table's bound, "exact") on shapes no
//! test ships: one definition shared by the property tests, `decant report bounds` and the bench.
//!
//! Each family is a convex solid cut by a mouth plane (its normal up to some degrees from +y):
//! the cavity is the solid below the plane and the mouth the cut face, so every vessel is valid
//! by construction. Vessel `k` of a seed is of family `k % FAMILIES.len()`, and the same `(k,
//! seed)` gives the same vessel on every platform.

use std::f64::consts::TAU;

use glam::DVec3;

use super::Vessel;
use super::hull::{self, Plane};
use crate::rng::SplitMix64;

/// The families, in the order vessel `k` cycles through them: random hulls, prisms, long
/// troughs, wedges, thin plates, needles, hulls scaled from 1/30 to 100 times, and walled hulls.
pub const FAMILIES: [&str; 8] = ["hull", "prism", "trough", "wedge", "plate", "needle", "scaled", "walled"];

/// The family name of [`compound`]'s bottles.
pub const COMPOUND: &str = "bottle";

/// Vessel `k` of `seed` and its family.
pub fn vessel(k: usize, seed: u64) -> (Vessel, &'static str) {
    let family = FAMILIES[k % FAMILIES.len()];
    let mut rng = SplitMix64::new(seed ^ (k as u64).wrapping_mul(0x2545_f491_4f6c_dd1d));
    // A family can draw a degenerate cut (a sliver); draw again until the vessel builds.
    for _ in 0..64 {
        if let Some(v) = try_family(family, k, &mut rng) {
            return (v, family);
        }
    }
    panic!("random vessel {k} of seed {seed} ({family}) failed to build 64 times")
}

fn try_family(family: &str, k: usize, rng: &mut SplitMix64) -> Option<Vessel> {
    let mut count = |lo: u64, span: u64| (lo + rng.below(span)) as usize;
    let (n6, n4, n3, n5) = (count(6, 20), count(4, 7), count(3, 6), count(5, 8));
    let (solid, tilt_deg, thickness, scale): (Vec<DVec3>, f64, f64, f64) = match family {
        "hull" => (blob(rng, n6), 40.0, 0.0, 1.0),
        "prism" => {
            let (r, squash, h) = (rng.range(2.0, 6.0), rng.range(0.6, 1.0), rng.range(3.0, 12.0));
            (prism(&polygon(rng, n4, r, r * squash), h), 30.0, 0.0, 1.0)
        }
        "trough" => {
            // A cross-section in (z, y) extruded along x, 5 to 15 times its width.
            let (w, squash, times) = (rng.range(2.0, 5.0), rng.range(0.5, 1.0), rng.range(5.0, 15.0));
            let section = polygon(rng, n4, w, w * squash);
            let len = w * times;
            let pts = section
                .iter()
                .flat_map(|p| [DVec3::new(-len / 2.0, p.x, p.z), DVec3::new(len / 2.0, p.x, p.z)])
                .collect();
            (pts, 10.0, 0.0, 1.0)
        }
        "wedge" => {
            // A triangle in (x, y) extruded along z: one face slanted, one edge at the bottom.
            let (a, b, h) = (rng.range(1.0, 6.0), rng.range(1.0, 6.0), rng.range(3.0, 10.0));
            let d = rng.range(2.0, 8.0);
            let tri = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(-a, h, 0.0), DVec3::new(b, h, 0.0)];
            let pts = tri.iter().flat_map(|p| [*p, *p + DVec3::Z * d]).collect();
            (pts, 20.0, 0.0, 1.0)
        }
        "plate" => {
            let (r, h) = (rng.range(5.0, 15.0), rng.range(0.4, 2.0));
            (prism(&polygon(rng, n5, r, r), h), 5.0, 0.0, 1.0)
        }
        "needle" => {
            let (r, h) = (rng.range(0.3, 1.0), rng.range(10.0, 30.0));
            (prism(&polygon(rng, n3, r, r), h), 20.0, 0.0, 1.0)
        }
        "scaled" => {
            let scale = 10f64.powf(rng.range(-1.5, 2.0));
            (blob(rng, n6), 40.0, 0.0, scale)
        }
        "walled" => {
            let pts = blob(rng, n6);
            let size = extent(&pts);
            (pts, 30.0, size * rng.range(0.02, 0.15), 1.0)
        }
        _ => unreachable!("a family of FAMILIES"),
    };
    let solid: Vec<DVec3> = solid.into_iter().map(|p| p * scale).collect();
    let (points, mouth) = cut(&solid, tilt_deg, rng)?;
    let name = format!("{family}_{k}");
    Vessel::build(&name, &points, &mouth, thickness * scale).ok().map(|(v, _)| v)
}

/// Compound vessel `k` of `seed`: two or three frusta of one random polygon stacked into a
/// bottle (a body, a shoulder, a neck: slabs that share their faces), mouth on the top one, with
/// walls of up to a tenth of its radius on every other vessel.
pub fn compound(k: usize, seed: u64) -> Vessel {
    let mut rng = SplitMix64::new(seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0xc0);
    for _ in 0..64 {
        let n = 3 + rng.below(6) as usize;
        let squash = rng.range(0.6, 1.0);
        let ring = polygon(&mut rng, n, 1.0, squash);
        let slabs = 2 + rng.below(2) as usize;
        let radii: Vec<f64> = (0..=slabs).map(|_| rng.range(0.5, 6.0)).collect();
        let mut heights = vec![0.0];
        for _ in 0..slabs {
            let h = heights[heights.len() - 1] + rng.range(0.5, 8.0);
            heights.push(h);
        }
        let at = |i: usize| -> Vec<DVec3> { ring.iter().map(|p| *p * radii[i] + DVec3::Y * heights[i]).collect() };
        let parts: Vec<Vec<DVec3>> = (0..slabs).map(|i| [at(i), at(i + 1)].concat()).collect();
        let mouth: Vec<usize> = (n..2 * n).collect();
        let thickness = if k % 2 == 1 { rng.range(0.02, 0.1) * radii.iter().copied().fold(0.0, f64::max) } else { 0.0 };
        let built = super::compound::Compound::build(&parts, slabs - 1, &mouth)
            .and_then(|c| c.with_walls(thickness))
            .and_then(|c| Vessel::from_compound(&format!("stack_{k}"), &parts, slabs - 1, &mouth, &c));
        if let Ok(v) = built {
            return v;
        }
    }
    panic!("random compound vessel {k} of seed {seed} failed to build 64 times")
}

/// Points of a random ellipsoid (axes 2 to 8 cm, turned at random): `n` on its surface.
fn blob(rng: &mut SplitMix64, n: usize) -> Vec<DVec3> {
    let axes = DVec3::new(rng.range(2.0, 8.0), rng.range(2.0, 8.0), rng.range(2.0, 8.0));
    let turn =
        glam::DQuat::from_euler(glam::EulerRot::YXZ, rng.range(0.0, TAU), rng.range(0.0, TAU), rng.range(0.0, TAU));
    (0..n)
        .map(|_| {
            let (z, a) = (rng.range(-1.0, 1.0), rng.range(0.0, TAU));
            let s = (1.0 - z * z).sqrt();
            turn * (DVec3::new(s * a.cos(), z, s * a.sin()) * axes)
        })
        .collect()
}

/// A convex polygon of `n` corners on an ellipse of half-axes `a`, `b` (angles jittered), in
/// (x, z) with y = 0.
fn polygon(rng: &mut SplitMix64, n: usize, a: f64, b: f64) -> Vec<DVec3> {
    let start = rng.range(0.0, TAU);
    (0..n)
        .map(|i| {
            let t = start + (i as f64 + rng.range(-0.3, 0.3)) * TAU / n as f64;
            DVec3::new(a * t.cos(), 0.0, b * t.sin())
        })
        .collect()
}

/// The polygon extruded up to `height`.
fn prism(base: &[DVec3], height: f64) -> Vec<DVec3> {
    base.iter().flat_map(|p| [*p, *p + DVec3::Y * height]).collect()
}

fn extent(points: &[DVec3]) -> f64 {
    let lo = points.iter().copied().fold(DVec3::INFINITY, DVec3::min);
    let hi = points.iter().copied().fold(DVec3::NEG_INFINITY, DVec3::max);
    (hi - lo).max_element()
}

/// The hull of `solid` cut by a plane whose normal is within `tilt_deg` of +y, between 5% and
/// 60% of the way from the hull's centre to its top along that normal: the points of the part
/// below and the indices of those on the cut (the mouth). `None` for a degenerate cut.
fn cut(solid: &[DVec3], tilt_deg: f64, rng: &mut SplitMix64) -> Option<(Vec<DVec3>, Vec<usize>)> {
    let (h, _) = hull::convex_hull(solid).ok()?;
    let (t, a) = (rng.range(0.0, tilt_deg).to_radians(), rng.range(0.0, TAU));
    let n = DVec3::new(t.sin() * a.cos(), t.cos(), t.sin() * a.sin());
    let c = h.centroid();
    let top = h.vertices.iter().map(|v| n.dot(*v)).fold(f64::NEG_INFINITY, f64::max);
    let d = n.dot(c) + rng.range(0.05, 0.6) * (top - n.dot(c));
    let mut planes = h.planes();
    planes.push(Plane { normal: n, offset: d });
    let below = hull::intersect_halfspaces(&planes, c).ok()?;
    let size = extent(&below.vertices);
    let mouth: Vec<usize> =
        (0..below.vertices.len()).filter(|&i| (n.dot(below.vertices[i]) - d).abs() <= 1e-9 * size).collect();
    (mouth.len() >= 3).then_some((below.vertices.clone(), mouth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_family_builds_the_same_vessel_from_the_same_seed() {
        for k in 0..2 * FAMILIES.len() {
            let (a, fa) = vessel(k, 7);
            let (b, fb) = vessel(k, 7);
            assert_eq!(fa, FAMILIES[k % FAMILIES.len()]);
            assert_eq!(fa, fb);
            assert_eq!(a.cavity.vertices, b.cavity.vertices, "{}", a.name);
            assert!(a.cavity.volume > 0.0 && a.outer.volume >= a.cavity.volume, "{}", a.name);
        }
    }
}
