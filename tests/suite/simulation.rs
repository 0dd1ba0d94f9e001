//! The simulation: conservation, determinism, spill onset, uphold, skim, and bad sessions.

use crate::common;
use crate::common::scratch_session;

use decant::interaction::uphold::{self, Dipped, Ending, Method};
use decant::session::{self, Session};
use decant::simulation::{Event, Options, World};
use decant::tables::View;
use decant::vessel::shapes::Generate;
use decant::{Tilt, Vessel};
use glam::DQuat;

use crate::common::{recordings_dir as recordings, shipped_sessions};

#[test]
fn every_shipped_session_conserves_volume_on_every_frame() {
    for s in shipped_sessions() {
        let mut w = World::new(&s, Options::default());
        let (mut moved, mut displaced) = (0u64, false);
        for _ in 0..s.frames {
            let r = w.step();
            moved += r.caught.iter().sum::<u64>() + r.emitted + r.spilled.iter().sum::<u64>();
            displaced |= w.vessels.iter().any(|v| v.displaced > 0.0);
            let err = w.conservation_error();
            assert!(err.abs() <= 1e-9 * w.supplied(), "{} frame {}: error {err} cc", s.name, r.frame);
            assert!(w.vessels.iter().all(|v| v.volume >= -1e-9 && v.volume.is_finite()), "{}", s.name);
        }
        assert!(moved > 0 || displaced, "{}: nothing happened", s.name);
    }
}

#[test]
fn every_shipped_session_is_bit_identical_run_to_run() {
    for s in shipped_sessions() {
        let run = || {
            let mut w = World::new(&s, Options::default());
            (0..s.frames).for_each(|_| {
                w.step();
            });
            w.state_hash()
        };
        assert_eq!(run(), run(), "{}", s.name);
    }
}

/// A pinned hash of the final state of catch_hold_spill. It changes only when the simulation's
/// results change: if that was intended, run `decant run recordings/catch_hold_spill.json --json`,
/// check the summary, and paste its `state_hash` here. Last changed when the faucet's whole-
/// particle count stopped losing a particle to rounding (1440 emitted = 144 cc × 10, was 1439) and
/// catches were solved on the parabola (the same 1440 caught, 1372 spilled).
const CATCH_HOLD_SPILL_HASH: &str = "778198d2345b27cd";

#[test]
fn catch_hold_spill_final_state_is_pinned() {
    let s = session::file::load(&recordings().join("catch_hold_spill.json")).unwrap();
    let mut w = World::new(&s, Options::default());
    (0..s.frames).for_each(|_| {
        w.step();
    });
    let hash = format!("{:016x}", w.state_hash());
    assert_eq!(
        hash, CATCH_HOLD_SPILL_HASH,
        "the final state changed; if intended, update CATCH_HOLD_SPILL_HASH (see its doc)"
    );
}

#[test]
fn a_full_bowl_tilted_slowly_starts_spilling_where_vm_equals_its_volume() {
    let volume = 200.0;
    let s = scratch_session(
        "slow_tilt.json",
        r#"{ "frame_rate": 24, "frames": 480, "vessels": [ { "id": "cup", "shape": "VESSELS/hemisphere_r5.json",
              "volume": 200, "pose": [ { "t": 0, "center": [0, 0, 0] }, { "t": 20, "center": [0, 0, 0], "theta": 40 } ] } ] }"#,
    );
    let bowl = &s.vessels[0].vessel;
    // θ* with Vm(θ*) = 200 cc, by bisection on the exact functions.
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if bowl.at(Tilt::from_degrees(mid, 0.0)).max_volume() > volume { lo = mid } else { hi = mid }
    }
    let mut w = World::new(&s, Options::default());
    let mut onset = None;
    for _ in 0..s.frames {
        let r = w.step();
        let theta = 40.0 * r.time / 20.0;
        if r.spilled[0] > 0 {
            onset.get_or_insert(theta);
            // While spilling it holds Vm(θ), to less than one particle.
            let vm = bowl.at(Tilt::from_degrees(theta, 0.0)).max_volume();
            assert!(
                w.vessels[0].volume >= vm - 1e-9 && w.vessels[0].volume < vm + 0.1,
                "θ {theta}: {} vs Vm {vm}",
                w.vessels[0].volume
            );
        }
    }
    let onset = onset.expect("it spills");
    let per_frame = 40.0 / 480.0;
    assert!(onset >= lo && onset <= lo + 2.0 * per_frame, "spilled at θ = {onset}°, Vm(θ) = V at {lo}°");
}

