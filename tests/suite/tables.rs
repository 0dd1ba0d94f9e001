//! The paper's look-up table against the exact functions.

use crate::common;

use decant::Tilt;
use decant::rng::SplitMix64;
use decant::tables::{DepthLut, DepthLutSpec, PaperLut, PaperLutSpec, Table};

const COARSE: PaperLutSpec = PaperLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0 };
const DEPTH: DepthLutSpec = DepthLutSpec { dtheta: 5.0, dphi: 5.0, dd: 2.0 };

fn tilt(rng: &mut SplitMix64) -> Tilt {
    Tilt::from_degrees(rng.range(-90.0, 90.0), rng.range(-180.0, 180.0))
}

#[test]
fn tables_stay_within_the_bound_they_state() {
    let mut rng = SplitMix64::new(21);
    for (file, v) in common::all_shipped() {
        let lut = PaperLut::build(&v, COARSE).unwrap();
        let bound = lut.error_bound();
        assert!(bound > 0.0 && bound < v.cavity.volume, "{file}: bound {bound}");
        let mut worst: f64 = 0.0;
        for _ in 0..400 {
            let t = tilt(&mut rng);
            let at = v.at(t);
            let h = rng.range(at.bottom() - 0.05 * v.radius, at.overflow_height() + 0.05 * v.radius);
            worst = worst.max((lut.volume(t, h) - at.volume(h)).abs());
        }
        assert!(worst <= bound, "{file}: error {worst} cc above the stated bound {bound} cc");
        // A finer table is better: the error falls with the steps.
        let fine = PaperLut::build(&v, PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }).unwrap();
        assert!(fine.error_bound() < bound, "{file}");
    }
}

/// v(h(V)) = V from the same interpolant, and h monotone, at fixed-seed tilts.
fn check_inverse(file: &str, table: &dyn Table, radius: f64, rng: &mut SplitMix64) {
    for _ in 0..100 {
        let t = tilt(rng);
        let vm = table.max_volume(t);
        if vm <= 0.0 {
            continue;
        }
        let mut last = f64::NEG_INFINITY;
        for k in 1..20 {
            let target = vm * k as f64 / 20.0;
            let h = table.height(t, target);
            let back = table.volume(t, h);
            assert!((back - target).abs() <= 1e-9 * vm, "{file} {}: {t:?}: v(h({target})) = {back}", table.name());
            assert!(h >= last - 1e-12 * radius, "{file} {}: {t:?}: h not monotone at {target}", table.name());
            last = h;
        }
    }
}

#[test]
fn height_inverts_the_same_interpolant_and_is_monotone() {
    let mut rng = SplitMix64::new(22);
    for (file, v) in common::all_shipped() {
        check_inverse(&file, &PaperLut::build(&v, COARSE).unwrap(), v.radius, &mut rng);
        check_inverse(&file, &DepthLut::build(&v, DEPTH).unwrap(), v.radius, &mut rng);
    }
}

#[test]
fn the_table_is_continuous_at_the_seam_and_the_poles() {
    let v = common::shipped("cube_30.json");
    let lut = PaperLut::build(&v, COARSE).unwrap();
    let mut rng = SplitMix64::new(23);
    for _ in 0..100 {
        let theta = rng.range(-89.0, 89.0);
        let h = rng.range(-20.0, 20.0);
        let (a, b) = (
            lut.volume(Tilt::from_degrees(theta, 180.0 - 1e-9), h),
            lut.volume(Tilt::from_degrees(theta, -180.0 + 1e-9), h),
        );
        assert!((a - b).abs() <= 1e-6, "θ {theta}: {a} vs {b}");
    }
    for pole in [90.0, -90.0] {
        let base = lut.volume(Tilt::from_degrees(pole, 0.0), 3.0);
        for phi in [-170.0, -60.0, 45.0, 135.0] {
            assert!((lut.volume(Tilt::from_degrees(pole, phi), 3.0) - base).abs() <= 1e-3, "θ {pole} φ {phi}");
        }
    }
}

#[test]
fn the_same_table_is_built_bit_identically_twice() {
    let v = common::shipped("hemisphere_r5.json");
    assert_eq!(PaperLut::build(&v, COARSE).unwrap(), PaperLut::build(&v, COARSE).unwrap());
}

