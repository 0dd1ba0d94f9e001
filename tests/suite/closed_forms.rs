//! The exact vessel functions against closed forms: box, tilted cylinder, hemisphere.

use crate::common;

use std::f64::consts::PI;

use decant::vessel::shapes::Generate;
use decant::{Tilt, Vessel};
use glam::DVec3;

fn generated(g: Generate, thickness: f64) -> Vessel {
    let (pts, mouth) = g.points();
    Vessel::build("test", &pts, &mouth, thickness).unwrap().0
}

/// Volume and area of the box `lo + [0, a]` below `n·x = level`, by inclusion–exclusion of the
/// corner simplices (after reflecting the axes so that every nᵢ ≥ 0; axes with nᵢ = 0 factor out).
fn box_below(n: DVec3, lo: DVec3, a: [f64; 3], level: f64) -> (f64, f64) {
    let (n, lo) = (n.to_array(), lo.to_array());
    let mut d = level;
    let (mut m, mut ext, mut flat) = (Vec::new(), Vec::new(), 1.0);
    for i in 0..3 {
        d -= n[i] * lo[i] + n[i].min(0.0) * a[i];
        if n[i] == 0.0 {
            flat *= a[i];
        } else {
            m.push(n[i].abs());
            ext.push(a[i]);
        }
    }
    let k = m.len() as i32;
    let fact = |j: i32| (1..=j).product::<i32>() as f64;
    let (mut v, mut area) = (0.0, 0.0);
    for s in 0..(1u32 << k) {
        let mut x = d;
        for i in 0..k as usize {
            if s & (1 << i) != 0 {
                x -= m[i] * ext[i];
            }
        }
        let sign = if s.count_ones() % 2 == 0 { 1.0 } else { -1.0 };
        if x > 0.0 {
            v += sign * x.powi(k);
            area += sign * x.powi(k - 1);
        }
    }
    let pm: f64 = m.iter().product();
    (flat * v / (fact(k) * pm), flat * area / (fact(k - 1) * pm))
}

#[test]
fn box_at_any_tilt_matches_inclusion_exclusion() {
    let a = [30.0, 20.0, 12.0];
    let cube = generated(Generate::Box { size: a }, 0.0);
    let lo = -cube.center; // the box's min corner in the vessel frame
    let r = cube.radius;
    let mut rng = decant::rng::SplitMix64::new(11);
    let mut checked = 0;
    while checked < 400 {
        let tilt = Tilt::from_degrees(rng.range(-90.0, 90.0), rng.range(-180.0, 180.0));
        let n = tilt.up_in_vessel();
        if n.abs().min_element() < 0.05 {
            continue; // near-axis tilts are covered exactly below
        }
        let at = cube.at(tilt);
        let level = rng.range(at.bottom() - 0.1 * r, at.top() + 0.1 * r);
        let (v, area) = at.volume_and_area_unclamped(level);
        let (v0, a0) = box_below(n, lo, a, level);
        assert!((v - v0).abs() <= 1e-12 * r.powi(3), "tilt {tilt:?} level {level}: {v} vs {v0}");
        assert!((area - a0).abs() <= 1e-10 * r * r, "tilt {tilt:?} level {level}: A {area} vs {a0}");
        checked += 1;
    }
    // Tilts with one or two zero components of n (exactly representable): upright and about x only.
    for (t, p) in [(0.0, 0.0), (0.0, 30.0), (0.0, -75.0)] {
        let tilt = Tilt::from_degrees(t, p);
        let at = cube.at(tilt);
        for k in 0..=20 {
            let level = at.bottom() + (at.top() - at.bottom()) * k as f64 / 20.0;
            let (v, area) = at.volume_and_area_unclamped(level);
            let (v0, a0) = box_below(tilt.up_in_vessel(), lo, a, level);
            assert!((v - v0).abs() <= 1e-12 * r.powi(3), "{t} {p} {level}: {v} vs {v0}");
            if k > 0 && k < 20 {
                assert!((area - a0).abs() <= 1e-10 * r * r, "{t} {p} {level}: {area} vs {a0}");
            }
        }
    }
}