fn boxed(size: [f64; 3]) -> Vessel {
    let (p, m) = Generate::Box { size }.points();
    Vessel::build("box", &p, &m, 0.0).unwrap().0
}

#[test]
fn uphold_of_a_box_in_a_box_matches_the_closed_form() {
    let (tank, cup) = (boxed([30.0, 30.0, 30.0]), boxed([10.0, 20.0, 10.0]));
    let (tank_at, cup_at) = (View::new(&tank, DQuat::IDENTITY, None), View::new(&cup, DQuat::IDENTITY, None));
    let tank_cy = 15.0; // tank spans y 0..30
    let volume = 9000.0; // 10 cm deep without the cup
    for cup_bottom in [2.0, 5.0, 9.0] {
        let cup_cy = cup_bottom + 10.0;
        // 900(s − 0) − 100(s − cup_bottom) = 9000
        let exact = (volume - 100.0 * cup_bottom) / 800.0;
        for method in [Method::Newton, Method::FixedPoint] {
            let dips = [Dipped { at: &cup_at, center_y: cup_cy }];
            let solve = uphold::solve(method, &tank_at, tank_cy, volume, &dips, tank.radius, None);
            assert_eq!(solve.ending, Ending::Converged, "{method:?}");
            assert!((solve.surface - exact).abs() < 1e-9, "{method:?}: {} vs {exact}", solve.surface);
            assert!((solve.displaced - 100.0 * (exact - cup_bottom)).abs() < 1e-6);
            assert!(!solve.iterates.is_empty());
        }
    }
}

#[test]
fn stiff_uphold_converges_fast_with_newton_and_the_fixed_point_is_reported_slow() {
    // The dipped box fills 99.9% of the container's cross-section.
    let side = (99.9f64).sqrt();
    let (tank, cup) = (boxed([10.0, 40.0, 10.0]), boxed([side, 30.0, side]));
    let (tank_at, cup_at) = (View::new(&tank, DQuat::IDENTITY, None), View::new(&cup, DQuat::IDENTITY, None));
    let (tank_cy, cup_bottom) = (20.0, 1.0);
    // 100·s − 99.9·(s − 1) = V: the liquid rises in a 0.1 cm² gap; V = 101.9 puts it at s = 20.
    let volume = 101.9;
    let exact = (volume - 99.9 * cup_bottom) / (100.0 - 99.9);
    let dips = [Dipped { at: &cup_at, center_y: cup_bottom + 15.0 }];
    let newton = uphold::solve(Method::Newton, &tank_at, tank_cy, volume, &dips, tank.radius, None);
    assert_eq!(newton.ending, Ending::Converged);
    assert!(newton.iterates.len() <= 10, "{} Newton iterations", newton.iterates.len());
    assert!((newton.surface - exact).abs() < 1e-8 * exact, "{} vs {exact}", newton.surface);
    let fixed = uphold::solve(Method::FixedPoint, &tank_at, tank_cy, volume, &dips, tank.radius, None);
    assert!(fixed.iterates.len() > 100 * newton.iterates.len(), "fixed point took {}", fixed.iterates.len());
    // Its step-size stop understates the true error; the iterates carry the true residual.
    let last = fixed.iterates.last().unwrap();
    assert!(last.residual.is_finite());
}

#[test]
fn skimming_lifts_out_a_full_cup() {
    let s = session::file::load(&recordings().join("skim.json")).unwrap();
    let mut w = World::new(&s, Options::default());
    let mut flowed = false;
    for _ in 0..s.frames {
        let r = w.step();
        flowed |= r.events.iter().any(|e| matches!(e, Event::FlowIn { .. }));
    }
    assert!(flowed, "the cup floods while dipped");
    let cup = &w.vessels[1];
    let vm = s.vessels[1].vessel.at(Tilt::from_degrees(10.0, 0.0)).max_volume();
    assert!(cup.volume >= vm - 1e-9 && cup.volume - vm < 1.0 / s.exchange_rate, "{} vs Vm {vm}", cup.volume);
    assert!(w.conservation_error().abs() < 1e-9 * w.supplied());
}

