//! Recordings read back with the Rerun SDK's own decoder: the logged quantities themselves.

mod common;

use std::path::{Path, PathBuf};

use decant::logging::readback::Logged;
use decant::logging::{Recorder, Sink};
use decant::session::bundle::Bundle;
use decant::session::{self, Session};
use decant::simulation::{Options, World};

fn shipped_sessions() -> Vec<Session> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files.iter().map(|p| session::file::load(p).unwrap_or_else(|e| panic!("{e}"))).collect()
}

/// Run `session` into a memory sink and decode what was logged.
fn record(session: &Session) -> Logged {
    let mut world = World::new(session, Options::default());
    let bundle = Bundle::of(session, vec!["test".into()], session.frames, "newton").unwrap();
    let mut rec = Recorder::open(&Sink::Memory, session, &world, &bundle).unwrap();
    for _ in 0..session.frames {
        let report = world.step();
        rec.frame(&world, Some(&report)).unwrap();
    }
    rec.finish().unwrap();
    Logged::from_messages(rec.take()).unwrap()
}

#[test]
fn the_logged_accounting_identity_holds_on_every_frame_of_every_session() {
    for s in shipped_sessions() {
        let log = record(&s);
        let series = |e: &str| log.series(e).unwrap_or_else(|| panic!("{}: nothing logged at {e}", s.name)).clone();
        let supplied = series("plots/liquid/supplied");
        let airborne = series("plots/liquid/airborne");
        let drained = series("plots/liquid/drained");
        let error = series("plots/liquid/conservation_error");
        let volumes: Vec<_> = s.vessels.iter().map(|v| series(&format!("plots/vessels/{}/volume", v.id))).collect();
        assert_eq!(supplied.len() as u64, s.frames + 1, "{}: one value per frame, frame 0 included", s.name);
        for (frame, sup) in &supplied {
            let held: f64 = volumes.iter().map(|v| v[frame]).sum();
            let lhs = held + airborne[frame] + drained[frame];
            assert!((lhs - sup).abs() <= 1e-9 * sup.max(1.0), "{} frame {frame}: {lhs} vs supplied {sup}", s.name);
            assert!((lhs - sup - error[frame]).abs() <= 1e-9 * sup.max(1.0), "{} frame {frame}: logged error", s.name);
        }
    }
}

#[test]
fn logged_particles_are_n_times_the_airborne_volume() {
    for s in shipped_sessions() {
        let log = record(&s);
        let Some(airborne) = log.series("plots/liquid/airborne") else { continue };
        let points = log.points.get("world/particles");
        for (frame, cc) in airborne {
            let n = points.and_then(|p| p.get(frame)).map_or(0, |p| p.len());
            let expected = (cc * s.exchange_rate).round() as usize;
            // Frames with no particles before any were emitted log no batch at all.
            if points.is_some_and(|p| p.contains_key(frame)) || expected > 0 {
                assert_eq!(n, expected, "{} frame {frame}", s.name);
            }
        }
    }
}

#[test]
fn the_logged_surface_has_the_area_a_at_the_logged_height() {
    use decant::vessel::functions::polygon_area;
    let s =
        session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/catch_hold_spill.json")).unwrap();
    let log = record(&s);
    let cup = &s.vessels[0];
    let strips = log.strips.get("world/vessels/cup/surface").expect("a surface is logged");
    let heights = log.series("plots/vessels/cup/height").unwrap();
    let mut checked = 0;
    for (frame, rings) in strips {
        let t = *frame as f64 * s.dt(); // the simulation's own clock
        let at = cup.vessel.oriented(cup.track.at(t).rotation);
        let ring: Vec<glam::DVec3> =
            rings[0][..rings[0].len() - 1].iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect();
        let a = at.area(heights[frame]);
        let pa = polygon_area(&ring, at.up());
        assert!((pa - a).abs() <= 1e-4 * a.max(1.0), "frame {frame}: polygon {pa} cm² vs A {a} cm²");
        checked += 1;
    }
    assert!(checked > 100, "{checked} surfaces");
}

#[test]
fn newton_uphold_converges_monotonically_in_the_log() {
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/uphold.json")).unwrap();
    let log = record(&s);
    let curves = log.strips2d.get("solver/uphold/tank/convergence").expect("the convergence history is logged");
    assert!(curves.len() > 10);
    for (frame, c) in curves {
        let r: Vec<f32> = c[0].iter().map(|p| p[1]).collect();
        // After the first step (which may only bracket), |residual| never grows.
        for w in r.windows(2).skip(1) {
            assert!(w[1] <= w[0] + 1e-6, "frame {frame}: {r:?}");
        }
    }
    assert!(log.series("solver/uphold/tank/iterations").is_some());
}

#[test]
fn streams_a_scene_lacks_are_not_logged() {
    let s =
        session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/catch_hold_spill.json")).unwrap();
    let log = record(&s);
    // One vessel: nothing can be dipped, so no solver and no displaced streams.
    assert!(!log.entities.iter().any(|e| e.starts_with("solver")), "{:?}", log.entities);
    assert!(!log.scalars.contains_key("plots/vessels/cup/displaced"));
    // The fixed tank's pose is logged once, not every frame.
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/skim.json")).unwrap();
    let log = record(&s);
    assert!(log.documents.contains_key("meta/bundle"));
    let mut frames_with_tank_transform = 0;
    // Transform3D isn't decoded; its overflow point is logged with it.
    if let Some(p) = log.points.get("world/vessels/tank/overflow") {
        frames_with_tank_transform = p.len();
    }
    assert_eq!(frames_with_tank_transform, 1);
}