#[test]
fn cube_30_upright_is_a_prism() {
    let cube = common::shipped("cube_30.json");
    let at = cube.at(Tilt::from_degrees(0.0, 0.0));
    assert_eq!(at.bottom(), -15.0);
    assert_eq!(at.overflow_height(), 15.0);
    for h in [0.0, 1.0, 7.5, 29.0] {
        assert!((at.volume(-15.0 + h) - 900.0 * h).abs() < 1e-9);
        assert!((at.area(-15.0 + h + 0.5) - 900.0).abs() < 1e-9);
    }
    assert!((at.max_volume() - 27000.0).abs() < 1e-9);
}

/// Tilted cylinder (radius R, tilt α) holding liquid up to D above the lowest point of its base.
fn tilted_cylinder(radius: f64, alpha: f64, d: f64) -> f64 {
    let (r, s) = (radius, alpha.sin());
    if 2.0 * r * s <= d {
        PI * r * r * (d - r * s) / alpha.cos()
    } else {
        let x0 = r - d / s;
        let w = (r * r - x0 * x0).sqrt();
        alpha.tan() * (2.0 / 3.0 * w.powi(3) - x0 * r * r * (x0 / r).acos() + x0 * x0 * w)
    }
}

fn cylinder_error(segments: usize, alpha_deg: f64, d: f64) -> f64 {
    let (radius, height) = (4.0, 10.0);
    let cyl = generated(Generate::Cylinder { radius, height, segments }, 0.0);
    let alpha = alpha_deg.to_radians();
    let at = cyl.at(Tilt::from_degrees(alpha_deg, 0.0));
    // The base circle's lowest point: x = −R on the base (y = 0 in the file).
    let base_y = -cyl.center.y;
    let lowest = -radius * alpha.sin() + base_y * alpha.cos();
    let exact = tilted_cylinder(radius, alpha, d);
    (at.volume(lowest + d) - exact).abs() / exact
}

#[test]
fn tilted_cylinder_matches_both_wetting_regimes() {
    for (alpha, d) in [(20.0, 0.5), (20.0, 2.0), (20.0, 2.7), (20.0, 5.0), (45.0, 1.0), (45.0, 6.0), (60.0, 3.0)] {
        let fine = cylinder_error(1024, alpha, d);
        assert!(fine < 5e-5, "α {alpha} D {d}: relative error {fine}");
        // The inscribed polygon's error is second order in the segment size.
        let coarse = cylinder_error(64, alpha, d);
        let mid = cylinder_error(256, alpha, d);
        assert!(mid < coarse / 8.0 && fine < mid / 8.0, "α {alpha} D {d}: {coarse} {mid} {fine}");
    }
}

fn hemisphere_vm(radius: f64, alpha: f64) -> f64 {
    let s = alpha.sin();
    PI * radius.powi(3) / 3.0 * (1.0 - s).powi(2) * (2.0 + s)
}

#[test]
fn hemisphere_cap_converges_with_segments() {
    let radius = 5.0;
    let mut last = f64::INFINITY;
    for (segments, rings) in [(16, 4), (32, 8), (64, 16), (128, 32)] {
        let bowl = generated(Generate::Hemisphere { radius, segments, rings, fit: Default::default() }, 0.0);
        let at = bowl.at(Tilt::from_degrees(0.0, 0.0));
        assert!((bowl.radius - radius).abs() < 1e-12 && bowl.center.length() < 1e-12);
        let mut worst: f64 = 0.0;
        for depth in [0.5, 1.0, 2.5, 4.0, 5.0] {
            let exact = PI * depth * depth * (3.0 * radius - depth) / 3.0;
            worst = worst.max((at.volume(-radius + depth) - exact).abs() / exact);
        }
        assert!(worst < last / 3.0, "{segments}×{rings}: {worst} (previous {last})");
        last = worst;
    }
    assert!(last < 5e-3, "{last}");
}