#[test]
fn upholding_raises_the_level_without_flooding() {
    let s = session::file::load(&recordings().join("uphold.json")).unwrap();
    let mut w = World::new(&s, Options::default());
    let start = w.vessels[0].height;
    let mut peak = f64::MIN;
    for _ in 0..s.frames {
        let r = w.step();
        assert!(!r.events.iter().any(|e| matches!(e, Event::FlowIn { .. })), "frame {}: it flooded", r.frame);
        peak = peak.max(w.vessels[0].height);
        for u in &r.upholds {
            // The level is what the tank's liquid plus the displaced volume fills.
            let tank = &s.vessels[0].vessel;
            let at = tank.at(Tilt::from_degrees(0.0, 0.0));
            let expect = at.height(w.vessels[0].volume + u.solve.displaced);
            assert!((expect - w.vessels[0].height).abs() < 1e-9, "frame {}", r.frame);
        }
    }
    assert!(peak > start + 0.1, "the level rose from {start} to {peak}");
    assert_eq!(w.vessels[1].volume, 0.0);
    assert!((w.vessels[0].height - start).abs() < 1e-9, "it falls back once the cup is out");
}

#[test]
fn a_recorded_session_replays_identically_and_matches_its_csv() {
    let s = session::file::load(&recordings().join("recorded_pour.json")).unwrap();
    let track = &s.vessels[1].track;
    assert!(matches!(track.source, decant::pose::PoseSource::Recorded(_)));
    // At a sample time the pose is the sample itself.
    let p = track.at(track.times[30]);
    assert!((p.center - track.poses[30].center).length() < 1e-12);
    let hashes: Vec<u64> = (0..2)
        .map(|_| {
            let mut w = World::new(&s, Options::default());
            (0..s.frames).for_each(|_| {
                w.step();
            });
            w.state_hash()
        })
        .collect();
    assert_eq!(hashes[0], hashes[1]);
}

/// Bad sessions: (file, contents, what the message must name). `VESSELS` is the vessels folder.
const BAD: &[(&str, &str, &[&str])] = &[
    (
        "no_shape.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/nope.json", "pose": {"center": [0,0,0]}}]}"#,
        &["vessels[0].shape", "nope.json", "cannot read"],
    ),
    (
        "rate0.json",
        r#"{"frame_rate": 0, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}]}"#,
        &["frame_rate"],
    ),
    (
        "rateneg.json",
        r#"{"frame_rate": -24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}]}"#,
        &["frame_rate"],
    ),
    (
        "n0.json",
        r#"{"frame_rate": 24, "frames": 10, "exchange_rate": 0, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}]}"#,
        &["exchange_rate"],
    ),
    (
        "frames.json",
        r#"{"frame_rate": 24, "frames": 1000000000, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}]}"#,
        &["frames", "out of range"],
    ),
    (
        "back.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": [{"t": 1, "center": [0,0,0]}, {"t": 0.5, "center": [0,1,0]}]}]}"#,
        &["vessels[0].pose[1].t", "not after"],
    ),
    ("unknown.json", r#"{"frame_rate": 24, "frames": 10, "gravty": 1, "vessels": []}"#, &["gravty", "unknown field"]),
    (
        "dup.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}, {"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [0,0,0]}}]}"#,
        &["vessels[1].id", "twice"],
    ),
    (
        "negvol.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "volume": -1, "pose": {"center": [0,0,0]}}]}"#,
        &["vessels[0].volume", "negative"],
    ),
    (
        "flood.json",
        r#"{"frame_rate": 24, "frames": 10, "faucets": [{"id": "f", "position": [0,0,0], "rate_cc_per_s": 1e12}], "vessels": []}"#,
        &["faucets[0].rate_cc_per_s", "particles/s"],
    ),
    (
        "badpose.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"centre": [0,0,0]}}]}"#,
        &["vessels[0].pose", "centre"],
    ),
    (
        "nancsv.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": "nan.csv"}]}"#,
        &["vessels[0].pose", "nan.csv", "line 3", "`y`"],
    ),
    (
        "backcsv.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": "back.csv"}]}"#,
        &["vessels[0].pose", "back.csv", "line 3", "not after"],
    ),
    (
        "hugevol.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "volume": 1e29, "pose": {"center": [0,0,0]}}]}"#,
        &["vessels[0].volume", "above Vm", "particles"],
    ),
    (
        "hugepos.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": {"center": [1e300,0,0]}}]}"#,
        &["vessels[0].pose.center[0]", "1e300", "within"],
    ),
    (
        "tall.json",
        r#"{"frame_rate": 24, "frames": 100000, "faucets": [{"id": "f", "position": [0,1e9,0], "rate_cc_per_s": 1e5}], "vessels": []}"#,
        &["faucets[0].rate_cc_per_s", "in flight", "GB"],
    ),
    ("empty.json", "", &["empty"]),
    ("truncated.json", r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cub"#, &["EOF"]),
    ("wrongtype.json", r#"{"frame_rate": "fast", "frames": 10, "vessels": []}"#, &["frame_rate", "string"]),
    (
        "badvolume.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "volume": "lots", "pose": {"center": [0,0,0]}}]}"#,
        &["vessels[0].volume", "\"full\""],
    ),
    (
        "headcsv.json",
        r#"{"frame_rate": 24, "frames": 10, "vessels": [{"id": "a", "shape": "VESSELS/cube_30.json", "pose": "head.csv"}]}"#,
        &["head.csv", "header"],
    ),
];

#[test]
fn bad_sessions_exit_2_naming_the_file_and_field() {
    common::scratch("nan.csv", "t,x,y,z,theta,phi,psi\n0,0,0,0,0,0,0\n1,0,NaN,0,0,0,0\n");
    common::scratch("back.csv", "t,x,y,z,theta,phi,psi\n1,0,0,0,0,0,0\n0.5,0,1,0,0,0,0\n");
    common::scratch("head.csv", "time,x,y,z\n0,0,0,0\n");
    for (name, contents, needles) in BAD {
        let path = common::scratch(name, &contents.replace("VESSELS", common::vessels_dir().to_str().unwrap()));
        let run = common::decant(&["run", path.to_str().unwrap()], "");
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stderr.contains(name), "{name}: the session file is not named: {}", run.stderr);
        assert!(!run.stderr.contains("panicked"), "{name}: {}", run.stderr);
        for n in *needles {
            assert!(run.stderr.contains(n), "{name}: `{n}` missing from: {}", run.stderr);
        }
    }
    let missing = common::decant(&["run", "recordings/no_such_session.json"], "");
    assert_eq!(missing.code, 2);
    assert!(missing.stderr.contains("no_such_session.json"));
}

