//! The user's own checks: `"expect"` in a session, `decant test` on sessions and recordings.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{self, decant, temp_dir};

/// The paper's scene with its shape path made absolute and `expect` replaced, in `dir`.
fn scene_with(dir: &Path, expect: Value) -> PathBuf {
    let text = std::fs::read_to_string(common::recordings_dir().join("catch_hold_spill.json")).unwrap();
    let mut s: Value = serde_json::from_str(&text).unwrap();
    s["vessels"][0]["shape"] = common::vessels_dir().join("hemisphere_r5.json").to_str().unwrap().into();
    s["expect"] = expect;
    let path = dir.join("catch_hold_spill.json");
    std::fs::write(&path, s.to_string()).unwrap();
    path
}

#[test]
fn the_shipped_sessions_hold_their_own_expectations_read_back_from_their_recordings() {
    let out = temp_dir("expect_shipped");
    let r = decant(&["test", "recordings", "--json", "--out", out.to_str().unwrap()], "");
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let tested = v["tested"].as_array().unwrap();
    assert!(tested.len() >= 5, "{} sessions state expectations", tested.len());
    assert!(v["passed"].as_u64().unwrap() >= 20 && v["failed"] == 0, "{v}");
    // Each was checked on the recording it wrote, which exists.
    for t in tested {
        assert!(Path::new(t["recording"].as_str().unwrap()).is_file(), "{t}");
    }
}

#[test]
fn a_wrong_expectation_fails_with_exit_1_naming_it_and_the_value_seen() {
    let dir = temp_dir("expect_wrong");
    let path = scene_with(
        &dir,
        serde_json::json!([
            { "name": "holds what it caught", "path": "plots/vessels/cup/volume", "at": 7.5, "near": 144.0, "within": 0.1 },
            { "name": "holds a litre", "path": "plots/vessels/cup/volume", "at": 7.5, "near": 1000.0, "within": 1.0 },
            { "name": "never spills", "event": "cup: spill start", "never": true }
        ]),
    );
    let junit = dir.join("junit.xml");
    let r = decant(
        &["test", path.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--junit", junit.to_str().unwrap()],
        "",
    );
    assert_eq!(r.code, 1, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("test catch_hold_spill::holds what it caught ... ok"), "{}", r.stdout);
    assert!(r.stdout.contains("test catch_hold_spill::holds a litre ... FAILED"), "{}", r.stdout);
    assert!(r.stdout.contains("not within 1 of 1000"), "{}", r.stdout);
    assert!(r.stdout.contains("test catch_hold_spill::never spills ... FAILED"), "{}", r.stdout);
    assert!(r.stdout.trim_end().ends_with("1 passed, 2 failed (1 sessions)"), "{}", r.stdout);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase ").count(), 3, "{xml}");
    assert_eq!(xml.matches("<failure ").count(), 2, "{xml}");
    // The recording it wrote, checked again on its own: the session it embeds states the same.
    let rrd = dir.join("catch_hold_spill.rrd");
    let again = decant(&["test", rrd.to_str().unwrap(), "--json"], "");
    assert_eq!(again.code, 1, "{}", again.stderr);
    let v: Value = serde_json::from_str(&again.stdout).unwrap();
    assert_eq!((v["passed"].as_u64(), v["failed"].as_u64()), (Some(1), Some(2)), "{v}");
    // And against another session's expectations, with --expect.
    let right = temp_dir("expect_right");
    let other = scene_with(
        &right,
        serde_json::json!([{ "name": "nothing lost", "path": "plots/liquid/conservation_error", "always": true, "min": -1e-9, "max": 1e-9 }]),
    );
    let r = decant(&["test", rrd.to_str().unwrap(), "--expect", other.to_str().unwrap()], "");
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("test catch_hold_spill::nothing lost ... ok"), "{}", r.stdout);
}