#[test]
fn shipped_hemisphere_max_volume_is_within_half_a_percent() {
    let bowl = common::shipped("hemisphere_r5.json");
    for alpha in (0..=60).step_by(5) {
        let a = (alpha as f64).to_radians();
        let exact = hemisphere_vm(5.0, a);
        // The same total tilt through θ alone, φ alone, and both (cos α = cos θ cos φ).
        let theta = (alpha as f64 * 0.6).to_radians();
        let phi = (a.cos() / theta.cos()).min(1.0).acos();
        for tilt in [Tilt { theta: a, phi: 0.0 }, Tilt { theta: 0.0, phi: a }, Tilt { theta, phi }] {
            let vm = bowl.at(tilt).max_volume();
            assert!((vm - exact).abs() / exact < 5e-3, "α {alpha}: Vm {vm} vs {exact}");
        }
    }
    // Paper figures: 261.8 cc upright, 132.7 cc at 20°, 30.4 cc at 45° (an inscribed mesh holds a little less).
    for (alpha, paper) in [(0.0f64, 261.8), (20.0, 132.7), (45.0, 30.4)] {
        let vm = bowl.at(Tilt::from_degrees(alpha, 0.0)).max_volume();
        assert!(vm < paper + 0.05 && vm > paper * 0.995, "α {alpha}: {vm}");
    }
}

#[test]
fn wall_thickness_offsets_every_face_but_the_mouth() {
    // A box of 10 × 8 × 6 with a 1 cm wall: outer (10+2) × (8+1) × (6+2); the mouth stays at the rim.
    let b = generated(Generate::Box { size: [10.0, 8.0, 6.0] }, 1.0);
    assert!((b.cavity.volume - 480.0).abs() < 1e-9);
    assert!((b.outer.volume - 12.0 * 9.0 * 8.0).abs() < 1e-9, "{}", b.outer.volume);
    // A 48-gon cylinder: each side plane moves out by t, so the apothem grows by t.
    let (radius, height, n, t) = (4.0, 9.0, 48usize, 0.5);
    let mug = generated(Generate::Cylinder { radius, height, segments: n }, t);
    let half = PI / n as f64;
    let outer_r = (radius * half.cos() + t) / half.cos();
    let expected = n as f64 * outer_r * outer_r * (2.0 * half).sin() / 2.0 * (height + t);
    assert!((mug.outer.volume - expected).abs() < 1e-9 * expected, "{} vs {expected}", mug.outer.volume);
    // v⁺ ≥ v everywhere, and they meet only where the level is below the cavity... never (walls below).
    let at = mug.at(Tilt::from_degrees(15.0, 5.0));
    for k in 1..10 {
        let h = at.bottom() + (at.overflow_height() - at.bottom()) * k as f64 / 10.0;
        assert!(at.outer_volume(h) > at.volume(h));
    }
}

#[test]
fn a_cube_filled_from_empty_stands_at_volume_over_area() {
    // From the bottom (where the clipping's A is 0, not the bottom face's area) the first level
    // is V / A of the box, whatever the warm start.
    let cube = crate::common::shipped("cube_30.json");
    let at = cube.at(decant::tilt::Tilt::from_degrees(0.0, 0.0));
    let (lo, hi) =
        cube.cavity.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v.x), b.max(v.x)));
    let side = hi - lo;
    for v in [3.3, 11.0, 900.0, 13_000.0] {
        for guess in [None, Some(at.bottom()), Some(at.overflow_height())] {
            let h = at.height_near(v, guess).height;
            let want = at.bottom() + v / (side * side);
            assert!((h - want).abs() <= 1e-12 * side, "{v} cc from {guess:?}: {h} vs {want}");
        }
    }
}