#[test]
fn run_json_summary_has_the_documented_fields() {
    let run = common::decant(&["run", "recordings/skim.json", "--json", "--no-log"], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["session"], "skim");
    assert_eq!(v["frames"], 192);
    for key in ["volume", "height", "max_volume"] {
        assert!(v["vessels"]["cup"][key].is_number(), "{key}");
    }
    for key in ["emitted", "caught", "spilled", "drained", "airborne"] {
        assert!(v["particles"][key].is_u64(), "{key}");
    }
    assert!(v["supplied"].as_f64().unwrap() == 13500.0);
    assert!(v["conservation_error"].as_f64().unwrap().abs() < 1e-6);
    assert!(v["uphold"]["frames"].as_u64().unwrap() > 0 && v["uphold"]["iterations_max"].as_u64().unwrap() >= 1);
    assert!(v["timing"]["ms_per_frame"].as_f64().unwrap() > 0.0);
    assert!(v["timing"]["stages_ms"]["catch"].is_number());
    // --frames and the fixed-point solver are accepted too.
    let short = common::decant(
        &["run", "recordings/skim.json", "--json", "--frames", "60", "--uphold", "fixed-point", "--no-log"],
        "",
    );
    assert_eq!(short.code, 0, "{}", short.stderr);
    let s: serde_json::Value = serde_json::from_str(&short.stdout).unwrap();
    assert_eq!(s["frames"], 60);
    assert_eq!(s["uphold"]["method"], "fixed-point");
}

#[test]
fn a_dipped_vessel_wider_than_the_container_is_reported_not_iterated() {
    let (tank, wide) = (boxed([10.0, 40.0, 10.0]), boxed([12.0, 10.0, 12.0]));
    let (tank_at, wide_at) = (View::new(&tank, DQuat::IDENTITY, None), View::new(&wide, DQuat::IDENTITY, None));
    // Its bottom (y = 3) is below the level (y = 5) it would meet.
    let dips = [Dipped { at: &wide_at, center_y: 3.0 + 5.0 }];
    let solve = uphold::solve(Method::Newton, &tank_at, 20.0, 500.0, &dips, tank.radius, None);
    assert_eq!(solve.ending, Ending::DoesNotFit);
    assert!(solve.iterates.len() <= 2, "{} iterates", solve.iterates.len());
}

