//! Properties of the exact functions on every shipped vessel, over fixed-seed random tilts.

use crate::common;

use decant::Vessel;
use decant::rng::SplitMix64;
use decant::tilt::{self, Tilt};

fn random_tilt(rng: &mut SplitMix64) -> Tilt {
    Tilt::from_degrees(rng.range(-90.0, 90.0), rng.range(-180.0, 180.0))
}

/// Rebuild a vessel from its own cavity vertices scaled by λ (the whole loading pipeline again).
fn rebuilt_scaled(v: &Vessel, lambda: f64) -> Vessel {
    let pts: Vec<_> = v.cavity.vertices.iter().map(|p| (*p + v.center) * lambda).collect();
    let mouth: Vec<usize> = v.mouth.iter().map(|&i| i as usize).collect();
    Vessel::build(&v.name, &pts, &mouth, v.thickness * lambda).unwrap().0
}

#[test]
fn volume_is_monotone_and_area_is_its_derivative() {
    let mut rng = SplitMix64::new(1);
    for (file, v) in common::all_shipped() {
        let r = v.radius;
        for _ in 0..60 {
            let tilt = random_tilt(&mut rng);
            let at = v.at(tilt);
            let (lo, hi) = (at.bottom() - 0.1 * r, at.overflow_height() + 0.1 * r);
            let mut last = 0.0;
            for k in 0..=50 {
                let h = lo + (hi - lo) * k as f64 / 50.0;
                let vol = at.volume(h);
                assert!(vol >= last - 1e-13 * r.powi(3), "{file} {tilt:?}: v({h}) = {vol} < {last}");
                last = vol;
            }
            for _ in 0..10 {
                let h = rng.range(at.bottom(), at.overflow_height());
                let dh = 1e-6 * r;
                if h - dh < at.bottom() || h + dh > at.overflow_height() {
                    continue;
                }
                let fd = (at.volume(h + dh) - at.volume(h - dh)) / (2.0 * dh);
                let a = at.area(h);
                assert!((a - fd).abs() <= 1e-5 * r * r, "{file} {tilt:?} H {h}: A {a} vs finite difference {fd}");
            }
        }
    }
}

#[test]
fn height_and_volume_are_inverse() {
    let mut rng = SplitMix64::new(2);
    for (file, v) in common::all_shipped() {
        let r = v.radius;
        for _ in 0..100 {
            let tilt = random_tilt(&mut rng);
            let at = v.at(tilt);
            let vm = at.max_volume();
            if vm <= 1e-6 * r.powi(3) {
                continue;
            }
            // v(h(V)) = V, relative.
            let target = rng.range(1e-3, 1.0) * vm;
            let h = at.height(target);
            let back = at.volume(h);
            assert!((back - target).abs() <= 1e-12 * target, "{file} {tilt:?}: v(h({target})) = {back}");
            // h(v(H)) = H, relative to r, where the surface is not vanishingly small.
            let level = rng.range(at.bottom(), at.overflow_height());
            if at.area(level) >= 1e-3 * r * r {
                let again = at.height(at.volume(level));
                assert!((again - level).abs() <= 1e-12 * r, "{file} {tilt:?}: h(v({level})) = {again}");
            }
        }
    }
}

#[test]
fn ends_are_exact() {
    let mut rng = SplitMix64::new(3);
    for (file, v) in common::all_shipped() {
        for _ in 0..50 {
            let at = v.at(random_tilt(&mut rng));
            assert_eq!(at.height(0.0), at.bottom(), "{file}");
            assert_eq!(at.volume(at.bottom()), 0.0, "{file}");
            let vm = at.max_volume();
            assert_eq!(at.height(vm), at.overflow_height(), "{file}");
            assert_eq!(at.volume(at.overflow_height()), vm, "{file}");
            assert_eq!(at.volume(at.overflow_height() + 1.0), vm, "{file}: clamped above F");
            assert_eq!(at.height(2.0 * vm + 1.0), at.overflow_height(), "{file}: clamped above Vm");
        }
        // Upside down (φ = 180°), the mouth faces down: nothing can be held.
        for theta in [0.0, 10.0, -25.0] {
            let at = v.at(Tilt::from_degrees(theta, 180.0));
            assert_eq!(at.max_volume(), 0.0, "{file} inverted at θ = {theta}");
        }
    }
}