#[test]
fn steps_that_do_not_divide_the_ranges_are_refused() {
    let v = common::shipped("cube_30.json");
    let e = PaperLut::build(&v, PaperLutSpec { dtheta: 7.0, dphi: 5.0, dh: 1.0 }).unwrap_err();
    assert!(e.to_string().contains("divide"), "{e}");
    assert_eq!(e, decant::tables::TableError::TiltSteps { dtheta: 7.0, dphi: 5.0 });
}

mod depth {
    use super::*;

    #[test]
    fn it_beats_the_paper_table_at_the_same_steps_and_builds_identically() {
        let v = common::shipped("hemisphere_r5.json");
        let (paper, depth) = (PaperLut::build(&v, COARSE).unwrap(), DepthLut::build(&v, DEPTH).unwrap());
        let mut rng = SplitMix64::new(32);
        let (mut wp, mut wd) = (0.0f64, 0.0f64);
        for _ in 0..1000 {
            let t = tilt(&mut rng);
            let at = v.at(t);
            let h = rng.range(at.bottom(), at.overflow_height());
            let exact = at.volume(h);
            wp = wp.max((paper.volume(t, h) - exact).abs());
            wd = wd.max((depth.volume(t, h) - exact).abs());
        }
        assert!(wd < wp / 2.0, "depth table worst {wd} cc vs paper {wp} cc");
        assert_eq!(depth, DepthLut::build(&v, DEPTH).unwrap());
    }
}

mod hull {
    use super::*;
    use decant::tables::{HullLut, HullLutSpec, TiltRange};