#[test]
fn the_parallel_particle_pass_is_bit_identical_on_any_number_of_threads() {
    // 10⁶ particles a second: after 12 frames half a million in flight, 15 chunks of the pass.
    let s = session::file::load(&recordings().join("stability/million_particles.json")).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut w = World::new(&s, Options::default());
            (0..12).for_each(|_| {
                w.step();
            });
            assert!(w.particles.len() > 2 * decant::simulation::PARALLEL_CHUNK);
            (w.state_hash(), w.totals)
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn the_drawn_free_surface_has_every_dipped_vessel_cut_out() {
    use decant::simulation::{Observer, StepReport};
    // After each step: the drawn fill's area against A₂ − Σ A⁺ⱼ, from the exact functions.
    #[derive(Default)]
    struct Check {
        frames: usize,
        with_three_holes: usize,
        worst: f64,
    }
    impl Observer<decant::Error> for Check {
        fn after_step(&mut self, world: &World, _: &StepReport) -> Result<(), decant::Error> {
            let Some(surface) = decant::surface::free(world, 0) else { return Ok(()) };
            let (at, st) = (world.view(0).exact(), &world.vessels[0]);
            let up = at.up();
            // The drawing thread's cut: the sheet against the vessel's own functions made afresh
            // (not the run's view), the dipped vessels' sections from their hulls.
            let sheet = decant::surface::sheet(world, 0).expect("a surface has a sheet");
            let fresh = world.session.vessels[0].vessel.at_up(sheet.up());
            let drawn = sheet.surface(&fresh, |k| &world.session.vessels[k].vessel);
            assert_eq!(drawn.as_ref(), Some(&surface), "frame {}: the sheet's surface", world.frame);
            let mut fill = 0.0;
            for t in &surface.triangles {
                let [a, b, c] = t.map(|i| surface.positions[i as usize]);
                let twice = (b - a).cross(c - a).dot(up);
                assert!(twice >= -1e-9, "frame {}: a triangle faces down", world.frame);
                fill += 0.5 * twice;
            }
            let level = st.pose.center.y + st.height;
            let cut: f64 = (1..world.vessels.len())
                .filter(|&k| world.vessels[k].dipped_into == Some(0))
                .map(|k| {
                    world.view(k).exact().outer_volume_and_area_unclamped(level - world.vessels[k].pose.center.y).1
                })
                .sum();
            let free = at.area(st.height) - cut;
            self.worst = self.worst.max((fill - free).abs() / free);
            self.frames += 1;
            self.with_three_holes += (surface.holes.len() == 3) as usize;
            Ok(())
        }
    }
    let s = session::file::load(&recordings().join("stability/several_dipped.json")).unwrap();
    let mut run = decant::prepare(&s, &decant::Setup::frames(s.frames)).unwrap();
    let mut check = Check::default();
    run.run(&mut [&mut check]).unwrap();
    assert_eq!(check.frames as u64, s.frames, "the tank holds liquid all along");
    assert!(check.with_three_holes >= 48, "three vessels cut out on {} frames", check.with_three_holes);
    assert!(check.worst <= 1e-9, "fill area against A₂ − ΣA⁺: worst relative error {:.2e}", check.worst);
}

#[test]
fn a_dipped_compound_vessel_is_cut_out_of_the_surface_by_every_part_it_crosses() {
    use decant::simulation::{Observer, StepReport};
    // The tank's drawn fill against its section's area less the bottle's parts' sections there
    // (each part's exact cross-section, summed: hull_below's slope).
    #[derive(Default)]
    struct Check {
        frames: usize,
        below_the_neck: usize,
        worst: f64,
    }
    impl Observer<decant::Error> for Check {
        fn after_step(&mut self, world: &World, _: &StepReport) -> Result<(), decant::Error> {
            let Some(surface) = decant::surface::free(world, 0) else { return Ok(()) };
            let (at, st, bottle) = (world.view(0).exact(), &world.vessels[0], &world.vessels[1]);
            if bottle.dipped_into != Some(0) {
                return Ok(());
            }
            let up = at.up();
            let fill: f64 = surface
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| surface.positions[i as usize]);
                    0.5 * (b - a).cross(c - a).dot(up)
                })
                .sum();
            let c = world.session.vessels[1].vessel.compound().expect("a compound bottle");
            let (up_b, level) =
                (bottle.pose.rotation.inverse() * glam::DVec3::Y, st.pose.center.y + st.height - bottle.pose.center.y);
            let cut: Vec<f64> =
                c.parts.iter().map(|p| decant::vessel::functions::hull_below(p, up_b, level).1).collect();
            let free = at.area(st.height) - cut.iter().sum::<f64>();
            self.worst = self.worst.max((fill - free).abs() / free);
            self.frames += 1;
            self.below_the_neck += cut.iter().enumerate().any(|(k, a)| k != c.mouth_part && *a > 0.0) as usize;
            Ok(())
        }
    }
    let s = session::file::load(&recordings().join("bottle_dip.json")).unwrap();
    let mut run = decant::prepare(&s, &decant::Setup::frames(s.frames)).unwrap();
    let mut check = Check::default();
    run.run(&mut [&mut check]).unwrap();
    assert!(
        check.below_the_neck >= 24,
        "the surface crosses the bottle below its neck on {} frames",
        check.below_the_neck
    );
    assert!(
        check.worst <= 1e-9,
        "fill area against A − Σ parts' sections: worst relative error {:.2e} over {} frames",
        check.worst,
        check.frames
    );
}

