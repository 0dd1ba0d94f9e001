//! The command line as a machine interface: `decant vessel info|query`, loading errors, `bench`.

use crate::common;

use crate::common::{decant, scratch};
use serde_json::Value;

const CUBE: &str = "[[0,0,0],[1,0,0],[0,0,1],[1,0,1],[0,1,0],[1,1,0],[0,1,1],[1,1,1]]";

fn json(s: &str) -> Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

#[test]
fn info_describes_every_shipped_vessel() {
    for (file, _) in common::all_shipped() {
        let run = decant(&["vessel", "info", &format!("vessels/{file}")], "");
        assert_eq!(run.code, 0, "{file}: {}", run.stderr);
        let v = json(&run.stdout);
        for key in ["name", "center", "radius", "volume", "outer_volume", "faces", "vertices", "mouth"] {
            assert!(v.get(key).is_some(), "{file}: no `{key}` in {v}");
        }
        let r = v["radius"].as_f64().unwrap();
        // Every vertex (relative to C) lies within the enclosing sphere.
        for p in v["vertices"].as_array().unwrap() {
            let p: Vec<f64> = p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            assert!(p.iter().map(|x| x * x).sum::<f64>().sqrt() <= r * (1.0 + 1e-12), "{file}");
        }
        assert!(v["outer_volume"].as_f64().unwrap() >= v["volume"].as_f64().unwrap(), "{file}");
    }
}

#[test]
fn info_on_the_cube_gives_its_known_numbers() {
    let v = json(&decant(&["vessel", "info", "vessels/cube_30.json"], "").stdout);
    assert_eq!(v["name"], "cube_30");
    assert_eq!(v["center"], json("[15.0, 15.0, 15.0]"));
    assert!((v["radius"].as_f64().unwrap() - 15.0 * 3f64.sqrt()).abs() < 1e-9);
    assert!((v["volume"].as_f64().unwrap() - 27000.0).abs() < 1e-9);
    assert_eq!(v["faces"], 6);
    assert_eq!(v["vertices"].as_array().unwrap().len(), 8);
    let mouth = v["mouth"].as_array().unwrap();
    assert_eq!(mouth.len(), 4);
    assert!(mouth.iter().all(|p| p[1] == 15.0), "the mouth is the top face: {mouth:?}");
}

#[test]
fn query_answers_heights_and_volumes_in_order() {
    let input = "{\"theta\": 0, \"phi\": 0, \"height\": 0}\n\
                 {\"theta\": 0, \"phi\": 0, \"volume\": 9000}\n\
                 \n\
                 {\"theta\": 0, \"phi\": 0, \"psi\": 90, \"volume\": 99999}\n";
    let run = decant(&["vessel", "query", "vessels/cube_30.json"], input);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lines: Vec<Value> = run.stdout.lines().map(json).collect();
    assert_eq!(lines.len(), 3, "a blank line is not a query");
    // Upright cube: half full at H = 0, 9000 cc is 10 cm deep, i.e. H = −5.
    assert!((lines[0]["volume"].as_f64().unwrap() - 13500.0).abs() < 1e-9);
    assert!((lines[0]["area"].as_f64().unwrap() - 900.0).abs() < 1e-9);
    assert!((lines[1]["height"].as_f64().unwrap() + 5.0).abs() < 1e-12);
    assert_eq!(lines[2]["volume"], 27000.0);
    assert_eq!(lines[2]["height"], 15.0);
    assert_eq!(lines[2]["clamped"], true);
    for l in &lines {
        for key in ["theta", "phi", "psi", "height", "volume", "area", "max_volume", "overflow", "outer_volume"] {
            assert!(l.get(key).is_some(), "no `{key}` in {l}");
        }
    }
}

#[test]
fn query_overflow_turns_with_psi_and_matches_the_tilted_hemisphere() {
    let input =
        "{\"theta\": 20, \"phi\": 0, \"height\": -1}\n{\"theta\": 20, \"phi\": 0, \"psi\": 90, \"height\": -1}\n";
    let run = decant(&["vessel", "query", "vessels/hemisphere_r5.json"], input);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let a: Vec<Value> = run.stdout.lines().map(json).collect();
    let f = |i: usize, k: usize| a[i]["overflow"][k].as_f64().unwrap();
    // Tilted 20° about z, the rim's lowest point is at height −R·sin 20° and ψ only turns it.
    assert!((f(0, 1) + 5.0 * 20f64.to_radians().sin()).abs() < 0.01, "{}", f(0, 1));
    assert!((f(0, 1) - f(1, 1)).abs() < 1e-12);
    assert!((f(0, 0).hypot(f(0, 2)) - f(1, 0).hypot(f(1, 2))).abs() < 1e-12);
    let vm = a[0]["max_volume"].as_f64().unwrap();
    assert!((vm - 132.7).abs() / 132.7 < 5e-3, "{vm}");
}

