//! The paper's look-up table against the exact functions.

mod common;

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
    assert!(e.contains("divide"), "{e}");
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