#[test]
fn the_broad_phase_changes_nothing_on_every_shipped_session_and_a_grid_of_cups() {
    let run = |s: &Session, frames: u64, broad_phase: bool| {
        let mut w = World::new(s, Options { broad_phase, ..Options::default() });
        let mut caught = Vec::new();
        for _ in 0..frames {
            caught.push(w.step().caught);
        }
        (w.state_hash(), caught)
    };
    let mut sessions = shipped_sessions();
    assert!(sessions.iter().any(|s| s.name == "champagne_tower" && s.vessels.len() >= 30), "the tower ships");
    sessions.push(decant::bench::grid_scene(&common::vessels_dir().join("cylinder_cup.json"), 40).unwrap());
    for s in &sessions {
        let frames = s.frames.min(240);
        // The same particles caught by the same vessels in every frame, and the same state.
        assert_eq!(run(s, frames, true), run(s, frames, false), "{}", s.name);
    }
}

#[test]
fn vessels_from_one_shape_file_share_its_geometry_and_run_as_copies_would() {
    use std::sync::Arc;
    let s = session::file::load(&recordings().join("champagne_tower.json")).unwrap();
    let glasses: Vec<_> = s.vessels.iter().filter(|v| v.id.starts_with('g')).collect();
    assert!(glasses.len() >= 30);
    assert!(glasses.iter().all(|g| Arc::ptr_eq(&g.vessel, &glasses[0].vessel)), "one geometry for the glasses");
    let jug = s.vessels.iter().find(|v| !v.id.starts_with('g')).unwrap();
    assert!(!Arc::ptr_eq(&jug.vessel, &glasses[0].vessel), "the jug has its own");
    // Scaled (units), the glasses still share one, scaled once.
    let big = s.scaled(100.0);
    assert!(
        big.vessels.iter().filter(|v| v.id.starts_with('g')).all(|g| Arc::ptr_eq(&g.vessel, &big.vessels[0].vessel))
    );
    assert!(
        (big.vessels[0].vessel.radius - 100.0 * s.vessels[0].vessel.radius).abs()
            <= 1e-12 * big.vessels[0].vessel.radius
    );
    // Every vessel with a copy of its own: the same run, state for state.
    let mut own = s.clone();
    for v in &mut own.vessels {
        v.vessel = Arc::new((*v.vessel).clone());
    }
    let hash = |s: &Session| {
        let mut w = World::new(s, Options::default());
        (0..s.frames.min(240)).map(|_| (w.step().caught, w.state_hash())).collect::<Vec<_>>()
    };
    assert_eq!(hash(&s), hash(&own));
}