/// The accounting's and the fill's series can be checked like any other: the bowl, alone in the
/// scene, holds all of the 144 cc supplied by 7.5 s, a 144 / (2π·5³/3) = 0.550 share of it.
#[test]
fn the_held_sum_and_a_vessels_fill_are_series_a_check_can_name() {
    let dir = temp_dir("expect_fill");
    let fill = 144.0 / (2.0 * std::f64::consts::PI * 125.0 / 3.0);
    let path = scene_with(
        &dir,
        serde_json::json!([
            { "name": "holds all of it", "path": "plots/liquid/held", "at": 7.5, "near": 144.0, "within": 0.1 },
            { "name": "half full", "path": "plots/vessels/cup/fill", "at": 7.5, "near": fill, "within": 0.001 }
        ]),
    );
    let r = decant(&["test", path.to_str().unwrap(), "--out", dir.to_str().unwrap()], "");
    assert_eq!(
        r.code, 0,
        "{}
{}",
        r.stdout, r.stderr
    );
    assert!(r.stdout.trim_end().ends_with("2 passed, 0 failed (1 sessions)"), "{}", r.stdout);
}

#[test]
fn an_expectation_on_a_path_the_session_does_not_log_is_bad_input_naming_the_paths_it_does() {
    let dir = temp_dir("expect_bad");
    let path = scene_with(
        &dir,
        serde_json::json!([{ "name": "x", "path": "plots/vessels/mug/volume", "at": 1.0, "min": 0.0 }]),
    );
    let r = decant(&["test", path.to_str().unwrap(), "--out", dir.to_str().unwrap()], "");
    assert_eq!(r.code, 2, "{}\n{}", r.stdout, r.stderr);
    for needle in ["expect[0].path", "plots/vessels/mug/volume", "plots/vessels/cup/volume", path.to_str().unwrap()] {
        assert!(r.stderr.contains(needle), "{needle}: {}", r.stderr);
    }
    assert!(!dir.join("catch_hold_spill.rrd").exists(), "nothing is run");
    // A session without expectations named directly is refused the same way.
    let plain = dir.join("plain.json");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    s.as_object_mut().unwrap().remove("expect");
    std::fs::write(&plain, s.to_string()).unwrap();
    let r = decant(&["test", plain.to_str().unwrap()], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("states no expectations"), "{}", r.stderr);
}