#[test]
fn heights_do_not_depend_on_psi() {
    let mut rng = SplitMix64::new(4);
    for (file, v) in common::all_shipped() {
        let r = v.radius;
        for _ in 0..30 {
            let tilt = random_tilt(&mut rng);
            let at = v.at(tilt);
            let h = rng.range(at.bottom(), at.overflow_height());
            let f0 = v.overflow_point(tilt, 0.0);
            for psi in [37.0f64, -120.0, 179.0] {
                let turned = v.oriented(tilt::rotation(tilt, psi.to_radians()));
                assert!((turned.volume(h) - at.volume(h)).abs() <= 1e-12 * r.powi(3), "{file} ψ {psi}");
                assert!((turned.max_volume() - at.max_volume()).abs() <= 1e-12 * r.powi(3), "{file} ψ {psi}");
                // F turns about the vertical with ψ: same height, same distance from the axis.
                let f = v.overflow_point(tilt, psi.to_radians());
                assert!((f.y - f0.y).abs() <= 1e-12 * r, "{file} ψ {psi}");
                assert!((f.x.hypot(f.z) - f0.x.hypot(f0.z)).abs() <= 1e-12 * r, "{file} ψ {psi}");
            }
        }
    }
}

#[test]
fn volumes_scale_with_the_cube_of_size() {
    let mut rng = SplitMix64::new(5);
    for (file, v) in common::all_shipped() {
        for lambda in [1e-3, 7.3, 1e3] {
            let big = rebuilt_scaled(&v, lambda);
            assert!((big.radius - lambda * v.radius).abs() <= 1e-12 * big.radius, "{file} λ {lambda}");
            for _ in 0..20 {
                let tilt = random_tilt(&mut rng);
                let (a, b) = (v.at(tilt), big.at(tilt));
                let h = rng.range(a.bottom(), a.overflow_height());
                let scale = lambda.powi(3) * v.radius.powi(3);
                assert!(
                    (b.volume(lambda * h) - lambda.powi(3) * a.volume(h)).abs() <= 1e-12 * scale,
                    "{file} λ {lambda}"
                );
                assert!(
                    (b.outer_volume(lambda * h) - lambda.powi(3) * a.outer_volume(h)).abs() <= 1e-12 * scale,
                    "{file} λ {lambda}"
                );
                assert!((b.max_volume() - lambda.powi(3) * a.max_volume()).abs() <= 1e-12 * scale, "{file} λ {lambda}");
            }
        }
    }
}

#[test]
fn poles_and_the_phi_seam_are_continuous() {
    let mut rng = SplitMix64::new(6);
    for (file, v) in common::all_shipped() {
        let r3 = v.radius.powi(3);
        for pole in [90.0, -90.0] {
            let base = v.at(Tilt::from_degrees(pole, 0.0));
            let h = rng.range(base.bottom(), base.overflow_height());
            for phi in [-170.0, -45.0, 30.0, 120.0, 180.0] {
                let at = v.at(Tilt::from_degrees(pole, phi));
                assert!((at.volume(h) - base.volume(h)).abs() <= 1e-12 * r3, "{file} θ {pole} φ {phi}");
                assert!((at.max_volume() - base.max_volume()).abs() <= 1e-12 * r3, "{file} θ {pole} φ {phi}");
            }
        }
        for _ in 0..20 {
            let theta = rng.range(-89.0, 89.0);
            let (a, b) =
                (v.at(Tilt::from_degrees(theta, 180.0 - 1e-9)), v.at(Tilt::from_degrees(theta, -180.0 + 1e-9)));
            let h = rng.range(a.bottom(), a.overflow_height());
            assert!((a.volume(h) - b.volume(h)).abs() <= 1e-9 * r3, "{file} θ {theta}");
            assert!((a.overflow_height() - b.overflow_height()).abs() <= 1e-9 * v.radius, "{file} θ {theta}");
        }
    }
}