#[test]
fn bad_query_lines_get_an_error_line_and_exit_code_2() {
    let input = "{\"theta\": 0, \"phi\": 0, \"height\": 0}\n\
                 not json\n\
                 {\"theta\": 0, \"phi\": 0}\n\
                 {\"theta\": 0, \"phi\": 0, \"height\": 1, \"volume\": 2}\n\
                 {\"theta\": 0, \"phi\": 0, \"volume\": -1}\n\
                 {\"theta\": 0, \"phi\": 0, \"heigth\": 1}\n\
                 {\"theta\": 0, \"phi\": 0, \"height\": 1}\n\
                 {\"theta\": 1e300, \"phi\": 0, \"height\": 1}\n\
                 {\"theta\": 0, \"phi\": 0, \"height\": 1e300}\n";
    let run = decant(&["vessel", "query", "vessels/cube_30.json"], input);
    assert_eq!(run.code, 2);
    let lines: Vec<Value> = run.stdout.lines().map(json).collect();
    assert_eq!(lines.len(), 9);
    assert!(lines[0].get("error").is_none() && lines[6].get("error").is_none());
    let cases = [(1, "line 2"), (2, "missing"), (3, "not both"), (4, "0..="), (5, "heigth"), (7, "1e300"), (8, "±1e9")];
    for (i, needle) in cases {
        let e = lines[i]["error"].as_str().unwrap_or_else(|| panic!("line {i}: {}", lines[i]));
        assert!(e.contains(needle), "line {i}: {e}");
    }
}

