//! decant's own f64 hull against parry3d-f64's on the 1024-gon rim that parry's f32 build broke
//! and on every shipped vessel's input points: the same vertices, the same volume to 1e-12.

use std::path::PathBuf;

use decant::vessel::hull::convex_hull;
use decant::vessel::shapes::Generate;
use glam::DVec3;

/// The points a vessel file gives its cavity hull: listed vertices, a generator's points, or an
/// OBJ's `v` lines.
fn input_points(path: &PathBuf) -> Vec<DVec3> {
    let text = std::fs::read_to_string(path).unwrap();
    if path.extension().is_some_and(|e| e == "obj") {
        return text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                DVec3::new(c[0], c[1], c[2])
            })
            .collect();
    }
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    if let Some(g) = v.get("generate") {
        let g: Generate = serde_json::from_value(g.clone()).unwrap();
        return g.points().0;
    }
    v["vertices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| DVec3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()))
        .collect()
}

/// parry3d-f64's hull of `points`: vertices and triangles (its vectors are glam 0.33, through
/// `[f64; 3]`).
fn parry_hull(points: &[DVec3]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let input: Vec<parry3d_f64::math::Vector3> =
        points.iter().map(|p| parry3d_f64::math::Vector3::from_array(p.to_array())).collect();
    let (v, t) = parry3d_f64::transformation::try_convex_hull(&input).expect("parry builds a hull");
    (v.iter().map(|p| DVec3::from_array(p.to_array())).collect(), t)
}

/// The signed volume of a closed triangle mesh, about its vertex mean.
fn volume(v: &[DVec3], t: &[[u32; 3]]) -> f64 {
    let m = v.iter().copied().sum::<DVec3>() / v.len() as f64;
    t.iter().map(|t| t.map(|i| v[i as usize] - m)).map(|[a, b, c]| a.dot(b.cross(c))).sum::<f64>() / 6.0
}

/// Positions as sortable bit patterns (parry's vertices are copies of input points).
fn keys(v: &[DVec3]) -> Vec<[u64; 3]> {
    let mut k: Vec<[u64; 3]> = v.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
    k.sort();
    k
}

fn same_hull(name: &str, points: &[DVec3]) {
    let (ours, _) = convex_hull(points).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (pv, pt) = parry_hull(points);
    assert_eq!(
        keys(&ours.vertices),
        keys(&pv),
        "{name}: the hull vertices differ ({} against parry's {})",
        ours.vertices.len(),
        pv.len()
    );
    let (a, b) = (volume(&ours.vertices, &ours.triangles), volume(&pv, &pt));
    assert!((a - b).abs() <= 1e-12 * a.abs(), "{name}: volume {a} against parry's {b}");
    assert!((ours.volume - b).abs() <= 1e-12 * b.abs(), "{name}: stored volume {} against parry's {b}", ours.volume);
}

#[test]
fn decants_hull_and_parrys_f64_hull_agree_on_the_fine_rim_and_every_shipped_vessel() {
    // The rim that parry's f32 hull lost a vertex of: 1024 segments at r = 4 cm (sagitta 1.9e-5 cm).
    let rim = Generate::Cylinder { radius: 4.0, height: 10.0, segments: 1024 };
    let points = rim.points().0;
    assert_eq!(points.len(), 2048);
    same_hull("1024-gon cylinder", &points);
    let dir = crate::common::vessels_dir();
    let mut files: Vec<PathBuf> = [dir.clone(), dir.join("stability")]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("json" | "obj")))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    for f in &files {
        // A compound vessel's parts are hulls each.
        let text = std::fs::read_to_string(f).unwrap();
        let parts = serde_json::from_str::<serde_json::Value>(&text).ok().and_then(|v| v.get("parts").cloned());
        match parts {
            Some(parts) => {
                for (k, part) in parts.as_array().unwrap().iter().enumerate() {
                    let points: Vec<DVec3> = part["vertices"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|p| DVec3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()))
                        .collect();
                    let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    if k == 1 && name == "flat_part.json" {
                        continue; // the part with no volume, refused by both
                    }
                    if k == 1 && name == "thin_joint.json" {
                        // A slab 0.001 cm thick (2 × 2 cm): parry's hull flattens it to its 4
                        // corners on one side (its tolerance is coarser); decant keeps all 8.
                        let (ours, _) = decant::vessel::hull::convex_hull(&points).unwrap();
                        assert_eq!(ours.vertices.len(), 8, "the sliver keeps its 8 corners");
                        assert!((ours.volume - 0.004).abs() < 1e-12, "its volume {}", ours.volume);
                        continue;
                    }
                    same_hull(&format!("{} part {k}", f.display()), &points);
                }
            }
            None => same_hull(&f.display().to_string(), &input_points(f)),
        }
    }
}
