//! Recordings read back with the Rerun SDK's own decoder: the logged quantities themselves.

use crate::common::{self, shipped_sessions};

use std::path::Path;

use decant::interaction::uphold;
use decant::logging::bundle::Bundle;
use decant::logging::readback::Logged;
use decant::logging::{Recorder, Sink};
use decant::session::{self, Session};
use decant::simulation::{Flow, Observer};
use decant::{Prepared, Record, Setup, World, prepare};

/// Run `session` as `decant run` does into a memory sink and decode what was logged.
fn record(session: &Session) -> Logged {
    let record = Record::to(Sink::Memory, vec!["test".into()]);
    let mut run = Prepared::new(session, &Setup::frames(session.frames), Some(&record)).unwrap();
    run.run(&mut []).unwrap();
    Logged::from_messages(run.recorder.unwrap().take()).unwrap()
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
    assert!(checked > 20, "{checked} surfaces");
}

/// The surface is drawn again when the change is visible: on every frame, the surface shown (the
/// last one drawn) stands within the visible change of the true level, and its rim within it of
/// the true tilt's — and it is drawn far fewer times than there are frames.
#[test]
fn the_surface_shown_is_never_a_visible_change_off() {
    let s =
        session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/catch_hold_spill.json")).unwrap();
    let visible = decant::logging::session_visible_change(&s);
    let log = record(&s);
    let strips = log.strips.get("world/vessels/cup/surface").expect("a surface is logged");
    let heights = log.series("plots/vessels/cup/height").unwrap();
    let cup = &s.vessels[0];
    let up = |f: i64| cup.vessel.oriented(cup.track.at(f as f64 * s.dt()).rotation).up();
    let mut shown: Option<i64> = None;
    let (mut frames, mut worst) = (0, 0.0f64);
    for (&f, &h) in heights {
        if strips.contains_key(&f) {
            shown = Some(f);
        }
        if log.clears.get("world/vessels/cup/surface").is_some_and(|c| c.contains(&f)) {
            shown = None;
        }
        let Some(g) = shown else { continue };
        let (dh, rim) = ((heights[&g] - h).abs(), up(g).angle_between(up(f)) * cup.vessel.radius);
        // A surface waits at most LIQUID_WAIT_S with a smaller change.
        assert!(
            dh < visible && rim < visible,
            "frame {f}: the surface drawn at frame {g} is {dh} cm and {rim} cm off (visible {visible})"
        );
        worst = worst.max(dh);
        frames += 1;
    }
    assert!(frames > 300 && strips.len() * 3 < frames, "{} surfaces over {frames} frames", strips.len());
    assert!(worst > 0.0, "the level moves between drawn surfaces");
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
    assert_eq!(log.transforms["world/vessels/tank"].len(), 1);
    // Its overflow point is drawn at its own entity, in its frame, once: F of the upright tank
    // is on its rim.
    let f = &log.points["world/vessels/tank"];
    assert_eq!(f.len(), 1);
    let tank = &s.vessels.iter().find(|v| v.id == "tank").unwrap().vessel;
    let rim = tank.mouth_points();
    let p = f.values().next().unwrap()[0];
    assert!(
        rim.iter()
            .any(|m| (m.as_vec3().to_array().iter().zip(p).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max)) < 1e-5),
        "{p:?} is not a rim vertex"
    );
    assert!(!log.entities.iter().any(|e| e.ends_with("/overflow")), "{:?}", log.entities);
}

