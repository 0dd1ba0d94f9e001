//! Swinging liquid (issue 14): the surface perpendicular to g − a, against closed forms.

use decant::session::{self, Session};
use decant::simulation::{Event, Options, World};
use glam::DVec3;

use crate::common;

const G: f64 = 980.665;

/// A recorded pose CSV at 100 Hz for `seconds` s: C(t) = `path(t)`, upright.
fn csv(name: &str, seconds: f64, path: impl Fn(f64) -> DVec3) -> String {
    let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for k in 0..=(seconds * 100.0).round() as usize {
        let t = k as f64 / 100.0;
        let c = path(t);
        s += &format!("{t},{},{},{},1,0,0,0\n", c.x, c.y, c.z);
    }
    common::scratch(name, &s).to_str().unwrap().to_string()
}

fn session(name: &str, shape: &str, volume: f64, pose_csv: &str, surface: &str, frames: u64) -> Session {
    let json = format!(
        r#"{{ "frame_rate": 60, "frames": {frames}, "exchange_rate": 10, "vessels": [ {{ "id": "cup",
              "shape": "{}/{shape}", "volume": {volume}, "pose": "{pose_csv}", "surface": {surface} }} ] }}"#,
        common::vessels_dir().display()
    );
    let path = common::scratch(name, &json);
    session::file::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn tilt(w: &World) -> f64 {
    DVec3::from(w.vessels[0].normal).angle_between(DVec3::Y)
}

