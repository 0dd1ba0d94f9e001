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
        // The issue's measure: at least 100× the paper's accuracy at about the same memory (here the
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
        // The issue's second measure, with no cell answered exactly but where the mouth is level:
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

    #[test]
    fn a_table_over_every_tilt_answers_between_its_last_phi_node_and_180_degrees_from_that_cell() {
        // The cell from φ = 175° to 180° wraps to the first column: a query there through the
        // range-checked lookup (as runs ask) must read that cell, as the plain one does, and
        // stay within the bound against exact (it once read the cell at φ0 instead).
        for (file, v) in common::all_shipped() {
            let t = HullLut::build(&v, HULL, TiltRange::ALL).unwrap();
            for phi in [175.5, 177.5, 179.9] {
                let tilt = Tilt::from_degrees(25.0, phi);
                let at = v.at(tilt);
                let h = 0.5 * (at.bottom() + at.overflow_height());
                let (checked, plain) = (t.try_volume(tilt, h).unwrap(), t.volume(tilt, h));
                assert_eq!(checked.to_bits(), plain.to_bits(), "{file} φ {phi}: {checked} against {plain}");
                assert!((checked - at.volume(h)).abs() <= t.error_bound(), "{file} φ {phi}");
            }
        }
    }
}

/// Compound vessels' tables, one per part (issue 13), against the exact hulls.
mod parts {
    use super::*;
    use decant::tables::{HullLutSpec, PartsLut, TiltRange};
    use decant::vessel::functions::hull_below;
    use decant::vessel::pockets::{PartTable, volume_and_area};

    const fn spec(d: f64) -> HullLutSpec {
        HullLutSpec { dtheta: d, dphi: d, dh: 1.0, tolerance: Some(0.1) }
    }
    /// A pour's tilts: from upright to lying on its side and a little out of the plane of the pour.
    const RANGE: TiltRange = TiltRange { theta: [-10.0, 10.0], phi_start: 0.0, phi_span: 90.0 };