#[test]
fn a_saved_recording_reproduces_and_an_altered_vessel_is_found() {
    let dir = common::temp_dir("repro");
    let rrd = dir.join("skim.rrd");
    let run = common::decant(&["run", "recordings/skim.json", "--save", rrd.to_str().unwrap(), "--json"], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    let same = common::decant(&["reproduce", rrd.to_str().unwrap(), "--json"], "");
    assert_eq!(same.code, 0, "{}{}", same.stdout, same.stderr);
    let v: serde_json::Value = serde_json::from_str(&same.stdout).unwrap();
    assert_eq!(v["identical"], true);
    assert!(v["compared"].as_u64().unwrap() > 1000);

    // The same run, but the recording embeds a cup whose file was changed (radius 5 → 5.5).
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/skim.json")).unwrap();
    let mut bundle = Bundle::of(&s, vec!["decant".into(), "run".into()], s.frames, uphold::Method::Newton).unwrap();
    let key = bundle.files.keys().find(|k| k.ends_with("hemisphere_r5.json")).unwrap().clone();
    let text = bundle.files[&key].replace("\"radius\": 5.0", "\"radius\": 5.5");
    assert_ne!(text, bundle.files[&key]);
    bundle.files.insert(key, text);
    let altered = dir.join("altered.rrd");
    let mut run = prepare(&s, &Setup::frames(s.frames)).unwrap();
    bundle.functions = run.plan.functions.clone();
    let rec =
        Recorder::open(&Sink::File(altered.clone()), &s, &s.name, &run.world, &bundle, &run.plan, Default::default())
            .unwrap();
    run.recorder = Some(rec);
    run.run(&mut []).unwrap();
    drop(run);
    let diff = common::decant(&["reproduce", altered.to_str().unwrap(), "--json"], "");
    assert_eq!(diff.code, 1, "{}{}", diff.stdout, diff.stderr);
    let v: serde_json::Value = serde_json::from_str(&diff.stdout).unwrap();
    assert_eq!(v["identical"], false);
    let first = &v["first_difference"];
    // The bigger cup's Vm differs from frame 0 on.
    assert_eq!(first["frame"], 0, "{first}");
    assert!(first["entity"].as_str().unwrap().contains("cup"), "{first}");
}

#[test]
fn no_log_writes_nothing_and_spawn_without_a_viewer_saves_the_file() {
    let dir = common::temp_dir("sinks");
    let session = dir.join("s.json");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/uphold.json"))
        .unwrap()
        .replace("../vessels/", &format!("{}/", common::vessels_dir().display()));
    std::fs::write(&session, text).unwrap();
    let out = dir.join("out/uphold.rrd");
    let run = common::decant(&["run", session.to_str().unwrap(), "--no-log"], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(!out.exists());
    // A PATH without the viewer on it.
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_decant"))
        .args(["run", session.to_str().unwrap(), "--spawn"])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&child.stderr);
    assert_eq!(child.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("pip install rerun-sdk==0.36.3"), "{stderr}");
    assert!(out.exists(), "the file is still saved");
    let log = Logged::from_file(&out).unwrap();
    assert!(log.series("plots/vessels/tank/height").is_some());
}

#[test]
fn ctrl_c_stops_the_run_and_leaves_a_finished_recording() {
    let dir = common::temp_dir("interrupt");
    let rrd = dir.join("long.rrd");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_decant"))
        .args(["run", "recordings/catch_hold_spill.json", "--frames", "1000000", "--save", rrd.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is stepping (the recording exists), then interrupt.
    for _ in 0..200 {
        if rrd.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let log = Logged::from_file(&rrd).unwrap();
    let frames = log.series("plots/liquid/supplied").unwrap().len();
    assert!(frames > 1 && frames < 1_000_000);
    // The recording and the summary say where it stopped: frames 0..=n are logged.
    let said = format!("interrupted at frame {} of 1 000 000", decant::run::grouped(frames as u64 - 1));
    assert!(log.texts.iter().any(|(_, _, t)| t == &said), "{said} not in {:?}", log.texts);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&said), "{stdout}");
}

/// A test's hook: a failure injected before stepping frame `.0`.
struct FailAt(u64);

impl Observer<decant::Error> for FailAt {
    fn before_step(&mut self, world: &World) -> Flow {
        if world.frame + 1 == self.0 {
            panic!("a failure injected for tests before frame {}", self.0);
        }
        Flow::Go
    }
}

#[test]
fn a_run_that_fails_midway_keeps_the_recording_with_the_error() {
    let dir = common::temp_dir("fail");
    let rrd = dir.join("fail.rrd");
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/skim.json")).unwrap();
    let record = Record::to(Sink::File(rrd.clone()), vec!["test".into()]);
    let mut run = Prepared::new(&s, &Setup::frames(s.frames), Some(&record)).unwrap();
    let err = run.run(&mut [&mut FailAt(50)]).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    assert!(err.to_string().contains("internal error at frame 50"), "{err}");
    drop(run);
    let log = Logged::from_file(&rrd).unwrap();
    let err = log
        .texts
        .iter()
        .find(|(_, _, t)| t.contains("internal error at frame 50"))
        .expect("the error is in the recording");
    assert_eq!(err.0, 49, "logged at the last good frame");
    assert_eq!(log.series("plots/liquid/supplied").unwrap().len(), 50, "frames 0..=49 are there");
}

#[test]
fn every_shipped_recording_passes_rerun_rrd_verify() {
    let Ok(v) = std::process::Command::new("rerun").arg("--version").output() else {
        eprintln!("the Rerun viewer is not installed (pip install rerun-sdk==0.36.3): rrd verify skipped");
        return;
    };
    assert!(
        String::from_utf8_lossy(&v.stdout).contains("0.36"),
        "viewer version: {}",
        String::from_utf8_lossy(&v.stdout)
    );
    let dir = common::temp_dir("verify");
    let mut files = Vec::new();
    for s in shipped_sessions() {
        let rrd = dir.join(format!("{}.rrd", s.name));
        let run = common::decant(&["run", s.path.to_str().unwrap(), "--save", rrd.to_str().unwrap()], "");
        assert_eq!(run.code, 0, "{}", run.stderr);
        files.push(rrd);
    }
    let out = std::process::Command::new("rerun").args(["rrd", "verify"]).args(&files).output().unwrap();
    let all = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{all}");
    assert!(all.contains(&format!("{} files verified without error", files.len())), "{all}");
}

#[test]
fn a_run_with_a_table_logs_the_table_its_slices_and_its_error_and_reproduces() {
    let dir = common::temp_dir("lut");
    let rrd = dir.join("uphold_hull.rrd");
    let run = common::decant(
        &["run", "recordings/skim.json", "--vessel-functions", "hull-lut", "--save", rrd.to_str().unwrap(), "--json"],
        "",
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let cup = v["functions"]["vessels"].as_array().unwrap().iter().find(|f| f["id"] == "cup").unwrap().clone();
    assert_eq!(cup["method"], "hull-lut", "{cup}");
    let bound = cup["table"]["stated_bound"].as_f64().unwrap();
    assert!(bound > 0.0 && bound <= 0.1, "{cup}");
    let log = Logged::from_file(&rrd).unwrap();
    assert!(log.entities.iter().any(|e| e == "lut/cup"), "no table tensor: {:?}", log.entities);
    assert!(log.documents.keys().any(|k| k.contains("lut/cup/about")), "{:?}", log.documents.keys());
    // The logged error against exact stays within the table's stated bound on every frame.
    let errors = log.scalars.get("lut/cup/error").expect("the table's error is logged");
    assert!(errors.len() as u64 >= v["frames"].as_u64().unwrap());
    let worst = errors.values().fold(0.0f64, |w, e| w.max(e.abs()));
    assert!(worst <= bound, "logged table error {worst} cc above the stated bound {bound} cc");
    // The slice is a rising curve, and the level marker is logged.
    let slices = log.strips2d.get("lut/cup/slice").expect("slices are logged");
    for strip in slices.values().flatten() {
        assert!(strip.windows(2).all(|w| w[1][1] >= w[0][1] - 1e-3), "the slice falls somewhere");
    }
    // reproduce builds the same table from the bundle: identical.
    let same = common::decant(&["reproduce", rrd.to_str().unwrap(), "--json"], "");
    assert_eq!(same.code, 0, "{}{}", same.stdout, same.stderr);
    // An exact run logs no table streams.
    let plain = dir.join("skim_exact.rrd");
    let run = common::decant(
        &["run", "recordings/skim.json", "--vessel-functions", "exact", "--save", plain.to_str().unwrap()],
        "",
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let log = Logged::from_file(&plain).unwrap();
    assert!(!log.entities.iter().any(|e| e.starts_with("lut")), "{:?}", log.entities);
}

#[test]
fn the_plan_leaves_out_what_the_scene_cannot_need_and_changes_no_result() {
    let dir = common::temp_dir("plan");
    let (planned, everything) = (dir.join("planned.rrd"), dir.join("everything.rrd"));
    let session = "recordings/stability/empty_and_full.json";
    let a = common::decant(&["run", session, "--json", "--save", planned.to_str().unwrap()], "");
    let b = common::decant(&["run", session, "--json", "--no-plan", "--save", everything.to_str().unwrap()], "");
    assert_eq!((a.code, b.code), (0, 0), "{}{}", a.stderr, b.stderr);
    let (ja, jb): (serde_json::Value, serde_json::Value) =
        (serde_json::from_str(&a.stdout).unwrap(), serde_json::from_str(&b.stdout).unwrap());
    // The plan skips work and streams, never physics.
    assert_eq!(ja["state_hash"], jb["state_hash"]);
    // The full cup stands 50 cm from the others: only the tank and the bowl can interfere.
    assert_eq!(ja["plan"]["pairs"], serde_json::json!([[1, 2]]), "{}", ja["plan"]);
    assert_eq!(jb["plan"]["pairs"].as_array().unwrap().len(), 3);
    let left: Vec<String> =
        ja["plan"]["left_out"].as_array().unwrap().iter().map(|l| l.as_str().unwrap().to_string()).collect();
    assert!(left.iter().any(|l| l.contains("full and empty")), "{left:?}");
    let (la, lb) = (Logged::from_file(&planned).unwrap(), Logged::from_file(&everything).unwrap());
    assert!(!la.scalars.contains_key("plots/vessels/full/displaced"));
    assert!(la.scalars.contains_key("plots/vessels/bowl/displaced"));
    assert!(lb.scalars.contains_key("plots/vessels/full/displaced"));
    // The plan is in the recording's events.
    assert!(la.texts.iter().any(|t| t.2.contains("interfering pairs: empty × bowl")), "{:?}", la.texts);
    assert!(std::fs::metadata(&planned).unwrap().len() < std::fs::metadata(&everything).unwrap().len());
}

#[test]
fn run_plan_prints_the_plan_without_running() {
    let out = common::temp_dir("plan-only").join("never.rrd");
    let r = common::decant(
        &["run", "recordings/stability/closed_faucet.json", "--plan", "--save", out.to_str().unwrap()],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!out.exists(), "--plan must not run or record");
    assert!(r.stdout.contains("particles: none can exist"), "{}", r.stdout);
    assert!(r.stdout.contains("left out: particles"), "{}", r.stdout);
    // Its own 168 frames are answered exactly (a table would take longer to build than it saves);
    // stepped 200 000 frames, the cup takes its hull table (measured: 0.57 s against 0.61 exact;
    // at 20 000 frames the table still lost, 0.11 s against 0.09).
    for (frames, method) in [("168", "exact"), ("200000", "hull-lut")] {
        let j = common::decant(&["run", "recordings/uphold.json", "--frames", frames, "--plan", "--json"], "");
        let v: serde_json::Value = serde_json::from_str(&j.stdout).unwrap();
        assert_eq!(v["plan"]["pairs"], serde_json::json!([[0, 1]]));
        let lines = v["plan"]["lines"].as_array().unwrap();
        let cup = format!("functions of cup: {method}");
        assert!(lines.iter().any(|l| l.as_str().unwrap().starts_with(&cup)), "{frames}: {lines:?}");
    }
}

#[test]
fn the_blueprint_frames_every_vessel_at_every_frame_and_the_faucets() {
    for name in ["catch_hold_spill", "pour_between", "skim"] {
        let s = session::file::load(&common::recordings_dir().join(format!("{name}.json"))).unwrap();
        let log = record(&s);
        let active = log.active_blueprint.clone().expect("a blueprint is activated");
        let eyes: Vec<_> = log.eyes.iter().filter(|e| e.0 == active).collect();
        assert_eq!(eyes.len(), 1, "{name}: one eye for the 3-D view of the active layout: {:?}", log.eyes);
        let (eye, target) = (eyes[0].1, eyes[0].2);
        let (eye, target) = (glam::Vec3::from_array(eye).as_dvec3(), glam::Vec3::from_array(target).as_dvec3());
        assert!(eye.y > target.y, "{name}: seen from above");
        // Every vessel's enclosing sphere at every frame time, and every faucet, lies within a
        // cone of 25° half-angle about the line of sight (the viewer's field is wider).
        let axis = (target - eye).normalize();
        let within = |c: glam::DVec3, r: f64| {
            let d = c - eye;
            let along = d.dot(axis);
            let off = (d - along * axis).length();
            along > 0.0 && (off + r) / along <= 25f64.to_radians().tan()
        };
        for v in &s.vessels {
            for k in 0..=s.frames {
                let c = v.track.at(k as f64 * s.dt()).center;
                assert!(within(c, v.vessel.radius), "{name}: {} at frame {k} is out of the view", v.id);
            }
        }
        for f in &s.faucets {
            assert!(within(f.position, 0.0), "{name}: faucet {} is out of the view", f.id);
        }
    }
}

#[test]
fn the_views_name_only_streams_the_run_logs() {
    for s in shipped_sessions() {
        let log = record(&s);
        assert!(log.view_contents.len() >= 4, "{}: {:?}", s.name, log.view_contents);
        for filter in log.view_contents.iter().flatten() {
            // An exact path a view asks for (not a pattern) must be one the run logged.
            let Some(path) = filter.strip_prefix("+ /") else { continue };
            if path.contains('*') || path.contains('$') {
                continue;
            }
            assert!(log.entities.iter().any(|e| e == path), "{}: a view asks for {path}, which is not logged", s.name);
        }
    }
}

#[test]
fn the_active_layout_has_no_view_without_content() {
    for s in shipped_sessions() {
        let log = record(&s);
        let active = log.active_blueprint.clone().expect("a blueprint is activated");
        let origins: Vec<&str> =
            log.view_origins.iter().filter(|(b, _)| *b == active).map(|(_, o)| o.trim_start_matches('/')).collect();
        assert!(origins.contains(&"world") && origins.contains(&"events"), "{}: {origins:?}", s.name);
        for o in &origins {
            assert!(
                log.entities.iter().any(|e| e == o || e.starts_with(&format!("{o}/"))),
                "{}: the view at /{o} would stay empty",
                s.name
            );
        }
    }
}

/// What the world holds after each step, taken by an observer beside the recorder: per frame,
/// per vessel, (volume, height, Vm, centre, rotation).
#[derive(Default)]
struct Truth(std::collections::BTreeMap<i64, Vec<State>>);

/// A vessel's (volume, height, Vm, centre, rotation) at one frame.
type State = (f64, f64, f64, [f32; 3], [f32; 4]);

impl Truth {
    fn take(&mut self, world: &World) {
        let row = world
            .vessels
            .iter()
            .map(|v| {
                (
                    v.volume,
                    v.height,
                    v.max_volume,
                    v.pose.center.as_vec3().to_array(),
                    v.pose.rotation.as_quat().to_array(),
                )
            })
            .collect();
        self.0.insert(world.frame as i64, row);
    }
}

impl Observer<decant::Error> for Truth {
    fn after_step(&mut self, world: &World, _: &decant::simulation::StepReport) -> Result<(), decant::Error> {
        self.take(world);
        Ok(())
    }
}

/// The recording sends its scalars and transforms as columns in batches; read back, every
/// scalar is the world's value at every frame, and the transform in force at every frame (the
/// last one logged, as the viewer shows it) is the vessel's pose then, logged on every frame the
/// pose changed — on a tilting pour, a compound tray (stepped past a batch of frames, so its
/// series and their stretches of equal values are cut between batches) and a carried, swinging
/// cup.
#[test]
fn every_scalar_and_transform_read_back_is_the_worlds_at_every_frame() {
    for name in ["pour_between", "tray_fill", "swinging_carry"] {
        let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("recordings/{name}.json")))
            .unwrap();
        let frames = if name == "tray_fill" { decant::logging::BATCH_FRAMES + 200 } else { s.frames };
        let record = Record::to(Sink::Memory, vec!["test".into()]);
        let mut run = Prepared::new(&s, &Setup::frames(frames), Some(&record)).unwrap();
        let mut truth = Truth::default();
        truth.take(&run.world);
        run.run(&mut [&mut truth]).unwrap();
        let log = Logged::from_messages(run.recorder.unwrap().take()).unwrap();
        assert_eq!(truth.0.len() as u64, frames + 1, "{name}");
        for (j, sv) in s.vessels.iter().enumerate() {
            let series = |q: &str| log.series(&format!("plots/vessels/{}/{q}", sv.id)).unwrap().clone();
            let (volume, height, vm) = (series("volume"), series("height"), series("max_volume"));
            let transforms = log.transforms.get(&format!("world/vessels/{}", sv.id)).expect("transforms");
            let mut changes = 0;
            for (&f, row) in &truth.0 {
                let (v, h, m, c, q) = row[j];
                assert_eq!((volume[&f], height[&f], vm[&f]), (v, h, m), "{name} {} frame {f}", sv.id);
                let shown = transforms.range(..=f).next_back().map(|(_, t)| *t);
                assert_eq!(shown, Some((c, q)), "{name} {} frame {f}: the transform in force", sv.id);
                if f > 0 && (truth.0[&(f - 1)][j].3 != c || truth.0[&(f - 1)][j].4 != q) {
                    assert!(transforms.contains_key(&f), "{name} {} frame {f}: the pose changed", sv.id);
                    changes += 1;
                }
            }
            assert!(changes > 0 || transforms.len() == 1, "{name} {}", sv.id);
        }
    }
}

/// A compound vessel's liquid per part adds up to what it holds, on every frame (a full tray
/// may hold up to one particle over what its bodies' levels bound: the model spills whole
/// particles), and its fill is what it holds over its capacity.
#[test]
fn a_compound_vessels_parts_add_up_to_what_it_holds_on_every_frame() {
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/tray_fill.json")).unwrap();
    let log = record(&s);
    let tray = &s.vessels[0];
    let parts = tray.vessel.compound().expect("a compound vessel").parts.len();
    let volume = log.series(&format!("plots/vessels/{}/volume", tray.id)).unwrap();
    let fill = log.series(&format!("plots/vessels/{}/fill", tray.id)).unwrap();
    let per_part: Vec<_> =
        (0..parts).map(|k| log.series(&format!("plots/vessels/{}/parts/{k}/volume", tray.id)).unwrap()).collect();
    let capacity = tray.vessel.capacity();
    let mut held_in_two = 0;
    for (f, v) in volume {
        let sum: f64 = per_part.iter().map(|p| p[f]).sum();
        let over = v - sum;
        assert!(
            over >= -1e-6 * capacity && over <= 1.0 / s.exchange_rate + 1e-6 * capacity,
            "frame {f}: parts hold {sum} cc, the tray {v} cc"
        );
        assert_eq!(fill[f], v / capacity, "frame {f}");
        held_in_two += (per_part.iter().filter(|p| p[f] > 0.0).count() >= 2) as usize;
    }
    assert!(held_in_two > 0, "liquid stands in two parts at once on some frame");
}

/// `decant reproduce` unpacks a recording's files into a private folder of a random name, which is
/// gone afterwards whatever the work inside returns (issue 29: the folder was predictable, and
/// removed and re-created by name).
#[test]
fn a_bundle_unpacks_into_a_private_random_folder_that_is_removed_on_every_way_out() {
    let s = session::file::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/skim.json")).unwrap();
    let bundle = Bundle::of(&s, vec!["decant".into(), "run".into()], s.frames, uphold::Method::Newton).unwrap();
    let seen = |fail: bool| {
        bundle
            .in_temp_dir("reproduce", |session| {
                // The folder made for it (the session sits below, under its own relative path).
                let dir = session
                    .ancestors()
                    .find(|d| d.file_name().is_some_and(|n| n.to_string_lossy().starts_with("decant-reproduce-")))
                    .unwrap()
                    .to_path_buf();
                assert!(session.is_file(), "{session:?}");
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    let mode = std::fs::metadata(&dir).unwrap().permissions().mode() & 0o777;
                    assert_eq!(mode, 0o700, "{dir:?} is {mode:o}");
                }
                if fail { Err(decant::Error::Other(dir.display().to_string())) } else { Ok(dir) }
            })
            .unwrap_or_else(|e| std::path::PathBuf::from(e.to_string()))
    };
    let (a, b, failed) = (seen(false), seen(false), seen(true));
    assert_ne!(a, b, "two unpackings share a folder name");
    for d in [&a, &b, &failed] {
        assert!(d.to_string_lossy().contains("decant-reproduce-"), "{d:?}");
        assert!(!d.exists(), "{d:?} is left behind");
    }
}

#[test]
fn every_faucet_is_a_point_of_one_static_entity_at_its_position() {
    // Three faucets, one moving sideways: one entity holds them all, in the session's order.
    let s = common::scratch_session(
        "faucets.json",
        r#"{"frame_rate": 24, "frames": 6, "vessels": [], "faucets": [
            {"id": "a", "position": [0, 20, 0], "velocity": [0, 0, 0], "rate_cc_per_s": 10},
            {"id": "b", "position": [15, 25, -3], "velocity": [40, 0, 0], "rate_cc_per_s": 10},
            {"id": "c", "position": [-7, 30, 9], "velocity": [0, 0, 0], "rate_cc_per_s": 10}]}"#,
    );
    let log = record(&s);
    let points = &log.points["world/faucets"];
    let logged = points.get(&decant::logging::readback::STATIC).expect("the faucets are static");
    let want: Vec<[f32; 3]> = s.faucets.iter().map(|f| f.position.as_vec3().to_array()).collect();
    assert_eq!(logged, &want);
    assert_eq!(points.len(), 1, "logged once");
    assert!(!log.entities.iter().any(|e| e.starts_with("/world/faucets/")), "no entity per faucet: {:?}", log.entities);
}