#[test]
fn lut_method_answers_from_the_paper_table() {
    let input = "{\"theta\": 20, \"phi\": 0, \"volume\": 100}\n{\"theta\": 20, \"phi\": 0, \"height\": -2}\n";
    let exact = decant(&["vessel", "query", "vessels/hemisphere_r5.json"], input);
    let lut = decant(
        &[
            "vessel",
            "query",
            "vessels/hemisphere_r5.json",
            "--method",
            "lut",
            "--dtheta",
            "5",
            "--dphi",
            "5",
            "--dh",
            "2",
        ],
        input,
    );
    assert_eq!(lut.code, 0, "{}", lut.stderr);
    let (e, t): (Vec<Value>, Vec<Value>) =
        (exact.stdout.lines().map(json).collect(), lut.stdout.lines().map(json).collect());
    // The table's own answers: v(h(100 cc)) is 100 cc, and it is close to (not equal to) exact.
    assert!((t[0]["volume"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    let (ve, vt) = (e[1]["volume"].as_f64().unwrap(), t[1]["volume"].as_f64().unwrap());
    assert!((ve - vt).abs() < 3.0 && ve != vt, "exact {ve} vs table {vt}");
    let bad = decant(&["vessel", "query", "vessels/cube_30.json", "--method", "lut", "--dtheta", "7"], "");
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--dtheta") && bad.stderr.contains("divide"), "{}", bad.stderr);
}

/// Each bad vessel file: (file name, contents, what the message must name).
const BAD: &[(&str, &str, &[&str])] = &[
    ("coplanar.json", r#"{"vertices": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]], "mouth": [0,1,2]}"#, &["vertices", "plane"]),
    ("collinear.json", r#"{"vertices": [[0,0,0],[1,1,1],[2,2,2],[3,3,3]], "mouth": [0,1,2]}"#, &["vertices", "line"]),
    (
        "zero_volume.json",
        r#"{"vertices": [[1,1,1],[1,1,1],[1,1,1],[1,1,1]], "mouth": [0,1,2]}"#,
        &["vertices", "distinct"],
    ),
    (
        "range.json",
        concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7,9]}"#),
        &["mouth[3]", "out of range", "0..=7"],
    ),
    ("twice.json", concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,5,6]}"#), &["mouth[2]", "twice"]),
    ("not_planar.json", concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7,2]}"#), &["mouth", "not planar"]),
    ("cuts.json", concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [0,3,7,4]}"#), &["mouth", "cuts through"]),
    (
        "partial.json",
        concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7]}"#),
        &["mouth", "vertex 6", "leaves out"],
    ),
    (
        "inside.json",
        r#"{"vertices": [[0,0,0],[2,0,0],[0,0,2],[2,0,2],[0,2,0],[2,2,0],[0,2,2],[2,2,2],[1,1,1]], "mouth": [4,5,7,8]}"#,
        &["mouth[3]", "not a corner"],
    ),
    (
        "infinite.json",
        "{\"vertices\": [[0,0,0],[1e999,0,0],[0,0,1],[1,0,1],[0,1,0],[1,1,0],[0,1,1],[1,1,1]], \"mouth\": [4,5,7,6]}",
        &["vertices[1][0]", "out of range"],
    ),
    (
        "huge.json",
        r#"{"vertices": [[0,0,0],[1e300,0,0],[0,0,1],[1,0,1],[0,1,0],[1,1,0],[0,1,1],[1,1,1]], "mouth": [4,5,7,6]}"#,
        &["vertices[1]", "too large"],
    ),
    (
        "negative.json",
        concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7,6], "thickness": -0.5}"#),
        &["thickness", "≥ 0"],
    ),
    (
        "unknown.json",
        concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7,6], "thickess": 1}"#),
        &["thickess", "expected one of"],
    ),
    ("wrong_type.json", r#"{"vertices": [[0,0,0],[1,0,"a"]], "mouth": [0]}"#, &["vertices[1][2]", "invalid type"]),
    ("truncated.json", r#"{"vertices": [[0,0,0],[1,0,0],"#, &["EOF", "line 1"]),
    ("empty.json", "", &["empty"]),
    ("no_mouth.json", concat!(r#"{"vertices": "#, "CUBE", r#"}"#), &["mouth", "missing"]),
    (
        "both.json",
        concat!(r#"{"vertices": "#, "CUBE", r#", "mouth": [4,5,7,6], "generate": {"box": {"size": [1,1,1]}}}"#),
        &["generate", "either"],
    ),
    (
        "bad_shape.json",
        r#"{"generate": {"cylinder": {"radius": 0, "height": 5, "segments": 32}}}"#,
        &["generate.cylinder.radius", "> 0"],
    ),
    (
        "few_segments.json",
        r#"{"generate": {"hemisphere": {"radius": 5, "segments": 2, "rings": 4}}}"#,
        &["generate.hemisphere.segments", "3..="],
    ),
    ("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 1\nf 1 2 3\n", &["line 3", "finite"]),
    ("word.obj", "v 0 0 0\nv 1 zero 0\n", &["line 2", "three numbers"]),
    ("closed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n", &["closed", "mouth"]),
    ("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", &["line 4", "vertex 7"]),
    ("mesh.xyz", "solid x\n", &["unknown vessel format", ".obj", ".stl"]),
    ("mesh.stl", "solid x\n", &["has no faces"]),
];

#[test]
fn every_loading_error_names_the_file_and_field_and_exits_2() {
    for (name, contents, needles) in BAD {
        let contents = contents.replace("CUBE", CUBE);
        let path = scratch(name, &contents);
        let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
        assert_eq!(run.code, 2, "{name}: exit {} stderr {}", run.code, run.stderr);
        assert!(run.stdout.is_empty(), "{name}: {}", run.stdout);
        assert!(run.stderr.contains(path.to_str().unwrap()), "{name}: the file is not named: {}", run.stderr);
        assert!(run.stderr.contains("fix:"), "{name}: no fix given: {}", run.stderr);
        assert!(!run.stderr.contains("panicked"), "{name}: {}", run.stderr);
        for n in *needles {
            assert!(run.stderr.contains(n), "{name}: `{n}` missing from: {}", run.stderr);
        }
    }
}

#[test]
fn a_missing_file_is_an_input_error() {
    let run = decant(&["vessel", "info", "vessels/no_such_vessel.json"], "");
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("vessels/no_such_vessel.json") && run.stderr.contains("cannot read"), "{}", run.stderr);
}

#[test]
fn a_tube_open_at_both_ends_has_a_hole_too_large_to_close() {
    let mut obj = String::new();
    for y in [0, 1] {
        for k in 0..4 {
            let a = k as f64 * std::f64::consts::FRAC_PI_2;
            obj += &format!("v {} {y} {}\n", a.cos(), a.sin());
        }
    }
    for k in 1..=4 {
        let n = k % 4 + 1;
        obj += &format!("f {k} {n} {} {}\n", n + 4, k + 4);
    }
    let path = scratch("tube.obj", &obj);
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 2);
    // Its two ends are alike: one is the mouth, the other a hole as large as it.
    assert!(run.stderr.contains("hole of 4 edges") && run.stderr.contains("100.000%"), "{}", run.stderr);
}

#[test]
fn a_non_convex_mesh_is_cut_into_exact_convex_parts_and_the_convex_loader_takes_its_hull() {
    // A unit open box whose bottom is pushed up in the middle: the hull holds more than the mesh.
    let obj = crate::common::DENTED_BOX;
    let path = scratch("dented.obj", obj);
    // `vessel info` holds it exactly: the box less the dent, a pyramid of base 2×2 and height 1.
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stderr.contains("cut exactly into"), "{}", run.stderr);
    let v = json(&run.stdout);
    assert!((v["volume"].as_f64().unwrap() - (8.0 - 4.0 / 3.0)).abs() < 1e-9, "{v}");
    // What takes convex vessels only (tables, their reports) takes its hull, and says by how much.
    let hull = decant::vessel::file::load(&path).unwrap();
    assert!((hull.vessel.cavity.volume - 8.0).abs() < 1e-9);
    assert!(hull.warnings.iter().any(|w| w.contains("difference 1.333333 cc")), "{:?}", hull.warnings);
}

#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    assert_eq!(decant(&["bogus"], "").code, 2);
    assert_eq!(decant(&["vessel", "query", "vessels/cube_30.json", "--method", "magic"], "").code, 2);
    let help = decant(&["--help"], "");
    assert_eq!(help.code, 0);
    assert!(help.stdout.contains("vessel"));
}