    fn compound(file: &str, thickness: f64) -> decant::Vessel {
        let mut json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(common::vessels_dir().join("compound").join(file)).unwrap())
                .unwrap();
        json["thickness"] = thickness.into();
        let path = common::scratch(&format!("parts_{thickness}_{file}"), &json.to_string());
        decant::vessel::file::load_compound(&path).unwrap().unwrap().vessel
    }

    #[test]
    fn part_tables_stay_within_the_bound_they_state_for_any_body_and_the_outer_solid() {
        let mut rng = SplitMix64::new(51);
        // The big boxes need finer tilt steps for one particle (their vertices sweep farther, and
        // most of their cells still answer exactly): the least fraction of tilts answered. The
        // L channel's tables answered 3.5% of its tilts while its cells were checked at five
        // tilts, 2.0% since their edges' middles are checked too.
        for (file, thickness, step, least) in [
            ("bottle.json", 0.0, 1.0, 0.5),
            ("erlenmeyer.json", 0.0, 1.0, 0.5),
            ("ice_tray.json", 0.0, 1.0, 0.5),
            ("l_channel.json", 0.0, 0.5, 0.015),
            ("communicating.json", 0.3, 0.5, 0.5),
        ] {
            let v = compound(file, thickness);
            let c = v.compound().unwrap();
            let lut = PartsLut::build(&v, spec(step), RANGE, true).unwrap();
            let bound = lut.error_bound();
            assert!(bound > 0.0 && bound <= 0.1, "{file}: states {bound} cc, not within one particle");
            let (cells, stiff) = lut.stiff_cells();
            assert!(stiff < cells, "{file}: every cell answers exactly");
            let (mut answered, mut worst, mut worst_outer) = (0, 0.0f64, 0.0f64);
            for _ in 0..1500 {
                let tilt = Tilt::from_degrees(rng.range(-10.0, 10.0), rng.range(0.0, 90.0));
                let up = tilt.up_in_vessel();
                let Some(at) = lut.at(up) else {
                    assert!(lut.is_stiff_at(tilt), "{file}: a covered tilt that is not stiff answers");
                    continue;
                };
                answered += 1;
                // Any set of parts (a body is one), at any level over the cavity's heights.
                let mask: Vec<bool> = (0..c.parts.len()).map(|_| rng.range(0.0, 1.0) < 0.6).collect();
                let (lo, hi) = c.extent(up);
                let level = rng.range(lo - 0.05 * v.radius, hi + 0.05 * v.radius);
                let exact = volume_and_area(c, up, &mask, level, None).0;
                worst = worst.max((at.below(&|k| mask[k], level).0 - exact).abs());
                if thickness > 0.0 {
                    let located = lut.locate(tilt).unwrap();
                    let (table, _) = located.outer(level).expect("outer solids tabulated");
                    worst_outer = worst_outer.max((table - c.outer_below(up, level).0).abs());
                }
            }
            let fraction = answered as f64 / 1500.0;
            eprintln!("{file}: the part tables answer {fraction:.3} of the tilts, worst {worst:.2e} of {bound:.2e} cc");
            assert!(fraction >= least, "{file}: the table answers only {answered} of 1500 tilts");
            assert!(worst <= bound, "{file}: a body errs by {worst} cc, above the stated {bound} cc");
            assert!(worst_outer <= bound, "{file}: the outer solid errs by {worst_outer} cc, above {bound} cc");
        }
    }

    #[test]
    fn a_part_table_answers_exactly_where_a_face_is_level() {
        // Upright, every box of the tray has level floors and lids, every slab of the bottle
        // level ends: the cells around upright hand the bodies to the exact hulls; tilted by
        // 30° in the plane of the pour, the tables answer.
        for file in ["ice_tray.json", "bottle.json"] {
            let v = compound(file, 0.0);
            let lut = PartsLut::build(&v, spec(1.0), RANGE, false).unwrap();
            assert!(lut.is_stiff_at(Tilt::from_degrees(0.3, 0.3)), "{file}");
            assert!(lut.at(glam::DVec3::Y).is_none(), "{file}");
            assert!(lut.at(Tilt::from_degrees(0.5, 30.5).up_in_vessel()).is_some(), "{file}");
        }
    }

    #[test]
    fn a_bottle_tilted_slowly_to_75_degrees_with_part_tables_holds_its_least_vm_to_one_particle_and_its_bound() {
        let s = common::scratch_session(
            "bottle_tilt_tables.json",
            r#"{ "frame_rate": 60, "frames": 540, "exchange_rate": 10, "vessels": [ { "id": "bottle",
                  "shape": "VESSELS/compound/bottle.json", "volume": 600,
                  "pose": [ { "t": 0, "center": [0, 0, 0] }, { "t": 9, "center": [0, 0, 0], "theta": 75 } ] } ] }"#,
        );
        let v = &s.vessels[0].vessel;
        let c = v.compound().unwrap();
        let range = decant::plan::choice::tilt_range(&s, 0, s.frames, 0.0).widened(0.5);
        let tables = decant::tables::VesselTables::build(
            v,
            decant::tables::Method::HullLut,
            decant::tables::Steps { dtheta: 0.5, dphi: 0.5, dh: 1.0 },
            range,
            false,
            0.1,
        )
        .unwrap();
        let bound = tables.cavity.error_bound().unwrap();
        assert!(bound <= 0.1 && tables.cavity.name().contains("per part"), "{} {bound}", tables.cavity.name());
        let lut = tables.parts.clone().unwrap();
        let mut w = decant::simulation::World::with_tables(
            &s,
            decant::simulation::Options::default(),
            vec![Some(std::sync::Arc::new(tables))],
        );
        let (mut least, mut tabled) = (f64::INFINITY, 0);
        for _ in 0..s.frames {
            w.step();
            let err = w.conservation_error();
            assert!(err.abs() <= 1e-9 * w.supplied(), "frame {}: error {err} cc", w.frame);
            let up = decant::tilt::up_in_vessel(w.vessels[0].pose.rotation);
            tabled += usize::from(lut.at(up).is_some());
            // Each body holds, at the level the tables gave it, the exact parts' volume there to
            // within the stated bound.
            for b in &w.vessels[0].bodies {
                let exact: f64 = b.parts.iter().map(|&k| hull_below(&c.parts[k], up, b.level).0).sum();
                assert!(
                    (b.volume - exact).abs() <= bound + 1e-9,
                    "frame {}: {} cc at a level holding {exact}",
                    w.frame,
                    b.volume
                );
            }
            least = least.min(c.max_volume(up));
            let (held, want) = (w.vessels[0].volume, least.min(600.0));
            assert!(
                held >= want - bound - 1e-9 && held < want + 0.1 + bound,
                "frame {}: holds {held}, least exact Vm so far {want}, bound {bound}",
                w.frame
            );
        }
        assert!(tabled > 270, "the part tables answered on {tabled} of 540 frames");
    }

    #[test]
    fn a_recorded_run_with_part_tables_logs_their_error_within_the_bound_it_reports() {
        let session = common::scratch(
            "bottle_tilt_tables_run.json",
            &r#"{ "frame_rate": 30, "frames": 150, "exchange_rate": 10, "vessels": [ { "id": "bottle",
                  "shape": "VESSELS/compound/bottle.json", "volume": 600,
                  "pose": [ { "t": 0, "center": [0, 0, 0] }, { "t": 5, "center": [0, 0, 0], "theta": 75 } ] } ] }"#
                .replace("VESSELS", common::vessels_dir().to_str().unwrap()),
        );
        let rrd = common::temp_dir("part_tables").join("run.rrd");
        let args = ["--vessel-functions", "hull-lut", "--dtheta", "1", "--dphi", "1", "--dh", "1"];
        let (s, r) = (session.to_str().unwrap(), rrd.to_str().unwrap());
        let run = common::decant(&[&["run", s, "--json", "--save", r][..], &args[..]].concat(), "");
        assert_eq!(run.code, 0, "{}", run.stderr);
        let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        let f = &v["functions"]["vessels"][0];
        assert_eq!(f["method"], "hull-lut", "{f}");
        let table = &f["table"];
        assert!(table["name"].as_str().unwrap().contains("per part"), "{table}");
        let bound = table["stated_bound"].as_f64().unwrap();
        assert!(bound > 0.0 && bound <= 0.1 && table["exact_cells"].as_f64().unwrap() < 0.5, "{table}");
        let log = decant::logging::readback::Logged::from_file(&rrd).unwrap();
        let errors = log.series("lut/bottle/error").expect("the table's error is plotted");
        assert!(errors.len() > 100, "{} frames", errors.len());
        assert!(errors.values().all(|e| e.abs() <= bound + 1e-9), "{errors:?}");
        assert!(errors.values().any(|e| *e != 0.0), "the tables answered somewhere");
    }
}