#[test]
fn diff_finds_two_runs_of_a_session_the_same_and_names_what_one_changed_number_moves() {
    let dir = temp_dir("diff");
    let run = |session: &Path, rrd: &str| {
        let r = decant(&["run", session.to_str().unwrap(), "--save", dir.join(rrd).to_str().unwrap()], "");
        assert_eq!(r.code, 0, "{}", r.stderr);
        dir.join(rrd)
    };
    let base = scene_with(&dir, serde_json::json!([]));
    let (a, b) = (run(&base, "a.rrd"), run(&base, "b.rrd"));
    let same = decant(&["diff", a.to_str().unwrap(), b.to_str().unwrap()], "");
    assert_eq!(same.code, 0, "{}\n{}", same.stdout, same.stderr);
    assert!(same.stdout.starts_with("same: "), "{}", same.stdout);
    // The tap at 25 cc/s instead of 24, in whole particles of 0.1 cc: what it has supplied by
    // frame k is ⌊10·k·rate/24⌋/10, which first differs at the k where ⌊10.41…·k⌋ ≠ 10·k.
    let other = temp_dir("diff_other");
    let changed = scene_with(&other, serde_json::json!([]));
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&changed).unwrap()).unwrap();
    s["faucets"][0]["rate_cc_per_s"] = 25.0.into();
    std::fs::write(&changed, s.to_string()).unwrap();
    let c = run(&changed, "c.rrd");
    let first = (1..).find(|k: &i64| (10 * k * 25) / 24 != 10 * k).unwrap();
    let r = decant(&["diff", a.to_str().unwrap(), c.to_str().unwrap(), "--json"], "");
    assert_eq!(r.code, 1, "{}\n{}", r.stdout, r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let supplied = v["differs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["entity"] == "plots/liquid/supplied")
        .expect("supplied differs");
    assert_eq!(supplied["first_frame"].as_i64(), Some(first), "{supplied}");
    assert!((supplied["first_time"].as_f64().unwrap() - first as f64 / 24.0).abs() < 1e-12);
    // What changed in the input, by field: the tap's rate, and only that (the two sessions sit
    // in different folders, with the same absolute shape path).
    let inputs: Vec<&str> = v["inputs_differ"].as_array().unwrap().iter().map(|x| x.as_str().unwrap()).collect();
    assert_eq!(inputs, ["session.faucets[0].rate_cc_per_s: 24 against 25.0"], "{v}");
    // Restricted to one family of paths, and with a tolerance wide enough, they agree.
    let only = decant(
        &["diff", a.to_str().unwrap(), c.to_str().unwrap(), "--json", "--path", "plots/vessels/*/max_volume"],
        "",
    );
    let v: Value = serde_json::from_str(&only.stdout).unwrap();
    assert_eq!((only.code, v["differs"].as_array().unwrap().len()), (0, 0), "{v}");
    // (The plots are logged every frame; what is drawn, such as the particles, only when there is
    // some, so there one run logs frames the other does not, which no tolerance makes the same.)
    let wide =
        decant(&["diff", a.to_str().unwrap(), c.to_str().unwrap(), "--path", "plots/*", "--absolute", "1e6"], "");
    assert_eq!(wide.code, 0, "{}", wide.stdout);
    // Bad input: exit 2.
    assert_eq!(decant(&["diff", a.to_str().unwrap(), "no_such.rrd"], "").code, 2);
    assert_eq!(decant(&["diff", a.to_str().unwrap(), b.to_str().unwrap(), "--relative", "-1"], "").code, 2);
}

#[test]
fn the_python_example_checks_a_recording_with_the_rerun_sdks_reader() {
    let python = std::process::Command::new("python3").args(["-c", "import rerun.experimental"]).output();
    if !python.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: python3 with rerun-sdk 0.36.3 is not installed");
        return;
    }
    let dir = temp_dir("python");
    let check = |session: &Path, rrd: &str| {
        let rrd = dir.join(rrd);
        let r = decant(&["run", session.to_str().unwrap(), "--save", rrd.to_str().unwrap()], "");
        assert_eq!(r.code, 0, "{}", r.stderr);
        let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/check_recording.py");
        std::process::Command::new("python3").arg(example).arg(&rrd).output().unwrap()
    };
    let ok = check(&scene_with(&dir, serde_json::json!([])), "scene.rrd");
    assert!(ok.status.success(), "{}{}", String::from_utf8_lossy(&ok.stdout), String::from_utf8_lossy(&ok.stderr));
    // Tilted to 30° instead of 60°, the bowl keeps a larger cap: the example's check fails.
    let other = temp_dir("python_30");
    let path = scene_with(&other, serde_json::json!([]));
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for k in [2, 3] {
        s["vessels"][0]["pose"][k]["theta"] = 30.0.into();
    }
    std::fs::write(&path, s.to_string()).unwrap();
    let failed = check(&path, "thirty.rrd");
    assert!(!failed.status.success(), "a 30° tilt passed the 60° check");
    assert!(
        String::from_utf8_lossy(&failed.stderr).contains("AssertionError"),
        "{}",
        String::from_utf8_lossy(&failed.stderr)
    );
}

#[test]
fn the_recording_readers_documented_example_holds_on_the_papers_scene() {
    // The example in `logging::readback`'s docs (which are not compiled as doctests), run.
    use decant::logging::readback::Logged;
    let dir = temp_dir("readback_example");
    let rrd = dir.join("catch_hold_spill.rrd");
    let r = decant(
        &["run", scene_with(&dir, serde_json::json!([])).to_str().unwrap(), "--save", rrd.to_str().unwrap()],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let logged = Logged::from_file(&rrd).unwrap();
    let volume = logged.series("plots/vessels/cup/volume").expect("logged");
    let (_, last) = volume.iter().next_back().expect("a frame");
    assert!((last - 6.734).abs() <= 0.1, "{last}");
    let error = logged.series("plots/liquid/conservation_error").expect("logged");
    assert!(error.values().all(|e| e.abs() <= 1e-9));
    assert!(logged.texts.iter().any(|(_, entity, text)| entity == "events" && text == "cup: spill start"));
}