#[test]
fn bench_prints_its_figures_as_json() {
    let run = decant(&["bench", "--quick", "--json", "--vessels", "vessels/cube_30.json"], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v = json(&run.stdout);
    let row = &v["geometry"][0];
    assert_eq!(row["vessel"], "cube_30");
    assert!(row["v_ns"].as_f64().unwrap() > 0.0 && row["baseline_ns"].as_f64().unwrap() > 0.0);
    assert!(row["h_warm_evaluations"].as_f64().unwrap() >= 1.0);
    assert!(v["exact_ns_per_query"].as_f64().unwrap() > 0.0);
    for key in ["table_ns_per_query", "paper_fps_bare", "paper_fps_logged", "particle_step_vs_memcpy"] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{key}: {}", v[key]);
    }
    // Each table next to exact on the same samples, within the bound it states for itself.
    let tables = v["tables"].as_array().unwrap();
    let methods: Vec<&str> = tables.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(methods[0], "exact");
    assert!(methods.iter().any(|m| m.starts_with("paper-lut")) && methods.iter().any(|m| m.starts_with("hull-lut")));
    for r in &tables[1..] {
        assert!(r["worst_dv"].as_f64().unwrap() <= r["stated_bound"].as_f64().unwrap(), "{r}");
        assert!(r["v_ns_view"].as_f64().unwrap() > 0.0, "{r}");
    }
    // The compound vessels next to their hulls, with the parts' own cost.
    let compound = v["compound"].as_array().unwrap();
    assert_eq!(compound.len(), 2, "{compound:?}");
    for c in compound {
        assert!(c["parts"].as_u64().unwrap() >= 4, "{c}");
        for key in ["fill_ns", "parts_ns", "convex_ns", "settle_us"] {
            assert!(c[key].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{key}: {c}");
        }
        // Its per-part tables, within one particle, timed on the same samples.
        let t = &c["tables"];
        assert!(t["stated_bound"].as_f64().is_some_and(|b| b > 0.0 && b <= 0.1), "{t}");
        for key in ["parts_ns", "fill_ns", "level_ns", "level_exact_ns", "turn_us"] {
            assert!(t[key].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{key}: {t}");
        }
    }
    for f in v["compound_frames"].as_array().unwrap() {
        for key in ["ms_per_frame", "ms_per_frame_exact", "ms_per_frame_hull_lut"] {
            assert!(f[key].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{key}: {f}");
        }
    }
}

#[test]
fn bad_table_options_of_run_exit_2_naming_the_option() {
    let r =
        common::decant(&["run", "recordings/skim.json", "--no-log", "--dtheta", "7", "--dphi", "5", "--dh", "1"], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--dtheta") && r.stderr.contains("divide"), "{}", r.stderr);
    let r = common::decant(&["run", "recordings/skim.json", "--no-log", "--vessel-functions", "magic"], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("hull-lut"), "{}", r.stderr);
}

#[test]
fn report_session_compares_each_method_with_the_exact_run() {
    let r = common::decant(&["report", "session", "recordings/uphold.json", "--json", "--repeats", "1"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(names, ["exact", "paper-lut", "hull-lut"]);
    assert_eq!(rows[0]["worst_dv"], 0.0);
    // The hull table keeps every vessel within a particle (0.1 cc) of the exact run here.
    assert!(rows[2]["worst_dv"].as_f64().unwrap() <= 0.1, "{}", rows[2]);
}

#[test]
fn every_bad_command_line_value_exits_2_naming_the_option() {
    let skim = "recordings/skim.json";
    let cases: &[(&[&str], &[&str])] = &[
        (&["run", skim, "--no-log", "--frames", "1000000000"], &["--frames", "TB"]),
        (&["run", skim, "--no-log", "--frames", "-1"], &["-1"]),
        (&["run", skim, "--no-log", "--dtheta", "1e300", "--dphi", "5", "--dh", "1"], &["--dtheta", "1e300"]),
        (&["run", skim, "--no-log", "--dtheta", "NaN", "--dphi", "5", "--dh", "1"], &["--dtheta", "NaN"]),
        (&["run", skim, "--no-log", "--uphold", "magic"], &["--uphold", "newton"]),
        (&["run", skim, "--save", "/dev/null/x.rrd"], &["--save", "/dev/null"]),
        (&["run", skim, "--save", "recordings"], &["--save", "directory"]),
        (&["run", skim, "--connect", "localhost:9876"], &["--connect", "rerun+http://"]),
        (&["run", skim, "--particle-budget", "0"], &["--particle-budget"]),
        (&["run", "recordings/no_such_session.json"], &["no_such_session.json"]),
        (&["bench", "--quick", "--particles", "0"], &["--particles"]),
        (&["bench", "--quick", "--particles", "1000000000000"], &["--particles", "bytes"]),
        (&["report", "session", skim, "--repeats", "0"], &["--repeats"]),
        (&["report", "accuracy", "--quick", "no_such_vessel.json"], &["no_such_vessel.json"]),
        (&["vessel", "query", "vessels/cube_30.json", "--method", "lut", "--dtheta", "0"], &["--dtheta"]),
        (&["check", "stability", "--case", "no_such_case"], &["--case", "inverted"]),
        (&["check", "stability", "--root", "/nonexistent"], &["recordings/stability", "--root"]),
        (&["check", "stability", "--save", "/dev/null/x.rrd"], &["--save"]),
        (&["reproduce", "README.md"], &["README.md", "not a readable Rerun recording"]),
    ];
    for (args, needles) in cases {
        let r = decant(args, "");
        assert_eq!(r.code, 2, "{args:?}: exit {}\n{}", r.code, r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
        for n in *needles {
            assert!(r.stderr.contains(n), "{args:?}: `{n}` missing from: {}", r.stderr);
        }
    }
}

#[test]
fn query_with_hull_lut_answers_from_the_runs_table_within_its_stated_bound() {
    use decant::rng::SplitMix64;
    use decant::tables::{Method, Steps, TiltRange, VesselTables};
    for file in ["hemisphere_r5.json", "mug.json"] {
        let v = common::shipped(file);
        // The table a run builds, with the query's defaults (5°, 5°, 2r/100, 0.1 cc).
        let steps = Steps { dtheta: 5.0, dphi: 5.0, dh: 2.0 };
        let t = VesselTables::build(&v, Method::HullLut, steps, TiltRange::ALL, true, 0.1).unwrap();
        let bound = t.cavity.error_bound().unwrap();
        let outer_bound = t.outer.as_ref().map_or(bound, |o| o.error_bound().unwrap());
        assert!(bound <= 0.1 + 1e-12, "{file}: stated bound {bound}");
        let mut rng = SplitMix64::new(17);
        let mut queries = Vec::new();
        let mut input = String::new();
        for _ in 0..300 {
            let tilt = decant::Tilt::from_degrees(rng.range(-89.0, 89.0), rng.range(-180.0, 180.0));
            let at = v.at(tilt);
            let h = rng.range(at.bottom(), at.overflow_height());
            input += &format!(
                "{{\"theta\": {}, \"phi\": {}, \"height\": {h}}}\n",
                tilt.theta.to_degrees(),
                tilt.phi.to_degrees()
            );
            queries.push((tilt, h));
        }
        let path = format!("vessels/{file}");
        let out = decant(&["vessel", "query", &path, "--method", "hull-lut"], &input);
        assert_eq!(out.code, 0, "{}", out.stderr);
        let answers: Vec<Value> = out.stdout.lines().map(json).collect();
        assert_eq!(answers.len(), queries.len());
        let mut worst: f64 = 0.0;
        for ((asked, h), a) in queries.iter().zip(&answers) {
            // The exact functions at the tilt the answer reports (the query's angles as printed).
            let tilt = decant::Tilt::from_degrees(a["theta"].as_f64().unwrap(), a["phi"].as_f64().unwrap());
            assert!((tilt.theta - asked.theta).abs() < 1e-12, "answers in order");
            let at = v.at(tilt);
            let dv = (a["volume"].as_f64().unwrap() - at.volume(*h)).abs();
            let dout = (a["outer_volume"].as_f64().unwrap() - at.outer_volume(*h)).abs();
            assert!(dv <= bound, "{file} at {tilt:?}, H {h}: |ΔV| {dv} over the stated bound {bound}");
            assert!(dout <= outer_bound, "{file} at {tilt:?}, H {h}: |ΔV⁺| {dout} over {outer_bound}");
            worst = worst.max(dv);
        }
        // It is the table answering, not exact evaluation everywhere.
        let exact = decant(&["vessel", "query", &path], &input);
        assert_ne!(exact.stdout, out.stdout, "{file}: the table answers");
        eprintln!("{file}: worst |ΔV| {worst:.2e} cc, stated bound {bound:.2e} cc");
    }
    // `lut` stays an alias of `paper-lut`.
    let q = "{\"theta\": 20, \"phi\": 0, \"height\": -2}\n";
    let a = decant(&["vessel", "query", "vessels/hemisphere_r5.json", "--method", "lut"], q);
    let b = decant(&["vessel", "query", "vessels/hemisphere_r5.json", "--method", "paper-lut"], q);
    assert_eq!((a.code, &a.stdout), (0, &b.stdout));
}

#[test]
fn info_and_query_describe_compound_vessels_with_their_parts_portals_and_bodies() {
    let l = decant(&["vessel", "info", "vessels/compound/l_channel.json"], "");
    assert_eq!(l.code, 0, "{}", l.stderr);
    let v = json(&l.stdout);
    assert_eq!(v["parts"]["count"], 2);
    assert!((v["volume"].as_f64().unwrap() - 6000.0).abs() < 1e-9, "{v}");
    let portals = v["portals"].as_array().unwrap();
    assert_eq!(portals.len(), 1);
    assert!((portals[0]["area"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    // Upright, 4000 cc fills the leg (3000) and 10 cm of the vertical one: the level is at y = 20.
    let cy = v["center"][1].as_f64().unwrap();
    let q = decant(
        &["vessel", "query", "vessels/compound/l_channel.json"],
        "{\"theta\": 0, \"phi\": 0, \"volume\": 4000}\n",
    );
    assert_eq!(q.code, 0, "{}", q.stderr);
    let a = json(q.stdout.lines().next().unwrap());
    assert_eq!(a["bodies"].as_array().unwrap().len(), 1, "{a}");
    assert!((a["height"].as_f64().unwrap() - (20.0 - cy)).abs() < 1e-9, "{a}");
    assert!((a["max_volume"].as_f64().unwrap() - 6000.0).abs() < 1e-9, "{a}");

    // The lathe bottle: the frustums' sum, 3 portals; upright it holds all of it.
    let b = json(&decant(&["vessel", "info", "vessels/compound/bottle.json"], "").stdout);
    let (n, profile) = (48.0f64, [[3.0f64, 0.0], [4.0, 2.0], [4.0, 12.0], [1.5, 15.0], [1.2, 19.0]]);
    let area = |r: f64| 0.5 * n * r * r * (std::f64::consts::TAU / n).sin();
    let want: f64 = profile
        .windows(2)
        .map(|w| (w[1][1] - w[0][1]) * (area(w[0][0]) + area(w[1][0]) + (area(w[0][0]) * area(w[1][0])).sqrt()) / 3.0)
        .sum();
    assert!((b["volume"].as_f64().unwrap() - want).abs() <= 1e-12 * want, "{b}");
    assert_eq!(b["portals"].as_array().unwrap().len(), 3);
    assert!((b["upright_max_volume"].as_f64().unwrap() - want).abs() <= 1e-9 * want, "{b}");
}

#[test]
fn bad_compound_vessels_exit_2_naming_the_parts_in_a_vessel_file_and_in_a_session() {
    let cube = |x: f64, y: f64| {
        let c: Vec<String> = (0..8)
            .map(|k| {
                format!(
                    "[{}, {}, {}]",
                    x + 10.0 * (k & 1) as f64,
                    y + 10.0 * ((k >> 1) & 1) as f64,
                    10 * ((k >> 2) & 1)
                )
            })
            .collect();
        format!("{{\"vertices\": [{}]}}", c.join(", "))
    };
    let file = |name: &str, parts: &[String], mouth: &str| {
        scratch(name, &format!("{{\"parts\": [{}], \"mouth\": {mouth}}}", parts.join(", ")))
    };
    let top = "{\"part\": 0, \"vertices\": [2, 3, 7, 6]}";
    for (name, parts, mouth, says) in [
        ("overlap.json", vec![cube(0.0, 0.0), cube(5.0, 0.0)], top, "parts 0 and 1 overlap"),
        ("apart.json", vec![cube(0.0, 0.0), cube(30.0, 0.0)], top, "part 1 touches no other part"),
        (
            "on_portal.json",
            vec![cube(0.0, 0.0), cube(0.0, 10.0)],
            top,
            "the mouth lies on the portal between parts 0 and 1",
        ),
        ("no_part.json", vec![cube(0.0, 0.0)], "{\"part\": 3, \"vertices\": [2, 3, 7, 6]}", "there is no part 3"),
    ] {
        let path = file(name, &parts, mouth);
        let r = decant(&["vessel", "info", path.to_str().unwrap()], "");
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        assert!(
            r.stderr.contains(says) && r.stderr.contains(name) && r.stderr.contains("fix:"),
            "{name}: {}",
            r.stderr
        );
    }
    // A session whose compound vessel is bad is refused with exit 2, naming the session, the
    // vessel file and the part.
    let bad = file("overlap_in_session.json", &[cube(0.0, 0.0), cube(5.0, 0.0)], top);
    let session = scratch(
        "with_bad_compound.json",
        &format!(
            "{{\"name\": \"b\", \"frame_rate\": 24, \"frames\": 2, \"vessels\": [{{\"id\": \"b\", \"shape\": \"{}\", \"pose\": {{\"center\": [0, 0, 0]}}}}]}}",
            bad.display()
        ),
    );
    let r = decant(&["run", session.to_str().unwrap(), "--no-log"], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("with_bad_compound.json")
            && r.stderr.contains("overlap_in_session.json")
            && r.stderr.contains("parts 0 and 1 overlap"),
        "{}",
        r.stderr
    );
}

#[test]
fn report_accuracy_plots_error_against_time_as_an_svg_with_both_axes_labelled() {
    let dir = common::temp_dir("plot");
    let svg = dir.join("accuracy.svg");
    let r = decant(
        &[
            "report",
            "accuracy",
            "vessels/cube_30.json",
            "--quick",
            "--json",
            "--plot",
            svg.to_str().unwrap(),
            "--save",
            dir.join("accuracy.rrd").to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&r.stdout);
    let rows = report["rows"].as_array().unwrap().len();
    // The recording draws the same plot: read back, each row's point sits where the decade
    // ticks put its (ns, |ΔV|), on log axes with y up; exact on the floor labelled 0.
    let log = decant::logging::readback::Logged::from_file(&dir.join("accuracy.rrd")).unwrap();
    let s = decant::logging::readback::STATIC;
    let (ticks, labels) = (&log.points2d["report/ticks"][&s], &log.labels2d["report/ticks"][&s]);
    let tick = |label: &str, axis: usize| -> Vec<(f64, f64)> {
        labels
            .iter()
            .zip(ticks)
            .filter(|(l, p)| {
                l.starts_with(label)
                    && (axis == 0) == (p[1] > ticks.iter().map(|q| q[1]).fold(f32::MIN, f32::max) - 1.0)
            })
            .map(|(l, p)| (l.trim_start_matches("1e").parse::<f64>().unwrap_or(f64::NAN), p[axis] as f64))
            .collect()
    };
    let (xs, ys) = (tick("1e", 0), tick("1e", 1));
    assert!(xs.len() >= 2 && ys.len() >= 2, "decade ticks on both axes: {labels:?}");
    let inv = |t: &[(f64, f64)], page: f64| t[0].0 + (page - t[0].1) / (t[1].1 - t[0].1) * (t[1].0 - t[0].0);
    assert!(ys.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 < w[0].1), "y runs up: larger errors higher: {ys:?}");
    assert!(xs.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1), "x runs right: {xs:?}");
    let floor = labels.iter().position(|l| l.starts_with("0")).map(|i| ticks[i][1] as f64).expect("a floor labelled 0");
    let drawn: Vec<[f32; 2]> = log
        .points2d
        .iter()
        .filter(|(e, _)| e.starts_with("report/series/") && !e.ends_with("/line"))
        .flat_map(|(_, f)| f[&s].clone())
        .collect();
    assert_eq!(drawn.len(), rows, "one point per row");
    for row in report["rows"].as_array().unwrap() {
        let (ns, dv) = (row["v_ns"].as_f64().unwrap(), row["worst_dv"].as_f64().unwrap());
        let found = drawn.iter().any(|p| {
            let x_ok = (inv(&xs, p[0] as f64) - ns.log10()).abs() < 1e-3;
            let y_ok = if dv > 0.0 {
                (inv(&ys, p[1] as f64) - dv.log10()).abs() < 1e-3
            } else {
                (p[1] as f64 - floor).abs() < 1e-3
            };
            x_ok && y_ok
        });
        assert!(found, "row {} ({ns} ns, {dv} cc) is not drawn where the axes put it", row["method"]);
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\"") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("class=\"x-label\"") && text.contains("ns per v query"), "no x label");
    assert!(text.contains("class=\"y-label\"") && text.contains("worst |ΔV|"), "no y label");
    // One marker per row of the report, exact among them, and every element closed.
    assert_eq!(text.matches("class=\"point\"").count(), rows);
    assert!(text.contains(">exact</text>"));
    let count = |s: &str| text.matches(s).count();
    assert_eq!(count("<circle"), count("</circle>"));
    assert_eq!(count("<polygon"), count("</polygon>"));
    assert_eq!(count("<rect class=\"point\"") + count("<rect class=\"key\""), count("</rect>"));
    assert_eq!(count("<text"), count("</text>"));
}

/// The suite's scratch folders: those of test processes no longer running are removed; this
/// process's, a running one's and anything else named so stay.
#[test]
fn the_scratch_folders_of_finished_test_runs_are_removed() {
    if !std::path::Path::new("/proc/self").exists() {
        eprintln!("skipped: no /proc to tell which processes run");
        return;
    }
    let dir = common::temp_dir("stale");
    // No process has the id u32::MAX (Linux's pid_max is at most 2^22); process 1 always runs.
    let gone = [format!("decant-tests-{}", u32::MAX), format!("decant-fuzz-{}", u32::MAX - 1)];
    let kept = [format!("decant-tests-{}", std::process::id()), "decant-tests-1".into(), "decant-tests-notes".into()];
    for name in gone.iter().chain(&kept) {
        std::fs::create_dir_all(dir.join(name).join("inside")).unwrap();
    }
    common::remove_stale(&dir);
    for name in &gone {
        assert!(!dir.join(name).exists(), "{name} stays");
    }
    for name in &kept {
        assert!(dir.join(name).exists(), "{name} was removed");
    }
}

/// `run --certify`: the jug's table of the tower (the hull table over its pour's tilts) is
/// certified cell by cell, the cells it does not certify answered exactly, so its share of exact
/// cells rises by exactly those (against the same run without it); the recording keeps the depth,
/// and `reproduce` makes the same run again.
#[test]
fn run_certify_answers_exactly_the_cells_it_does_not_certify_and_reproduces() {
    let jug = |args: &[&str]| -> Value {
        let r = common::decant(args, "");
        assert_eq!(r.code, 0, "{}", r.stderr);
        let all = json(&r.stdout);
        all["functions"]["vessels"].as_array().unwrap().iter().find(|v| v["id"] == "jug").cloned().expect("the jug")
    };
    let base = ["run", "recordings/champagne_tower.json", "--vessel-functions", "hull-lut", "--json"];
    let plain = jug(&[&base[..], &["--no-log"]].concat());
    assert!(plain["table"]["certified"].is_null() && plain["certify"].is_null(), "{plain}");
    let file = common::scratch_root().join("tower_certified.rrd");
    let file_s = file.to_str().unwrap();
    let certified = jug(&[&base[..], &["--certify", "1", "--save", file_s]].concat());
    assert_eq!(certified["certify"], 1, "{certified}");
    let c = &certified["table"]["certified"];
    let (cells, good) = (c["cells"].as_u64().unwrap() as f64, c["certified"].as_u64().unwrap() as f64);
    assert!(cells > 100.0 && good > 0.5 * cells && good <= cells, "{c}");
    let before = plain["table"]["exact_cells"].as_f64().unwrap();
    let after = certified["table"]["exact_cells"].as_f64().unwrap();
    // cells = (1 − before)·N of the grid's N cells answered from nodes; the others turn exact.
    let expected = before + (cells - good) * (1.0 - before) / cells;
    assert!((after - expected).abs() < 1e-9, "exact cells {before} → {after}, expected {expected}");
    let r = common::decant(&["reproduce", file_s], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("identical"), "{}", r.stdout);
}

/// `report bounds --certify`: per family the share of cells certified and the exact cells before
/// (the JSON's per vessel), no sample above the stated bound (exit 0); with `--compound` the part
/// tables' likewise.
#[test]
fn report_bounds_certifies_each_table_before_sampling_it() {
    let r = common::decant(
        &["report", "bounds", "--vessels", "8", "--samples", "300", "--seed", "5", "--certify", "1", "--json"],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let all = json(&r.stdout);
    let rows = all["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    for row in rows {
        let c = &row["certified"];
        let (cells, good) = (c["cells"].as_u64().unwrap(), c["certified"].as_u64().unwrap());
        assert!(good <= cells, "{row}");
        // Every cell not certified is now exact: the share can only have risen.
        assert!(row["exact_cells"].as_f64().unwrap() >= c["exact_before"].as_f64().unwrap(), "{row}");
        assert!(row["worst"].as_f64().unwrap() <= row["bound"].as_f64().unwrap(), "{row}");
    }
    // Part tables too: every cell not certified answered exactly, and no sample above.
    let r = common::decant(
        &[
            "report",
            "bounds",
            "--vessels",
            "2",
            "--samples",
            "300",
            "--seed",
            "5",
            "--compound",
            "--certify",
            "1",
            "--json",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    for row in json(&r.stdout)["rows"].as_array().unwrap() {
        let c = &row["certified"];
        assert!(c["certified"].as_u64().unwrap() <= c["cells"].as_u64().unwrap(), "{row}");
        assert!(row["exact_cells"].as_f64().unwrap() >= c["exact_before"].as_f64().unwrap(), "{row}");
        assert!(row["worst"].as_f64().unwrap() <= row["bound"].as_f64().unwrap(), "{row}");
    }
}