#[test]
fn at_constant_horizontal_acceleration_the_quasi_static_surface_tilts_by_atan_a_over_g() {
    let a = 400.0;
    let path = csv("accel.csv", 2.0, |t| DVec3::new(0.5 * a * t * t, 0.0, 0.0));
    let s = session("accel_qs.json", "cylinder_cup.json", 100.0, &path, r#""quasi-static""#, 100);
    let mut w = World::new(&s, Options::default());
    for _ in 0..s.frames {
        w.step();
        // A least-squares quadratic through exact quadratic samples is exact: so is the tilt.
        let acc = DVec3::from(w.vessels[0].acceleration);
        assert!((acc - DVec3::new(a, 0.0, 0.0)).length() < 1e-6, "frame {}: {acc:?}", w.frame);
        assert!((tilt(&w) - (a / G).atan()).abs() < 1e-9, "frame {}: {}", w.frame, tilt(&w));
        // The liquid leans back, away from the acceleration.
        assert!(w.vessels[0].normal[0] > 0.0);
    }
    // The default level surface does not tilt at all.
    let s = session("accel_level.json", "cylinder_cup.json", 100.0, &path, r#""level""#, 100);
    let mut w = World::new(&s, Options::default());
    w.step();
    assert_eq!(w.vessels[0].normal, [0.0, 1.0, 0.0]);
}

#[test]
fn a_swinging_surface_overshoots_and_settles_at_the_quasi_static_tilt_with_its_damping() {
    let a = 400.0;
    let path = csv("accel_swing.csv", 6.0, |t| DVec3::new(0.5 * a * t * t, 0.0, 0.0));
    let target = (a / G).atan();
    let surface = r#"{ "swinging": { "frequency_hz": 2, "damping": 0.2 } }"#;
    let s = session("accel_swing.json", "cylinder_cup.json", 100.0, &path, surface, 360);
    let mut w = World::new(&s, Options::default());
    let mut tilts = Vec::new();
    for _ in 0..s.frames {
        w.step();
        tilts.push(tilt(&w));
    }
    // It starts at rest at the quasi-static tilt (the acceleration is constant from t = 0), so
    // no swing at all: start it from level instead by a step in acceleration.
    assert!(tilts.iter().all(|t| (t - target).abs() < 1e-6), "constant from the start: stays");
    // A step: at rest for 1 s, then the constant acceleration.
    let path = csv("step_swing.csv", 7.0, |t| {
        let u = (t - 1.0).max(0.0);
        DVec3::new(0.5 * a * u * u, 0.0, 0.0)
    });
    let s = session("step_swing.json", "cylinder_cup.json", 100.0, &path, surface, 420);
    let mut w = World::new(&s, Options::default());
    let mut tilts = Vec::new();
    for _ in 0..s.frames {
        w.step();
        tilts.push(tilt(&w));
    }
    let most = tilts.iter().copied().fold(0.0, f64::max);
    // A damped oscillator released from 0 overshoots by exp(−ζπ/√(1 − ζ²)) of the step (the
    // small-angle, linear response): 52.7% for ζ = 0.2; the window's smoothing rounds the step.
    let over = (-0.2 * std::f64::consts::PI / (1.0f64 - 0.04).sqrt()).exp();
    assert!(most > target * (1.0 + 0.8 * over) && most < target * (1.0 + over + 0.05), "peak {most} for {target}");
    let end = *tilts.last().unwrap();
    assert!((end - target).abs() < 1e-3 * target, "settles: {end} against {target}");
}

#[test]
fn a_box_accelerated_sideways_spills_only_above_a_star_and_then_keeps_the_box_below_its_rim_plane() {
    // The 10 cm box filled to h₀ = 6: a* = 2 g (d − h₀) / w = 784.5 cm/s².
    let (w_, d, h0) = (10.0, 10.0, 6.0);
    let a_star = 2.0 * G * (d - h0) / w_;
    for (a, spills) in [(0.9 * a_star, false), (900.0, true)] {
        let path = csv(&format!("box_{a}.csv"), 2.0, |t| DVec3::new(0.5 * a * t * t, 10.0, 0.0));
        let s = session(&format!("box_{a}.json"), "stability/box_10.json", 600.0, &path, r#""quasi-static""#, 120);
        let mut world = World::new(&s, Options::default());
        for _ in 0..s.frames {
            world.step();
            let err = world.conservation_error();
            assert!(err.abs() <= 1e-9 * world.supplied());
        }
        let held = world.vessels[0].volume;
        if spills {
            // The plane through the trailing rim edge, tilted by tan α = a/g: w·D·(d − w·a/(2g)).
            let want = w_ * 10.0 * (d - w_ * a / (2.0 * G));
            assert!(held >= want - 1e-9 && held < want + 0.1, "a {a}: holds {held} against {want}");
            assert!(world.totals.spilled > 0);
        } else {
            assert_eq!(world.totals.spilled, 0, "a {a} < a* {a_star}: nothing spills");
            assert_eq!(held, 600.0);
        }
    }
}

#[test]
fn in_free_fall_the_surface_keeps_its_last_tilt_and_falling_faster_than_g_empties_the_cup() {
    // Released at t = 0.5 s: C falls freely (a = −g ŷ) after resting.
    let path = csv("free_fall.csv", 1.0, |t| {
        let u = (t - 0.5).max(0.0);
        DVec3::new(0.0, 100.0 - 0.5 * G * u * u, 0.0)
    });
    let s = session("free_fall.json", "cylinder_cup.json", 100.0, &path, r#""quasi-static""#, 60);
    let mut w = World::new(&s, Options::default());
    let mut falls = 0;
    for _ in 0..s.frames {
        let r = w.step();
        falls += r.events.iter().filter(|e| matches!(e, Event::FreeFall { .. })).count();
        assert!(tilt(&w) < 1e-9, "the normal stays up");
    }
    assert_eq!(falls, 1, "one event when the fall begins");
    assert_eq!(w.vessels[0].volume, 100.0, "nothing leaves an upright cup in free fall");
    // Pulled down at 2 g: g − a points up, the liquid leaves through the mouth (the normal flips).
    let path = csv("down_2g.csv", 1.0, |t| {
        let u = (t - 0.5).max(0.0);
        DVec3::new(0.0, 100.0 - G * u * u, 0.0)
    });
    let s = session("down_2g.json", "cylinder_cup.json", 100.0, &path, r#""quasi-static""#, 60);
    let mut w = World::new(&s, Options::default());
    let mut by_swing = false;
    for _ in 0..s.frames {
        by_swing |= w.step().events.iter().any(|e| matches!(e, Event::SpillBySwing { .. }));
    }
    assert!(w.vessels[0].volume < 0.1, "it empties: {}", w.vessels[0].volume);
    assert!(by_swing, "the spill is said to be the surface's, not a tilt's");
}

#[test]
fn cubic_keys_give_a_finite_acceleration_the_splines_second_derivative() {
    let json = format!(
        r#"{{ "frame_rate": 60, "frames": 120, "vessels": [ {{ "id": "cup", "shape": "{}/cylinder_cup.json",
              "volume": 100, "surface": "quasi-static", "interpolation": "cubic",
              "pose": [ {{ "t": 0, "center": [0, 0, 0] }}, {{ "t": 1, "center": [10, 0, 0] }}, {{ "t": 2, "center": [10, 0, 0] }} ] }} ] }}"#,
        common::vessels_dir().display()
    );
    let s = session::file::load(&common::scratch("cubic.json", &json)).unwrap();
    // Natural spline through (0, 0), (1, 10), (2, 10) in x: m₁ = 6·(0 − 10)/(2·2) = −15, so the
    // acceleration runs linearly 0 → −15 → 0 (cm/s²) and x(0.5) = 5 + (−15)(0.5³ − 0.5)/6 = 5.9375.
    let track = &s.vessels[0].track;
    assert!((track.at(0.5).center.x - 5.9375).abs() < 1e-12, "{}", track.at(0.5).center.x);
    let mut w = World::new(&s, Options::default());
    for _ in 0..s.frames {
        w.step();
        let t = w.time();
        let want = if t <= 1.0 {
            -15.0 * t
        } else if t < 2.0 {
            -15.0 * (2.0 - t)
        } else {
            0.0
        };
        assert!((w.vessels[0].acceleration[0] - want).abs() < 1e-9, "t {t}: {:?}", w.vessels[0].acceleration);
    }
    let bad = json.replace(r#""interpolation": "cubic""#, r#""interpolation": "spline""#);
    let e = session::file::load(&common::scratch("bad_cubic.json", &bad)).unwrap_err();
    assert!(e.location.contains("interpolation") && !e.fix.is_empty(), "{e}");
}

#[test]
fn the_shipped_carry_spills_from_its_swinging_surface_without_ever_tilting() {
    let s = session::file::load(&common::recordings_dir().join("swinging_carry.json")).unwrap();
    let mut w = World::new(&s, Options::default());
    let mut by_swing = 0;
    for _ in 0..s.frames {
        let r = w.step();
        assert_eq!(w.vessels[0].pose.rotation, glam::DQuat::IDENTITY, "never tilted");
        by_swing += r.events.iter().filter(|e| matches!(e, Event::SpillBySwing { .. })).count();
    }
    assert!(w.totals.spilled > 0 && by_swing > 0, "{} spilled, {by_swing} swing events", w.totals.spilled);
    assert!(tilt(&w) < 1e-3, "at rest again at the end, the surface is level: {}", tilt(&w));
}

#[test]
fn a_glitch_in_a_recording_is_reported_and_does_not_throw_the_liquid_out() {
    // At rest, but one sample jumped 5 cm sideways (and back).
    let path = csv("glitch.csv", 2.0, |t| {
        let jumped = (t - 1.0).abs() < 1e-9;
        DVec3::new(if jumped { 5.0 } else { 0.0 }, 20.0, 0.0)
    });
    let s = session("glitch.json", "cylinder_cup.json", 450.0, &path, r#""quasi-static""#, 120);
    let mut w = World::new(&s, Options::default());
    let mut glitches = Vec::new();
    let mut most: f64 = 0.0;
    for _ in 0..s.frames {
        for e in w.step().events {
            if let Event::PoseGlitch { time, jump_cm, .. } = e {
                glitches.push((time, jump_cm));
            }
        }
        most = most.max(tilt(&w));
    }
    assert_eq!(glitches.len(), 1, "{glitches:?}");
    assert!((glitches[0].0 - 1.0).abs() < 1e-9 && (glitches[0].1 - 5.0).abs() < 1e-9, "{glitches:?}");
    assert_eq!(w.totals.spilled, 0, "the liquid stays in");
    assert!(most < 1e-9, "the surface does not tilt: {most}");
    // The same jump with the glitch kept in the fit would tilt it: the window's quadratic through a
    // 5 cm spike of one sample has |a| of hundreds of cm/s².
    let track = &s.vessels[0].track;
    let raw = decant::swing::acceleration(track, 1.0, 1.0 / 60.0, s.vessels[0].smoothing_s);
    assert!(raw.length() > 100.0, "{raw:?}");
    // Real jitter is not a glitch: none in the shipped recorded session.
    let rec = session::file::load(&common::recordings_dir().join("recorded_pour.json")).unwrap();
    assert!(decant::swing::glitches(&rec.vessels[0].track, 0.15).is_empty());
}

#[test]
fn communicating_vessels_carried_at_constant_acceleration_stand_at_one_tilted_plane() {
    // The two boxes joined by a pipe, 1000 cc, carried along +x at a = 200 cm/s² (quasi-static:
    // at rest at the tilt from t = 0): one body through all three parts whose surface is the
    // plane n·x = L, n ∝ (a, g, 0), holding 1000 cc — L solved here from the boxes' closed form.
    let a = 200.0;
    let path = csv("accel_pair.csv", 2.0, |t| DVec3::new(0.5 * a * t * t, 20.0, 0.0));
    let s = session("accel_pair.json", "compound/communicating.json", 1000.0, &path, r#""quasi-static""#, 90);
    let centre = s.vessels[0].vessel.center;
    let n = DVec3::new(a, G, 0.0).normalize();
    let boxes = [
        ([0.0, 0.0, 0.0], [10.0, 15.0, 10.0]),
        ([10.0, 0.0, 4.0], [20.0, 2.0, 6.0]),
        ([20.0, 0.0, 0.0], [30.0, 15.0, 10.0]),
    ];
    let c = centre.to_array();
    let local = |p: [f64; 3]| [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
    let held = |level: f64| -> Vec<f64> {
        boxes.iter().map(|(lo, hi)| crate::compound::box_below(local(*lo), local(*hi), n, level)).collect()
    };
    let (mut lo, mut hi) = (-100.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if held(mid).iter().sum::<f64>() < 1000.0 { lo = mid } else { hi = mid }
    }
    let level = 0.5 * (lo + hi);
    let sides = held(level);
    assert!(sides[0] > sides[2] + 100.0, "the liquid leans back: {sides:?}");
    let mut w = World::new(&s, Options::default());
    for _ in 0..s.frames {
        w.step();
        let st = &w.vessels[0];
        assert!((DVec3::from(st.normal) - n).length() < 1e-9, "frame {}: the surface normal", w.frame);
        assert_eq!(st.bodies.len(), 1, "frame {}: one body: {:?}", w.frame, st.bodies);
        assert_eq!(st.bodies[0].parts, vec![0, 1, 2]);
        assert!((st.volume - 1000.0).abs() < 1e-9, "nothing spills");
        assert!(
            (st.bodies[0].level - level).abs() < 1e-9,
            "frame {}: level {} against {level}",
            w.frame,
            st.bodies[0].level
        );
    }
}