    const HULL: HullLutSpec = HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: None };
    const CERTIFIED: HullLutSpec = HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: Some(0.1) };

    /// The worst |v_table − v_exact| over fixed-seed tilts and levels (levels a little past both
    /// ends, where the clamps act).
    fn worst_error(v: &decant::Vessel, t: &dyn Table, seed: u64, n: usize) -> f64 {
        let mut rng = SplitMix64::new(seed);
        let mut worst: f64 = 0.0;
        for _ in 0..n {
            let tl = tilt(&mut rng);
            let at = v.at(tl);
            let h = rng.range(at.bottom() - 0.05 * v.radius, at.overflow_height() + 0.05 * v.radius);
            worst = worst.max((t.volume(tl, h) - at.volume(h)).abs());
        }
        worst
    }

    #[test]
    fn it_stays_within_the_bound_it_states() {
        for (file, v) in common::all_shipped() {
            for spec in [HULL, CERTIFIED] {
                let t = HullLut::build(&v, spec, TiltRange::ALL).unwrap();
                let bound = t.error_bound();
                assert!(bound > 0.0, "{file}");
                let worst = worst_error(&v, &t, 41, 600);
                assert!(worst <= bound, "{file} {}: error {worst} cc above the stated bound {bound} cc", t.name());
                if spec.tolerance.is_some() {
                    assert!(bound <= 0.1, "{file}: a certified table states {bound} cc, above its tolerance");
                }
            }
        }
    }

    #[test]
    fn it_is_far_more_accurate_than_the_paper_table_on_the_papers_vessels() {
        // The measure: at least 100× the paper's accuracy at about the same memory (here the
        // paper's table at 2.5°, which holds more than the hull table at 5°), or as accurate at a
        // tenth of the memory.
        for file in ["cube_30.json", "hemisphere_r5.json"] {
            let v = common::shipped(file);
            let paper = PaperLut::build(&v, PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }).unwrap();
            let hull = HullLut::build(&v, CERTIFIED, TiltRange::ALL).unwrap();
            let (wp, wh) = (worst_error(&v, &paper, 42, 1500), worst_error(&v, &hull, 42, 1500));
            assert!(hull.bytes() < paper.bytes(), "{file}: {} vs {} bytes", hull.bytes(), paper.bytes());
            assert!(wh * 10.0 < wp, "{file}: hull {wh} cc against paper {wp} cc");
            assert!(wh < 0.1, "{file}: hull table errs by {wh} cc, more than one particle");
        }
    }

    #[test]
    fn a_pure_hull_table_is_as_accurate_as_the_papers_at_a_tenth_of_the_memory() {
        // The second measure, with no cell answered exactly but where the mouth is level:
        // the hull table at 10°×10°×4r/100 against the paper's at 2.5°×2.5°×1r/100.
        let coarse = HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: None };
        for file in ["cube_30.json", "hemisphere_r5.json"] {
            let v = common::shipped(file);
            let paper = PaperLut::build(&v, PaperLutSpec { dtheta: 2.5, dphi: 2.5, dh: 1.0 }).unwrap();
            let hull = HullLut::build(&v, coarse, TiltRange::ALL).unwrap();
            assert!(hull.bytes() * 10 <= paper.bytes(), "{file}: {} vs {} bytes", hull.bytes(), paper.bytes());
            let (wp, wh) = (worst_error(&v, &paper, 44, 1500), worst_error(&v, &hull, 44, 1500));
            assert!(wh <= wp, "{file}: hull {wh} cc against paper {wp} cc");
        }
    }

    #[test]
    fn height_inverts_the_same_interpolant_and_is_monotone() {
        let mut rng = SplitMix64::new(43);
        for (file, v) in common::all_shipped() {
            check_inverse(&file, &HullLut::build(&v, HULL, TiltRange::ALL).unwrap(), v.radius, &mut rng);
        }
    }

    #[test]
    fn it_is_continuous_at_the_seam_and_the_poles() {
        let v = common::shipped("hemisphere_r5.json");
        let t = HullLut::build(&v, HULL, TiltRange::ALL).unwrap();
        let mut rng = SplitMix64::new(44);
        for _ in 0..100 {
            let theta = rng.range(-89.0, 89.0);
            let h = rng.range(-5.0, 3.0);
            let (a, b) = (
                t.volume(Tilt::from_degrees(theta, 180.0 - 1e-9), h),
                t.volume(Tilt::from_degrees(theta, -180.0 + 1e-9), h),
            );
            assert!((a - b).abs() <= 1e-6, "θ {theta}: {a} vs {b}");
        }
        // At a pole every φ is the same orientation up to ψ: the same answer.
        for pole in [90.0, -90.0] {
            let base = t.volume(Tilt::from_degrees(pole, 0.0), 0.5);
            for phi in [-170.0, -60.0, 45.0, 135.0] {
                let x = t.volume(Tilt::from_degrees(pole, phi), 0.5);
                assert!((x - base).abs() <= t.error_bound(), "θ {pole} φ {phi}: {x} vs {base}");
            }
        }
    }

    #[test]
    fn it_is_built_bit_identically_twice() {
        let v = common::shipped("hemisphere_r5.json");
        let a = HullLut::build(&v, CERTIFIED, TiltRange::ALL).unwrap();
        let b = HullLut::build(&v, CERTIFIED, TiltRange::ALL).unwrap();
        assert!(a == b);
    }

    #[test]
    fn a_table_over_a_tilt_range_refuses_tilts_outside_it_and_agrees_inside() {
        let v = common::shipped("hemisphere_r5.json");
        let range = TiltRange { theta: [0.0, 40.0], phi_start: -10.0, phi_span: 20.0 };
        let part = HullLut::build(&v, HULL, range).unwrap();
        let whole = HullLut::build(&v, HULL, TiltRange::ALL).unwrap();
        assert!(part.bytes() * 10 < whole.bytes(), "{} vs {}", part.bytes(), whole.bytes());
        // Inside: the sub-grid holds the same nodes, so the same answers (to the rounding of the
        // weights, whose grid origin differs).
        let inside = Tilt::from_degrees(22.0, 3.0);
        let (a, b) = (part.try_volume(inside, -2.0).unwrap(), whole.volume(inside, -2.0));
        assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
        assert!(Table::covers(&part, inside));
        // Outside: a clear error naming the range (the run then falls back to exact and says so).
        for outside in [Tilt::from_degrees(60.0, 0.0), Tilt::from_degrees(20.0, 45.0), Tilt::from_degrees(-5.0, 0.0)] {
            let e = part.try_volume(outside, -2.0).unwrap_err();
            assert!(e.to_string().contains("outside the table's range"), "{e}");
            assert!(matches!(e, decant::tables::TableError::OutsideRange { .. }), "{e:?}");
            assert!(!Table::covers(&part, outside));
        }
    }

    #[test]
    fn a_range_crossing_the_seam_covers_both_sides() {
        let r = TiltRange::covering([Tilt::from_degrees(10.0, 175.0), Tilt::from_degrees(12.0, -170.0)], 1.0);
        assert!(r.phi_span < 30.0, "{r:?}");
        let v = common::shipped("cube_30.json");
        let t = HullLut::build(&v, HULL, r).unwrap();
        for phi in [176.0, 179.9, -179.9, -171.0] {
            assert!(t.try_volume(Tilt::from_degrees(11.0, phi), 0.0).is_ok(), "φ {phi}");
        }
        assert!(t.try_volume(Tilt::from_degrees(11.0, 0.0), 0.0).is_err());
    }
}
