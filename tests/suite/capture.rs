//! Real captures in (issue 17): the conversion against closed forms, round trips, bad input, and
//! every iflow demonstration imported and run.

use std::path::{Path, PathBuf};

use decant::capture::{self, Angles, Column, Layout, Order, Orientation, QuaternionOrder, Units, Up};
use decant::pose::Pose;
use decant::simulation::{Options, World};
use glam::{DQuat, DVec3};

use crate::common::{self, decant, scratch};

fn layout_euler(up: Up, units: Units, order: &str, angles: Angles) -> Layout {
    let c = |s: &str| Column(s.into());
    Layout {
        time: Some(c("t")),
        rate: None,
        position: [c("x"), c("y"), c("z")],
        units,
        up,
        orientation: Orientation::Euler {
            columns: [c("a"), c("b"), c("c")],
            order: Order::parse(order).unwrap(),
            angles,
        },
        relative: false,
        offset: DVec3::ZERO,
    }
}

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-12
}

#[test]
fn a_quarter_turn_about_each_robot_axis_lands_on_the_expected_decant_axes() {
    let q = std::f64::consts::FRAC_PI_2;
    let file = scratch("axes.csv", &format!("t,x,y,z,a,b,c\n0,1,2,3,{q},0,0\n1,1,2,3,0,{q},0\n2,1,2,3,0,0,{q}\n"));
    // y up: the file is decant's axes. A quarter turn about x takes y to z; about y, x to −z;
    // about z, x to y.
    let y = capture::read(&file, &layout_euler(Up::Y, Units::Cm, "xyz", Angles::Rad)).unwrap();
    let r = |k: usize, c: &capture::Capture| c.poses[k].rotation;
    assert!(
        close(r(0, &y) * DVec3::Y, DVec3::Z)
            && close(r(1, &y) * DVec3::X, -DVec3::Z)
            && close(r(2, &y) * DVec3::X, DVec3::Y)
    );
    assert!(close(y.poses[0].center, DVec3::new(1.0, 2.0, 3.0)));
    // z up, metres: robot (x, y, z) is decant's (x, z, −y) ×100. About robot x (decant x),
    // robot y → z becomes decant −z → y, so decant y goes to z; about robot y (decant −z),
    // robot x → −z becomes decant x → −y; about robot z (decant y), robot x → y becomes x → −z.
    let z = capture::read(&file, &layout_euler(Up::Z, Units::M, "xyz", Angles::Rad)).unwrap();
    assert!(close(r(0, &z) * DVec3::Y, DVec3::Z), "{:?}", r(0, &z) * DVec3::Y);
    assert!(close(r(1, &z) * DVec3::X, -DVec3::Y), "{:?}", r(1, &z) * DVec3::X);
    assert!(close(r(2, &z) * DVec3::X, -DVec3::Z), "{:?}", r(2, &z) * DVec3::X);
    assert!(close(z.poses[0].center, DVec3::new(100.0, 300.0, -200.0)), "{:?}", z.poses[0].center);
    // Degrees and millimetres say the same.
    let file = scratch("axes_deg.csv", "t,x,y,z,a,b,c\n0,10,20,30,90,0,0\n");
    let d = capture::read(&file, &layout_euler(Up::Y, Units::Mm, "XYZ", Angles::Deg)).unwrap();
    assert!(close(r(0, &d) * DVec3::Y, DVec3::Z) && close(d.poses[0].center, DVec3::new(1.0, 2.0, 3.0)));
}

#[test]
fn extrinsic_xyz_is_intrinsic_zyx_with_the_angles_reversed_and_both_quaternion_orders_agree() {
    let mut rng = decant::rng::SplitMix64::new(17);
    for _ in 0..50 {
        let a = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let ext = Order::parse("xyz").unwrap().rotation(a);
        let int = Order::parse("ZYX").unwrap().rotation([a[2], a[1], a[0]]);
        assert!(ext.dot(int).abs() > 1.0 - 1e-12, "{ext:?} vs {int:?}");
        // Independently: extrinsic xyz applies Rx first, then Ry, then Rz about the fixed axes.
        let by_hand = DQuat::from_rotation_z(a[2]) * DQuat::from_rotation_y(a[1]) * DQuat::from_rotation_x(a[0]);
        assert!(ext.dot(by_hand).abs() > 1.0 - 1e-12);
    }
    for bad in ["xyw", "xYz", "xxy", "xy", "XYZX"] {
        assert!(Order::parse(bad).is_none(), "{bad}");
    }
    assert_eq!(decant::capture::euler::ORDERS.len() * 2, 24, "twelve orders, extrinsic and intrinsic");
    // The same rotation written w first and w last.
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 1.1);
    let wxyz = scratch("q_wxyz.csv", &format!("t,x,y,z,q0,q1,q2,q3\n0,0,0,0,{},{},{},{}\n", q.w, q.x, q.y, q.z));
    let xyzw = scratch("q_xyzw.csv", &format!("t,x,y,z,q0,q1,q2,q3\n0,0,0,0,{},{},{},{}\n", q.x, q.y, q.z, q.w));
    let c = |s: &str| Column(s.into());
    let lay = |order| Layout {
        orientation: Orientation::Quaternion { columns: [c("q0"), c("q1"), c("q2"), c("q3")], order },
        ..layout_euler(Up::Y, Units::Cm, "xyz", Angles::Rad)
    };
    let a = capture::read(&wxyz, &lay(QuaternionOrder::Wxyz)).unwrap();
    let b = capture::read(&xyzw, &lay(QuaternionOrder::Xyzw)).unwrap();
    assert_eq!(a.poses, b.poses);
    assert!(a.poses[0].rotation.dot(q) > 1.0 - 1e-15);
}