#[test]
fn warm_started_heights_take_few_evaluations() {
    let mut rng = SplitMix64::new(7);
    for (file, v) in common::all_shipped() {
        let (mut total, mut n) = (0, 0);
        for _ in 0..200 {
            let at = v.at(random_tilt(&mut rng));
            if at.max_volume() <= 0.0 {
                continue;
            }
            let h = rng.range(at.bottom(), at.overflow_height());
            let target = at.volume(h);
            let solve = at.height_near(target, Some(h + 0.01 * v.radius));
            assert!((at.volume(solve.height) - target).abs() <= 1e-12 * target.max(1e-3 * v.radius.powi(3)), "{file}");
            total += solve.evaluations;
            n += 1;
        }
        let mean = total as f64 / n as f64;
        assert!(mean <= 4.0, "{file}: {mean} evaluations per warm-started h");
    }
}

#[test]
fn the_surface_polygon_has_the_area_a() {
    use decant::vessel::functions::polygon_area;
    let mut rng = SplitMix64::new(8);
    for (file, v) in common::all_shipped() {
        for _ in 0..40 {
            let at = v.at(random_tilt(&mut rng));
            let h = rng.range(at.bottom(), at.overflow_height());
            let poly = at.section(h);
            let area = at.area(h);
            if area <= 1e-9 * v.radius * v.radius {
                continue;
            }
            assert!(poly.iter().all(|p| (at.up().dot(*p) - h).abs() <= 1e-12 * v.radius), "{file}: off the plane");
            let pa = polygon_area(&poly, at.up());
            assert!((pa - area).abs() <= 1e-9 * v.radius * v.radius, "{file}: polygon {pa} vs A {area}");
            let outer = polygon_area(&at.outer_section(h), at.up());
            assert!(outer >= pa - 1e-9 * v.radius * v.radius, "{file}: outer section smaller than the cavity's");
        }
    }
}

/// A column of levels in one pass (`HullAt::below_many`, what the tables build from) gives what
/// clipping at each level gives (`HullAt::below`): on the shipped cavities and on generated
/// vessels of every family (needles, plates, hulls from 1/30 to 100 times the size), at random
/// tilts over the sphere, at evenly spaced levels from below the hull to above it (a table's
/// steps, 1r/100 to 10r/100) and at levels exactly on vertex heights: the volume, and the area times r, to 10⁻¹² of the hull's
/// volume (the tables' bound allows the exact functions 10⁻¹¹ for rounding, README.md there).
#[test]
fn a_column_of_levels_in_one_pass_is_each_level_clipped() {
    use decant::vessel::functions::HullAt;
    use decant::vessel::random;
    let mut rng = SplitMix64::new(77);
    let mut vessels: Vec<Vessel> = common::all_shipped().into_iter().map(|(_, v)| v).collect();
    vessels.extend((0..80).map(|k| random::vessel(k, 5).0));
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for v in &vessels {
        let hull = &v.cavity;
        for _ in 0..6 {
            let up = random_tilt(&mut rng).up_in_vessel();
            let at = HullAt::new(hull, up);
            let (lo, hi) = at.extent();
            let step = v.radius * [0.01, 0.02, 0.04, 0.1][rng.below(4) as usize];
            let start = lo - rng.range(0.0, 3.0) * step;
            let mut levels: Vec<f64> =
                (0..).map(|k| start + k as f64 * step).take_while(|&h| h <= hi + 3.0 * step).collect();
            // Some levels exactly at vertex heights, where a corner turns from above to below.
            for p in hull.vertices.iter().take(5) {
                levels.push(up.dot(*p));
            }
            levels.sort_by(f64::total_cmp);
            let many = at.below_many(&levels);
            for (l, (v1, a1)) in levels.iter().zip(&many) {
                let (v0, a0) = at.below(*l);
                let (dv, da) = ((v1 - v0).abs() / hull.volume, (a1 - a0).abs() * v.radius / hull.volume);
                (worst_v, worst_a) = (worst_v.max(dv), worst_a.max(da));
                assert!(
                    dv <= 1e-12 && da <= 1e-12,
                    "{}: at {l} ({lo}..{hi}): ({v1}, {a1}) against ({v0}, {a0})",
                    v.name
                );
            }
        }
    }
    eprintln!("{} vessels: worst difference {worst_v:.2e} of the volume, {worst_a:.2e} in area × r", vessels.len());
}
