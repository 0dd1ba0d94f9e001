//! The stability suite (`decant check stability`) runs here with its fast settings: every case
//! must keep every invariant it states.

use crate::common;

use decant::stability::{self, Settings};

#[test]
fn every_stability_case_keeps_its_invariants() {
    let settings = Settings { quick: true, record: false, root: ".".into(), outflow: None };
    let outcomes = stability::run(&settings, &[]).expect("the suite runs");
    assert_eq!(outcomes.len(), stability::suite().len());
    assert!(outcomes.len() >= 16, "the issue asks for at least 16 cases");
    let failed: Vec<String> = outcomes
        .iter()
        .flat_map(|o| {
            o.checks.iter().filter(|c| !c.pass).map(move |c| format!("{}: {} ({})", o.name, c.what, c.detail))
        })
        .collect();
    assert!(failed.is_empty(), "broken invariants:\n{}", failed.join("\n"));
    for o in &outcomes {
        assert!(o.checks.len() >= 2, "{} checks too little", o.name);
        assert_eq!(o.non_finite, 0, "{}", o.name);
    }
}

#[test]
fn check_stability_prints_json_and_records_the_cases() {
    let dir = common::temp_dir("stability-save");
    let file = dir.join("cases.rrd");
    let r = common::decant(
        &[
            "check",
            "stability",
            "--quick",
            "--json",
            "--case",
            "inverted",
            "--case",
            "timestep",
            "--save",
            file.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        assert_eq!(c["pass"], true, "{c}");
        assert!(c["worst_conservation_error"].as_f64().is_some() && c["checks"].as_array().unwrap().len() >= 2);
    }
    // One recording per run of a case plus one of each case's checks, all readable.
    use decant::logging::readback::Logged;
    let logged = Logged::from_file(&file).expect("the recording reads back");
    assert!(logged.texts.iter().any(|t| t.2.contains("PASS")), "the checks are in the event log");
    let n = Logged::recordings_in(&file).unwrap();
    // inverted: one run; timestep: three; plus one recording of checks per case.
    assert_eq!(n, 6, "{n} recordings");
}

#[test]
fn a_failing_case_exits_1_and_an_unknown_case_exits_2() {
    // A copy of the cases in which the "full" cup starts above Vm: it must spill, which breaks
    // the case's own invariants.
    let root = common::temp_dir("stability-broken");
    for sub in ["recordings/stability", "vessels/stability"] {
        std::fs::create_dir_all(root.join(sub)).unwrap();
        for e in std::fs::read_dir(sub).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, root.join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
    for f in ["cylinder_cup.json", "cube_30.json", "hemisphere_r5.json"] {
        std::fs::copy(format!("vessels/{f}"), root.join("vessels").join(f)).unwrap();
    }
    let case = root.join("recordings/stability/empty_and_full.json");
    let text = std::fs::read_to_string(&case).unwrap().replace("\"volume\": \"full\"", "\"volume\": 600");
    std::fs::write(&case, text).unwrap();
    let r = common::decant(
        &["check", "stability", "--quick", "--case", "empty_and_full", "--root", root.to_str().unwrap()],
        "",
    );
    assert_eq!(r.code, 1, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("FAIL") && r.stdout.contains("✗"), "{}", r.stdout);
    let r = common::decant(&["check", "stability", "--case", "no_such_case"], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--case") && r.stderr.contains("inverted"), "{}", r.stderr);
}

/// The weir outflow (issue 28) on every vessel of every case: the cases' own checks assume the
/// paper's instant spill (the inverted cup no longer empties in one frame), but every cc stays
/// accounted for on every frame and nothing turns non-finite.
#[test]
fn every_stability_case_conserves_with_the_weir_on_every_vessel() {
    let outflow = Some(decant::interaction::weir::Outflow::Weir { discharge_coefficient: 0.6 });
    let settings = Settings { quick: true, record: false, root: ".".into(), outflow };
    let outcomes = stability::run(&settings, &[]).expect("the suite runs");
    for o in &outcomes {
        for c in o.checks.iter().filter(|c| c.what.starts_with("volume conserved")) {
            assert!(c.pass, "{}: {} ({})", o.name, c.what, c.detail);
        }
        assert!(o.worst_conservation_error <= 1e-6, "{}: {} cc", o.name, o.worst_conservation_error);
        assert_eq!(o.non_finite, 0, "{}", o.name);
    }
}