/// The max distance between two pose lists (centres, cm; orientations, as |1 − |q·q'||).
fn worst(a: &[Pose], b: &[Pose]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(c, q), (x, y)| {
        (c.max(x.center.distance(y.center)), q.max(1.0 - x.rotation.dot(y.rotation).abs()))
    })
}

#[test]
fn decants_own_csv_imported_with_decants_conventions_is_unchanged() {
    // The shipped recording, theta/phi/psi in degrees: R = Ry(ψ)·Rz(θ)·Rx(φ), intrinsic YZX.
    let src = common::recordings_dir().join("hand_pour.csv");
    let want = decant::session::file::recorded(&src).unwrap();
    let dir = common::temp_dir("roundtrip");
    let out = dir.join("hand_pour.csv");
    let r = decant(
        &[
            "import",
            "poses",
            src.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--time",
            "t",
            "--position",
            "x,y,z",
            "--units",
            "cm",
            "--up",
            "y",
            "--euler",
            "psi,theta,phi",
            "--order",
            "YZX",
            "--angles",
            "deg",
            "--json",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let got = decant::session::file::recorded(&out).unwrap();
    assert_eq!(got.times, want.times);
    let (dc, dq) = worst(&got.poses, &want.poses);
    assert!(dc <= 1e-12 && dq <= 1e-12, "centres {dc} cm, orientations {dq}");
    let report: serde_json::Value = serde_json::from_str(r.stdout.trim()).unwrap();
    assert_eq!(report["samples"].as_u64(), Some(want.times.len() as u64));
    // And decant's quaternion CSV, imported as quaternions, is the same poses.
    let again = dir.join("again.csv");
    let r = decant(
        &[
            "import",
            "poses",
            out.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
            "--time",
            "t",
            "--position",
            "x,y,z",
            "--quaternion",
            "qw,qx,qy,qz",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (a, b) = (decant::session::file::recorded(&again).unwrap(), decant::session::file::recorded(&out).unwrap());
    assert_eq!(a.times, b.times);
    let (dc, dq) = worst(&a.poses, &b.poses);
    assert!(dc == 0.0 && dq <= 1e-15, "centres {dc} cm, orientations {dq}");
}

#[test]
fn bad_captures_exit_2_naming_the_line_and_column() {
    let run = |name: &str, csv: &str, extra: &[&str]| {
        let file = scratch(name, csv);
        let out = common::temp_dir("bad_capture").join(name);
        let mut args = vec!["import", "poses", file.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let r = decant(&args, "");
        assert!(!out.exists(), "{name}: nothing is written on bad input");
        r
    };
    let euler = ["--time", "t", "--position", "x,y,z", "--euler", "a,b,c", "--order", "xyz"];
    let header = "t,x,y,z,a,b,c\n";
    for (name, csv, args, says) in [
        (
            "missing.csv",
            format!("{header}0,0,0,0,0,0,0\n"),
            vec!["--time", "t", "--position", "x,y,w", "--euler", "a,b,c", "--order", "xyz"],
            "no column `w`",
        ),
        ("nan.csv", format!("{header}0,0,0,0,0,0,0\n0.1,0,nan,0,0,0,0\n"), euler.to_vec(), "line 3, column 2 (`y`)"),
        (
            "backwards.csv",
            format!("{header}0,0,0,0,0,0,0\n0.2,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n"),
            euler.to_vec(),
            "line 4, column 0 (`t`)",
        ),
        (
            "order.csv",
            format!("{header}0,0,0,0,0,0,0\n"),
            vec!["--time", "t", "--position", "x,y,z", "--euler", "a,b,c", "--order", "xyw"],
            "not an Euler order",
        ),
        (
            "zero.csv",
            "t,x,y,z,w,i,j,k\n0,0,0,0,0,0,0,0\n".to_string(),
            vec!["--time", "t", "--position", "x,y,z", "--quaternion", "w,i,j,k"],
            "line 2 (--quaternion)",
        ),
        ("short.csv", format!("{header}0,0,0,0,0,0\n"), euler.to_vec(), "line 2, column 6 (`c`)"),
    ] {
        let r = run(name, &csv, &args);
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        assert!(r.stderr.contains(says) && r.stderr.contains("fix:"), "{name}: {}", r.stderr);
    }
}

/// The iflow demonstrations (`../shared/data/iflow-pouring/csv/`), if they are here.
fn iflow() -> Option<Vec<PathBuf>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/iflow-pouring/csv");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).ok()?.map(|e| e.unwrap().path()).collect();
    files.retain(|p| p.extension().is_some_and(|e| e == "csv"));
    files.sort();
    Some(files)
}

#[test]
fn every_iflow_demonstration_imports_and_runs_a_full_cup_above_the_cube_conserving_volume() {
    let Some(files) = iflow() else {
        eprintln!("skipped: ../shared/data/iflow-pouring/csv is not here");
        return;
    };
    assert_eq!(files.len(), 63);
    let dir = common::temp_dir("iflow");
    let vessels = common::vessels_dir();
    let started = std::time::Instant::now();
    let mut frames = 0u64;
    for f in &files {
        let stem = f.file_stem().unwrap().to_str().unwrap();
        let (csv, session) = (dir.join(format!("{stem}.csv")), dir.join(format!("{stem}.json")));
        let r = decant(
            &[
                "import",
                "session",
                f.to_str().unwrap(),
                "--out",
                csv.to_str().unwrap(),
                "--time",
                "time_s",
                "--position",
                "x_m,y_m,z_m",
                "--units",
                "m",
                "--up",
                "z",
                "--euler",
                "roll_rad,pitch_rad,yaw_rad",
                "--order",
                "xyz",
                "--relative",
                "--offset",
                "0,45,0",
                "--session",
                session.to_str().unwrap(),
                "--vessel",
                vessels.join("cylinder_cup.json").to_str().unwrap(),
                "--volume",
                "full",
                "--receiver",
                vessels.join("cube_30.json").to_str().unwrap(),
                "--json",
            ],
            "",
        );
        assert_eq!(r.code, 0, "{stem}: {}", r.stderr);
        let s = decant::session::file::load(&session).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let held = &s.vessels[0];
        let n = s.exchange_rate;
        let mut w = World::new(&s, Options::default());
        assert!((w.vessels[0].volume - held.vessel.oriented(held.track.at(0.0).rotation).max_volume()).abs() < 1e-9);
        for _ in 0..s.frames {
            w.step();
            let err = w.conservation_error();
            assert!(err.abs() <= 1e-9 * w.supplied(), "{stem} frame {}: error {err}", w.frame);
            let vm = held.vessel.oriented(w.vessels[0].pose.rotation).max_volume();
            // Whole particles spill: it holds at most Vm and less than one particle more.
            assert!(
                w.vessels[0].volume < vm + 1.0 / n,
                "{stem} frame {}: holds {} above Vm {vm}",
                w.frame,
                w.vessels[0].volume
            );
        }
        frames += s.frames;
        // And with the cup's surface swinging with the robot's motion (auto frequency, ζ = 0.1):
        // still every cc accounted for, and nothing non-finite.
        let text = std::fs::read_to_string(&session).unwrap();
        let swinging = text.replacen(
            "\"id\": \"held\",",
            "\"id\": \"held\", \"surface\": {\"swinging\": {\"frequency_hz\": \"auto\", \"damping\": 0.1}},",
            1,
        );
        assert_ne!(swinging, text);
        let swung = dir.join(format!("{stem}_swinging.json"));
        std::fs::write(&swung, swinging).unwrap();
        let s = decant::session::file::load(&swung).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let mut w = World::new(&s, Options::default());
        for _ in 0..s.frames {
            w.step();
            let err = w.conservation_error();
            assert!(
                err.abs() <= 1e-9 * w.supplied() && w.non_finite() == 0,
                "{stem} swinging frame {}: {err}",
                w.frame
            );
        }
        frames += s.frames;
    }
    eprintln!(
        "63 iflow demonstrations imported and run, level and swinging ({frames} frames), in {:.2} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn an_angle_wrapping_at_pi_is_unwrapped_and_reported_as_the_small_turn_it_is() {
    let file = scratch("wrap.csv", "t,x,y,z,r,p,y\n0,0,0,0,0,0,3.1\n0.01,0,0,0,0,0,-3.1\n0.02,0,0,0,0,0,-3.05\n");
    let c = |s: &str| Column(s.into());
    let lay = Layout {
        orientation: Orientation::Euler {
            columns: [c("r"), c("p"), c("6")],
            order: Order::parse("xyz").unwrap(),
            angles: Angles::Rad,
        },
        ..layout_euler(Up::Y, Units::Cm, "xyz", Angles::Rad)
    };
    let cap = capture::read(&file, &lay).unwrap();
    let r = cap.report();
    assert_eq!(r.unwrapped, 1);
    // 3.1 → −3.1 rad is a turn of 2π − 6.2 ≈ 4.6°, not 355°.
    let want = (std::f64::consts::TAU - 6.2f64).to_degrees();
    assert!((r.largest_turn_deg - want).abs() < 1e-9, "{} against {want}", r.largest_turn_deg);
    assert!((r.rate_hz - 100.0).abs() < 1e-6 && (r.duration_s - 0.02).abs() < 1e-15);
}