#[test]
fn the_champagne_tower_cascades_from_the_top_glass_into_every_level() {
    let s = session::file::load(&recordings().join("champagne_tower.json")).unwrap();
    let mut w = World::new(&s, Options::default());
    for _ in 0..s.frames {
        w.step();
    }
    let level = |l: usize| -> f64 {
        s.vessels
            .iter()
            .zip(&w.vessels)
            .filter(|(sv, _)| sv.id.starts_with(&format!("g{l}_")))
            .map(|(_, st)| st.volume)
            .sum()
    };
    let full = s.vessels[0].vessel.capacity();
    let top = w.vessels[s.vessels.iter().position(|v| v.id == "g3_00").unwrap()].volume;
    assert!((top - full).abs() < 0.1, "the top glass is full: {top} of {full}");
    // Each level below gets what overflows the one above it: every level holds liquid.
    for l in 0..3 {
        assert!(level(l) > 2.0 * full, "level {l} holds {}", level(l));
    }
    // Around the whole rim: every glass of the level under the top one is filled alike.
    let second: Vec<f64> =
        s.vessels.iter().zip(&w.vessels).filter(|(sv, _)| sv.id.starts_with("g2_")).map(|(_, st)| st.volume).collect();
    assert!(second.iter().all(|v| *v > 0.5 * full), "{second:?}");
}

#[test]
fn the_plans_sort_and_sweep_finds_exactly_the_pairs_that_come_within_reach() {
    let mut sessions = shipped_sessions();
    sessions.push(decant::bench::grid_scene(&common::vessels_dir().join("cylinder_cup.json"), 40).unwrap());
    for s in &sessions {
        let frames = s.frames;
        let plan = decant::plan::Plan::make(s, frames, &decant::plan::choice::Choice::Auto(None), false);
        // Every pair, every frame: the spheres' closest approach against their radii and moves.
        let centres: Vec<Vec<glam::DVec3>> =
            s.vessels.iter().map(|v| (0..=frames).map(|k| v.track.at(k as f64 * s.dt()).center).collect()).collect();
        let moves: Vec<f64> =
            centres.iter().map(|c| c.windows(2).map(|w| w[0].distance(w[1])).fold(0.0, f64::max)).collect();
        let n = s.vessels.len();
        let mut want = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let reach = s.vessels[i].vessel.radius + s.vessels[j].vessel.radius + moves[i] + moves[j];
                let closest =
                    centres[i].iter().zip(&centres[j]).map(|(a, b)| a.distance(*b)).fold(f64::INFINITY, f64::min);
                if closest <= reach {
                    want.push((i, j));
                }
            }
        }
        assert_eq!(plan.pairs, want, "{}", s.name);
    }
}

#[test]
fn a_stream_falling_exactly_on_a_broad_phase_cell_boundary_is_still_caught() {
    use decant::interaction::{Sweep, broad::Grid};
    let cup = common::vessels_dir().join("cylinder_cup.json");
    let base = decant::bench::grid_scene(&cup, 9).unwrap();
    // The grid a step builds over these static cups: their hull boxes in catch order (equal
    // capacities: vessel order).
    let boxes: Vec<_> = base
        .vessels
        .iter()
        .map(|v| {
            let p = v.track.at(0.0);
            Sweep::new(&v.vessel, p, p, 0.0).hull_box()
        })
        .collect();
    let grid = Grid::new(boxes);
    // A cell boundary x = origin + k·cell that crosses cup 1's mouth (centre x = 15, radius 4).
    let (o, cell) = (grid.origin(), grid.cell());
    let k = ((15.0 - o.x) / cell).round();
    let xb = o.x + k * cell;
    assert!((xb - 15.0).abs() < 3.0, "a boundary {xb} across the mouth (cell {cell})");
    // A faucet exactly on it, over cup 1, for the first 2 s (before the cups tilt).
    let mut s = base.clone();
    s.faucets = vec![decant::session::Faucet {
        id: "edge".into(),
        position: glam::DVec3::new(xb, 30.0, 0.0),
        velocity: glam::DVec3::ZERO,
        rate: 20.0,
        start: 0.0,
        stop: 2.0,
    }];
    let run = |broad_phase: bool| {
        let mut w = World::new(&s, Options { broad_phase, ..Options::default() });
        let mut caught = vec![0u64; s.vessels.len()];
        for _ in 0..72 {
            for (c, k) in caught.iter_mut().zip(w.step().caught) {
                *c += k;
            }
        }
        (caught, w.state_hash())
    };
    let (on, off) = (run(true), run(false));
    assert!(on.0[1] > 0 && on.0[1] as usize == on.0.iter().sum::<u64>() as usize, "cup 1 catches it all: {:?}", on.0);
    assert_eq!(on, off);
}
