//! `decant vessel show`: the recording read back with the SDK's decoder, its maps and plots
//! checked against `decant vessel query` (a separate code path) and closed forms.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{decant, scratch, temp_dir, vessels_dir};
use decant::logging::readback::Logged;

/// Run `decant vessel show VESSEL --save OUT extra...` and read the recording back.
fn show(vessel: &str, name: &str, extra: &[&str]) -> Logged {
    let out = temp_dir(&format!("inspector_{name}")).join("show.rrd");
    let mut args = vec!["vessel", "show", vessel, "--save", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let run = decant(&args, "");
    assert_eq!(run.code, 0, "{vessel}: {}", run.stderr);
    assert!(run.stderr.contains(out.to_str().unwrap()), "the recording is named: {}", run.stderr);
    Logged::from_file(&out).unwrap()
}

/// Each map's rows (θ) and columns (φ), degrees, from `meta/maps`.
fn grids(log: &Logged) -> serde_json::Map<String, Value> {
    let text = log.documents.get("meta/maps").expect("meta/maps is logged");
    serde_json::from_str::<Value>(text).unwrap().as_object().unwrap().clone()
}

fn degrees(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// `decant vessel query FILE [args]` on `queries`, one answer per line.
fn query(vessel: &str, args: &[&str], queries: &[Value]) -> Vec<Value> {
    let input: String = queries.iter().map(|q| format!("{q}\n")).collect();
    let out = decant(&[&["vessel", "query", vessel], args].concat(), &input);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let answers: Vec<Value> = out.stdout.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(answers.len(), queries.len());
    answers
}

/// Each pixel of the Vm map equals `vessel query`'s `max_volume` at the pixel's tilt, to f32.
/// `vessel query` at `levels` exactly and with `table` (its options): the largest |ΔV| of each
/// run of `per` consecutive levels (one pixel's).
fn worst_dv(vessel: &str, table: &[&str], levels: &[Value], per: usize) -> Vec<f64> {
    let (exact, table) = (query(vessel, &[], levels), query(vessel, table, levels));
    let dv = |q: usize| (table[q]["volume"].as_f64().unwrap() - exact[q]["volume"].as_f64().unwrap()).abs();
    (0..levels.len() / per).map(|n| (n * per..(n + 1) * per).map(dv).fold(0.0f64, f64::max)).collect()
}

fn vm_map_matches_query(vessel: &str, log: &Logged, step: f64) -> (Vec<f64>, Vec<f64>, Vec<f32>) {
    let grid = grids(log);
    let (theta, phi) = (degrees(&grid["vm"]["theta"]), degrees(&grid["vm"]["phi"]));
    // The documented grid: θ from 90° down to −90° by the step (both poles), φ from −180° by it.
    assert_eq!(theta.len(), (180.0 / step) as usize + 1);
    assert_eq!(phi.len(), (360.0 / step) as usize);
    for (i, t) in theta.iter().enumerate() {
        assert!((t - (90.0 - i as f64 * step)).abs() < 1e-9, "row {i} at θ {t}");
    }
    for (j, p) in phi.iter().enumerate() {
        assert!((p - (-180.0 + j as f64 * step)).abs() < 1e-9, "column {j} at φ {p}");
    }
    let (w, h, values) = log.depth_images.get("maps/vm/image").expect("the Vm map is a depth image").clone();
    assert_eq!((w as usize, h as usize), (phi.len(), theta.len()));
    let queries: Vec<Value> = theta
        .iter()
        .flat_map(|t| phi.iter().map(move |p| serde_json::json!({ "theta": t, "phi": p, "volume": 1e9 })))
        .collect();
    let answers = query(vessel, &[], &queries);
    for (k, a) in answers.iter().enumerate() {
        let vm = a["max_volume"].as_f64().unwrap() as f32;
        let px = values[k];
        assert!(
            (px - vm).abs() <= 2.0 * f32::EPSILON * vm.abs().max(1e-3),
            "{vessel}: pixel (row {}, column {}) at θ {} φ {}: {px} in the map, {vm} from vessel query",
            k / phi.len(),
            k % phi.len(),
            theta[k / phi.len()],
            phi[k % phi.len()]
        );
    }
    (theta, phi, values)
}

#[test]
fn the_hemispheres_vm_map_equals_vessel_query_at_every_pixel_and_the_tables_maps_their_error() {
    let vessel = "vessels/hemisphere_r5.json";
    let log = show(vessel, "hemisphere", &["--step", "5"]);
    let (theta, phi, vm) = vm_map_matches_query(vessel, &log, 5.0);
    // Upright it holds the whole bowl: (2/3)πr³ (the mesh is scaled to hold the true volume).
    let upright =
        theta.iter().position(|t| *t == 0.0).unwrap() * phi.len() + phi.iter().position(|p| *p == 0.0).unwrap();
    let bowl = 2.0 / 3.0 * std::f64::consts::PI * 125.0;
    assert!(((vm[upright] as f64) - bowl).abs() <= 1e-6 * bowl, "upright Vm {} against (2/3)πr³ = {bowl}", vm[upright]);
    // Upside down (θ 0°, φ −180°) it holds nothing.
    assert_eq!(vm[theta.iter().position(|t| *t == 0.0).unwrap() * phi.len()], 0.0);

    // Each table's map: at the centre of each of its cells, the largest |v_table − v_exact| over
    // the documented levels, each side answered by `vessel query` with and without the table.
    let grid = grids(&log);
    for (method, step) in [("paper-lut", 2.5), ("hull-lut", 5.0)] {
        let (t, p) = (degrees(&grid[method]["theta"]), degrees(&grid[method]["phi"]));
        assert_eq!((t.len(), p.len()), ((180.0 / step) as usize, (360.0 / step) as usize), "{method}");
        assert!((t[0] - (90.0 - step / 2.0)).abs() < 1e-9 && (p[0] - (-180.0 + step / 2.0)).abs() < 1e-9);
        let (w, h, err) = log.depth_images.get(&format!("maps/{method}/image")).unwrap().clone();
        assert_eq!((w as usize, h as usize), (p.len(), t.len()));
        let worst = (0..err.len()).max_by(|a, b| err[*a].total_cmp(&err[*b])).unwrap();
        let pixels: Vec<usize> = (0..err.len()).step_by(err.len() / 23).chain([worst]).collect();
        let tilts: Vec<(f64, f64)> = pixels.iter().map(|k| (t[k / p.len()], p[k % p.len()])).collect();
        let ends = query(
            vessel,
            &[],
            &tilts.iter().map(|(t, p)| serde_json::json!({ "theta": t, "phi": p, "volume": 1e9 })).collect::<Vec<_>>(),
        );
        let mut levels = Vec::new();
        for (n, (t, p)) in tilts.iter().enumerate() {
            let (lo, hi) = (ends[n]["bottom"].as_f64().unwrap(), ends[n]["height"].as_f64().unwrap());
            for m in 0..=32 {
                let h = if m == 32 { hi } else { lo + (hi - lo) * (m as f64 + 0.5) / 32.0 };
                levels.push(serde_json::json!({ "theta": t, "phi": p, "height": h }));
            }
        }
        let dvs = worst_dv(vessel, &["--method", method], &levels, 33);
        for (n, (k, dv)) in pixels.iter().zip(dvs).enumerate() {
            assert!(
                ((err[*k] as f64) - dv).abs() <= 1e-6 * dv.max(1e-3),
                "{method} at θ {} φ {}: {} in the map, {dv} from vessel query",
                tilts[n].0,
                tilts[n].1,
                err[*k]
            );
        }
        assert!(err[worst] > 0.0, "{method}: the table errs somewhere");
    }
}

#[test]
fn the_cubes_functions_at_tilt_0_are_the_closed_forms_and_its_vm_map_equals_vessel_query() {
    let vessel = "vessels/cube_30.json";
    let log = show(vessel, "cube", &[]);
    vm_map_matches_query(vessel, &log, 2.5);
    // Upright, C is the cube's centre: v(H) = 900 (H + 15) from the floor at −15 cm to the mouth
    // at 15 cm, where it stops (Vm = 27 000 cc); A = 900 cm² between them.
    let held = &log.tilt_strips2d["functions/volume/data/held"][&0][0];
    assert!(held.len() > 50, "{} points", held.len());
    for [h, v] in held {
        let exact = 900.0 * (*h as f64 + 15.0).clamp(0.0, 30.0);
        assert!(((*v as f64) - exact).abs() <= 1e-6 * 27000.0, "v({h}) = {v}, closed form {exact}");
    }
    assert!((held.last().unwrap()[0] - 15.0).abs() < 1e-5, "v is drawn up to F_y = 15 cm");
    for [h, v] in &log.tilt_strips2d["functions/volume/data/above_F"][&0][0] {
        assert!((*h as f64) >= 15.0 - 1e-5 && (*v - 27000.0).abs() <= 0.01, "above F: v({h}) = {v}");
    }
    for [h, a] in &log.tilt_strips2d["functions/area/data/curve"][&0][0] {
        let h = *h as f64;
        if h > -15.0 + 1e-4 && h < 15.0 - 1e-4 {
            assert!((a - 900.0).abs() < 1e-3, "A({h}) = {a}");
        } else if !(-15.0 - 1e-4..=15.0 + 1e-4).contains(&h) {
            assert_eq!(*a, 0.0, "A({h}) outside the cube");
        }
    }
    for [h, a] in &log.tilt_strips2d["functions/area/data/above_F"][&0][0] {
        assert!(*h as f64 <= 15.0 + 1e-5 || *a == 0.0, "beyond F: A({h}) = {a}");
    }
    // F upright is a mouth corner at the top (y = 15 relative to C); one sample per degree.
    let marks = &log.tilt_points2d["functions/volume/data/marks"];
    assert_eq!(marks.keys().copied().collect::<Vec<i64>>(), (0..=180).collect::<Vec<i64>>());
    assert_eq!(marks[&0], vec![[15.0f32, 27000.0]]);
    // The maps' markers follow the sweep: upright is θ 0°, φ 0° in the Vm map's middle.
    let cross = &log.tilt_strips2d["maps/vm/tilt"][&0];
    let centre = [(cross[0][0][0] + cross[0][1][0]) / 2.0, (cross[1][0][1] + cross[1][1][1]) / 2.0];
    assert!(
        (centre[0] - 72.5).abs() < 1e-4 && (centre[1] - 36.5).abs() < 1e-4,
        "{centre:?}: θ 0°, φ 0° is pixel (row 36, column 72)"
    );
}

#[test]
fn a_compound_vessels_vm_map_equals_vessel_query_and_its_part_tables_map_their_error() {
    let vessel = "vessels/compound/bottle.json";
    let log = show(vessel, "bottle", &["--step", "5"]);
    vm_map_matches_query(vessel, &log, 5.0);
    assert!(!log.depth_images.contains_key("maps/paper-lut/image"), "the paper's table is of convex cavities");
    let note = log.documents.get("meta/tables").expect("a note on the tables");
    assert!(note.contains("one table per part"), "{note}");
    assert!(log.entities.iter().any(|e| e.starts_with("world/vessel/parts/")), "the parts are drawn");
    assert!(log.entities.iter().any(|e| e == "world/vessel/portals"));
    // The per-part table's map: at its cells' centres, the largest |v_table − v_exact| of the
    // liquid filling from the lowest point, over the parts' heights, as `vessel query` answers
    // with and without the table.
    let grid = grids(&log);
    let (t, p) = (degrees(&grid["hull-lut"]["theta"]), degrees(&grid["hull-lut"]["phi"]));
    let (_, _, err) = log.depth_images.get("maps/hull-lut/image").unwrap().clone();
    assert_eq!(err.len(), t.len() * p.len());
    let worst = (0..err.len()).max_by(|a, b| err[*a].total_cmp(&err[*b])).unwrap();
    // Some pixels spread over the map, the worst, and some where the table answers (not 0).
    let answered = (0..err.len()).filter(|k| err[*k] > 0.0);
    let pixels: Vec<usize> =
        (0..err.len()).step_by(err.len() / 11).chain(answered.step_by(97).take(6)).chain([worst]).collect();
    let v = decant::vessel::file::load_compound(std::path::Path::new(vessel)).unwrap().unwrap().vessel;
    let c = v.compound().unwrap();
    let mut levels = Vec::new();
    for k in &pixels {
        let (th, ph) = (t[k / p.len()], p[k % p.len()]);
        let up = decant::Tilt::from_degrees(th, ph).up_in_vessel();
        let heights = c.parts.iter().flat_map(|h| &h.vertices).map(|x| up.dot(*x));
        let (lo, hi) = heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
        for m in 0..=32 {
            let h = if m == 32 { hi } else { lo + (hi - lo) * (m as f64 + 0.5) / 32.0 };
            levels.push(serde_json::json!({ "theta": th, "phi": ph, "height": h }));
        }
    }
    let dvs = worst_dv(vessel, &["--method", "hull-lut", "--dtheta", "2.5", "--dphi", "2.5", "--dh", "1"], &levels, 33);
    for (k, dv) in pixels.iter().zip(dvs) {
        assert!(
            ((err[*k] as f64) - dv).abs() <= 1e-6 * dv.max(1e-3),
            "pixel {k}: {} in the map, {dv} from vessel query",
            err[*k]
        );
    }
    assert!(
        err[worst] > 0.0 && err[worst] <= 0.1,
        "the part tables err somewhere, within one particle: {}",
        err[worst]
    );
}

#[test]
fn every_view_of_the_inspector_shows_logged_entities_and_about_explains_them() {
    let log = show("vessels/cube_30.json", "views", &["--step", "10"]);
    assert!(!log.view_origins.is_empty());
    for (_, origin) in &log.view_origins {
        let o = origin.trim_start_matches('/');
        assert!(log.entities.iter().any(|e| e.starts_with(o)), "the view at {origin} shows nothing");
    }
    assert_eq!(log.eyes.len(), 1, "the 3-D view's eye is set");
    let about = &log.documents["meta/about"];
    for needle in ["Timeline `tilt`", "v(H)", "A(H)", "Vm", "paper-lut", "hull-lut", "legend", "F"] {
        assert!(about.contains(needle), "meta/about does not explain {needle}: {about}");
    }
}

#[test]
fn show_saves_to_recordings_out_by_default() {
    let dir = temp_dir("inspector_default");
    let vessel: PathBuf = vessels_dir().join("cube_30.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_decant"))
        .args(["vessel", "show", vessel.to_str().unwrap(), "--step", "10"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let file = Path::new("recordings/out/vessel_cube_30.rrd");
    assert!(String::from_utf8_lossy(&out.stderr).contains(file.to_str().unwrap()));
    assert!(dir.join(file).is_file());
}

#[test]
fn bad_input_to_show_exits_2_naming_the_file_or_option() {
    let missing = decant(&["vessel", "show", "vessels/no_such_vessel.json"], "");
    assert_eq!(missing.code, 2, "{}", missing.stderr);
    assert!(missing.stderr.contains("vessels/no_such_vessel.json"), "{}", missing.stderr);
    let bad = scratch("inspector_bad.json", r#"{"vertices": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "mouth": [0, 1, 9]}"#);
    let r = decant(&["vessel", "show", bad.to_str().unwrap()], "");
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains(bad.to_str().unwrap()) && r.stderr.contains("mouth[2]"), "{}", r.stderr);
    assert!(r.stderr.contains("fix:"), "{}", r.stderr);
    for args in [["--step", "7"], ["--phi", "nan"]] {
        let r = decant(&["vessel", "show", "vessels/cube_30.json", args[0], args[1]], "");
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(args[0]), "{args:?}: {}", r.stderr);
    }
    for r in [missing, r] {
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    }
}

#[test]
fn the_inspectors_liquid_solid_holds_vm_at_every_tilt_of_the_sweep() {
    // The fullest liquid drawn as a solid: its volume from the mesh alone (divergence theorem)
    // is Vm from `vessel query` at that tilt, for a convex and a compound vessel.
    for (vessel, name) in
        [("vessels/hemisphere_r5.json", "hemisphere_solid"), ("vessels/compound/bottle.json", "bottle_solid")]
    {
        let log = show(vessel, name, &["--step", "15"]);
        let meshes = log.tilt_meshes.get("world/vessel/liquid").expect("the liquid solid is logged");
        let tilts: Vec<i64> = meshes.keys().copied().filter(|t| t % 10 == 0).collect();
        let queries: Vec<Value> =
            tilts.iter().map(|&t| serde_json::json!({ "theta": t as f64, "phi": 0.0, "volume": 1e9 })).collect();
        let answers = query(vessel, &[], &queries);
        for (t, a) in tilts.iter().zip(&answers) {
            let (p, tr) = &meshes[t];
            let v = crate::common::mesh_volume(p, tr);
            let vm = a["max_volume"].as_f64().unwrap();
            assert!((v - vm).abs() <= 1e-5 * vm.max(1.0), "{vessel} θ {t}: solid {v} cc, Vm {vm} cc");
        }
        assert!(tilts.len() >= 10, "{vessel}: {tilts:?}");
    }
}
