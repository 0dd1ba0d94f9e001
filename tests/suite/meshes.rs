//! Vessels from meshes as people have them (issue 24): the real meshes in `../shared/data/meshes/`
//! (skipped without them) against independent computations, and generated meshes for every defect
//! decant repairs or refuses.

use std::path::Path;

use glam::DVec3;
use serde_json::Value;

use crate::common::{decant, scratch, shared_mesh, shared_vessel};

/// A minimal OBJ reader of the test's own (`v`, `f`, `o` lines), in cm with z up read as
/// (x, z, −y): the mesh as an independent computation sees it, with each triangle's object.
/// Each triangle also carries its share of its quad's warp: the tetrahedron of the quad's four
/// corners, by which its two triangulations differ (0 for triangles).
fn read_obj(path: &Path, scale: f64) -> (Vec<DVec3>, Vec<[usize; 3]>, Vec<String>, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut v, mut t, mut o, mut warps) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut object = String::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => {
                let c: Vec<f64> = w[1..4].iter().map(|x| x.parse().unwrap()).collect();
                v.push(DVec3::new(c[0], c[2], -c[1]) * scale);
            }
            Some(&"o") => object = w[1].to_string(),
            Some(&"f") => {
                let idx: Vec<usize> =
                    w[1..].iter().map(|x| x.split('/').next().unwrap().parse::<usize>().unwrap() - 1).collect();
                let warp = if idx.len() == 4 {
                    let [a, b, c, d]: [DVec3; 4] = [0, 1, 2, 3].map(|k: usize| v[idx[k]]);
                    ((b - a).dot((c - a).cross(d - a)) / 6.0).abs()
                } else {
                    assert_eq!(idx.len(), 3, "the test reads triangles and quads");
                    0.0
                };
                for k in 1..idx.len() - 1 {
                    t.push([idx[0], idx[k], idx[k + 1]]);
                    o.push(object.clone());
                    warps.push(warp / (idx.len() - 2) as f64);
                }
            }
            _ => {}
        }
    }
    (v, t, o, warps)
}

/// The triangle clipped to `n·x ≤ h` (Sutherland–Hodgman).
fn clip(tri: [DVec3; 3], n: DVec3, h: f64) -> Vec<DVec3> {
    let mut out = Vec::new();
    for k in 0..3 {
        let (a, b) = (tri[k], tri[(k + 1) % 3]);
        let (da, db) = (n.dot(a) - h, n.dot(b) - h);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// The divergence theorem over triangles clipped to the half-space `n·x ≤ h`, about a point on
/// its plane (the cap there adds nothing): the volume a closed surface encloses below the plane.
fn volume_below(tris: &[[DVec3; 3]], n: DVec3, h: f64) -> f64 {
    let p = n * h;
    let mut six = 0.0;
    for t in tris {
        let poly = clip(*t, n, h);
        for k in 1..poly.len().saturating_sub(1) {
            six += (poly[0] - p).dot((poly[k] - p).cross(poly[k + 1] - p));
        }
    }
    six / 6.0
}

/// The up vector in a vessel's frame at tilt (θ, φ) (README's convention).
fn up(theta: f64, phi: f64) -> DVec3 {
    let (t, p) = (theta.to_radians(), phi.to_radians());
    DVec3::new(t.sin(), t.cos() * p.cos(), -t.cos() * p.sin())
}

/// decant's v(H) (H absolute along `n`, cm) of a vessel file, compound or convex, and its volume.
fn decant_v(path: &Path) -> (Box<dyn Fn(DVec3, f64) -> f64>, f64) {
    if let Some(c) = decant::vessel::file::load_compound(path).unwrap_or_else(|e| panic!("{e}")) {
        let volume = c.compound.volume;
        let k = c.compound;
        return (Box::new(move |n, h| k.fill_volume(n, h)), volume);
    }
    let v = decant::vessel::file::load(path).unwrap_or_else(|e| panic!("{e}")).vessel;
    let volume = v.cavity.volume;
    (Box::new(move |n, h| v.at_up(n).volume(h - n.dot(v.center))), volume)
}

fn info(path: &Path) -> Value {
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    serde_json::from_str(&run.stdout).unwrap()
}

fn repairs(v: &Value) -> Vec<(String, u64)> {
    v["repairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["kind"].as_str().unwrap().to_string(), r["count"].as_u64().unwrap()))
        .collect()
}

#[test]
fn the_real_mug_loads_with_its_walls_and_holds_what_its_inner_wall_encloses() {
    let Some(mug) = shared_mesh("mug.obj") else { return };
    let cut = 0.0995;
    let path = shared_vessel("real_mug", &mug, cut);
    // Independently: the inner wall is what is reached from the floor's centre through edges
    // below the cut; clipped there it is the cavity's surface.
    let (v, t, _, warps) = read_obj(&mug, 100.0);
    let c = cut * 100.0;
    let floor = (0..v.len())
        .filter(|&i| v[i].x.abs() < 1e-9 && v[i].z.abs() < 1e-9 && v[i].y < c)
        .max_by(|&a, &b| v[a].y.total_cmp(&v[b].y))
        .unwrap();
    let mut by_edge: std::collections::HashMap<(usize, usize), Vec<usize>> = Default::default();
    for (k, tri) in t.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let mut inner = vec![false; t.len()];
    let mut stack: Vec<usize> = (0..t.len()).filter(|&k| t[k].contains(&floor)).collect();
    for &k in &stack {
        inner[k] = true;
    }
    while let Some(k) = stack.pop() {
        for e in 0..3 {
            let (a, b) = (t[k][e], t[k][(e + 1) % 3]);
            if v[a].y >= c && v[b].y >= c {
                continue;
            }
            for &u in &by_edge[&(a.min(b), a.max(b))] {
                if !inner[u] && t[u].iter().any(|&i| v[i].y < c) {
                    inner[u] = true;
                    stack.push(u);
                }
            }
        }
    }
    // The inner wall cut at the mouth: the cavity's surface but for the mouth.
    let tris: Vec<[DVec3; 3]> = (0..t.len())
        .filter(|&k| inner[k])
        .flat_map(|k| {
            let poly = clip(t[k].map(|i| v[i]), DVec3::Y, c);
            (1..poly.len().saturating_sub(1)).map(move |j| [poly[0], poly[j], poly[j + 1]]).collect::<Vec<_>>()
        })
        .collect();
    let sign = volume_below(&tris, DVec3::Y, c).signum();
    let want = sign * volume_below(&tris, DVec3::Y, c);
    // The inner wall's quads are not quite planar (the file's six decimals): how they are cut
    // into triangles moves the volume by at most their corners' tetrahedra.
    let warp: f64 = (0..t.len()).filter(|&k| inner[k]).map(|k| warps[k]).sum();
    assert!(warp < 1e-6 * want, "the quads' warp {warp} cc is the file's rounding");
    let tolerance = 1e-9 * want + warp;
    let (got, volume) = decant_v(&path);
    assert!((volume - want).abs() <= tolerance, "cavity {volume} cc against the inner wall's {want} cc (warp {warp})");
    // v(H) at several tilts, below the overflow point F (the lowest rim point along n).
    let rim: Vec<DVec3> = tris.iter().flatten().copied().filter(|p| (p.y - c).abs() < 1e-9).collect();
    for (theta, phi) in [(0.0, 0.0), (10.0, 0.0), (18.0, 30.0), (25.0, 40.0), (30.0, -50.0), (34.0, 10.0)] {
        let n = up(theta, phi);
        let f = rim.iter().map(|p| n.dot(*p)).fold(f64::INFINITY, f64::min);
        let bottom = tris.iter().flatten().map(|p| n.dot(*p)).fold(f64::INFINITY, f64::min);
        assert!(f > bottom + 1.0, "θ {theta}: the mug still holds something ({bottom} to {f})");
        for s in [0.1, 0.4, 0.75, 1.0] {
            let h = bottom + s * (f - bottom);
            let (a, b) = (got(n, h), sign * volume_below(&tris, n, h));
            assert!((a - b).abs() <= tolerance, "θ {theta} φ {phi} H {h}: {a} against {b}");
        }
    }
    let i = info(&path);
    let roles: Vec<&str> = i["pieces"].as_array().unwrap().iter().map(|p| p["role"].as_str().unwrap()).collect();
    assert!(roles.contains(&"cavity") && roles.contains(&"outer wall") && roles.contains(&"outside"), "{roles:?}");
    let wall = &i["wall_thickness"];
    assert!(
        wall["least"].as_f64().unwrap() > 0.0 && wall["largest"].as_f64().unwrap() > wall["least"].as_f64().unwrap(),
        "{wall}"
    );
    assert!(i["outer_volume"].as_f64().unwrap() > volume * 1.1, "{i}");
    assert!((i["volume"].as_f64().unwrap() - want).abs() <= tolerance);
    // The handle: the piece of triangles sharing vertices that reaches farthest from the axis,
    // closed by a fan over each of its open loops; what it encloses by the divergence theorem.
    let mut piece = vec![usize::MAX; t.len()];
    let mut n_pieces = 0;
    for s in 0..t.len() {
        if piece[s] != usize::MAX {
            continue;
        }
        let mut stack = vec![s];
        piece[s] = n_pieces;
        while let Some(k) = stack.pop() {
            for e in 0..3 {
                let (a, b) = (t[k][e], t[k][(e + 1) % 3]);
                for &u in &by_edge[&(a.min(b), a.max(b))] {
                    if piece[u] == usize::MAX {
                        piece[u] = n_pieces;
                        stack.push(u);
                    }
                }
            }
        }
        n_pieces += 1;
    }
    let reach = |k: usize| t[k].iter().map(|&i| v[i].x.hypot(v[i].z)).fold(0.0, f64::max);
    let far = (0..t.len()).max_by(|&a, &b| reach(a).total_cmp(&reach(b))).unwrap();
    let handle: Vec<usize> = (0..t.len()).filter(|&k| piece[k] == piece[far]).collect();
    assert!(handle.iter().all(|&k| t[k].iter().all(|&i| v[i].y < c)), "the handle is below the cut");
    let mut six = 0.0;
    let mut open: std::collections::HashMap<(usize, usize), i32> = Default::default();
    for &k in &handle {
        let [a, b, cc] = t[k].map(|i| v[i]);
        six += a.dot(b.cross(cc));
        for e in 0..3 {
            let (a, b) = (t[k][e], t[k][(e + 1) % 3]);
            *open.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
        }
    }
    // Each open edge, run backwards against its triangle, closes the surface with a fan about
    // the mean of its loop; the loops are told apart by flood over open edges.
    let open: Vec<(usize, usize)> =
        open.into_iter().filter(|(_, n)| *n != 0).map(|((a, b), n)| if n > 0 { (b, a) } else { (a, b) }).collect();
    let mut loop_of: std::collections::HashMap<usize, usize> = Default::default();
    let mut loops = 0;
    for &(a, _) in &open {
        if loop_of.contains_key(&a) {
            continue;
        }
        let mut stack = vec![a];
        loop_of.insert(a, loops);
        while let Some(p) = stack.pop() {
            for &(x, y) in &open {
                for (q, r) in [(x, y), (y, x)] {
                    if q == p && !loop_of.contains_key(&r) {
                        loop_of.insert(r, loops);
                        stack.push(r);
                    }
                }
            }
        }
        loops += 1;
    }
    for l in 0..loops {
        let ring: Vec<usize> = loop_of.iter().filter(|(_, k)| **k == l).map(|(i, _)| *i).collect();
        let m = ring.iter().map(|&i| v[i]).sum::<DVec3>() / ring.len() as f64;
        for &(a, b) in open.iter().filter(|(a, _)| loop_of[a] == l) {
            six += v[a].dot(v[b].cross(m));
        }
    }
    let encloses = (six / 6.0).abs();
    let got = i["handles"][0]["encloses"].as_f64().unwrap();
    assert!((got - encloses).abs() <= 1e-9 * encloses, "the handle encloses {got} cc against {encloses} cc");
    // It counts for v⁺ through its convex parts, which approximate it: within 5% of it here.
    let outer_tris: Vec<[DVec3; 3]> = (0..t.len())
        .filter(|&k| !inner[k] && piece[k] != piece[far])
        .flat_map(|k| {
            let poly = clip(t[k].map(|i| v[i]), DVec3::Y, c);
            (1..poly.len().saturating_sub(1)).map(move |j| [poly[0], poly[j], poly[j + 1]]).collect::<Vec<_>>()
        })
        .collect();
    let pts: Vec<parry3d_f64::math::Vector> =
        outer_tris.iter().flatten().map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z)).collect();
    let (hv, hi) = parry3d_f64::transformation::try_convex_hull(&pts).unwrap();
    let wall_hull: f64 = hi
        .iter()
        .map(|f| {
            let [a, b, cc] = f.map(|k| DVec3::new(hv[k as usize].x, hv[k as usize].y, hv[k as usize].z));
            a.dot(b.cross(cc)) / 6.0
        })
        .sum::<f64>()
        .abs();
    let added = i["outer_volume"].as_f64().unwrap() - wall_hull;
    assert!((added - encloses).abs() <= 0.05 * encloses, "the handle adds {added} cc to v⁺; it encloses {encloses} cc");
    eprintln!("mug: cavity {volume:.9} cc, inner wall {want:.9} cc (the quads' warp {warp:.3e} cc), wall {wall}");
    eprintln!(
        "mug: the handle encloses {encloses:.9} cc and adds {added:.6} cc to v⁺ (the outer wall's hull {wall_hull:.6} cc)"
    );
}

/// The convex polytope `{x : nᵢ·x ≤ dᵢ}` (bounded): its volume, from its vertices (every three
/// planes' meeting point inside all) and faces (pyramids from an inner point).
fn polytope_volume(planes: &[(DVec3, f64)]) -> f64 {
    let mut pts: Vec<DVec3> = Vec::new();
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            for k in j + 1..planes.len() {
                let (a, b, c) = (planes[i], planes[j], planes[k]);
                let det = a.0.dot(b.0.cross(c.0));
                if det.abs() < 1e-12 {
                    continue;
                }
                let x = (b.0.cross(c.0) * a.1 + c.0.cross(a.0) * b.1 + a.0.cross(b.0) * c.1) / det;
                if planes.iter().all(|p| p.0.dot(x) <= p.1 + 1e-9) {
                    pts.push(x);
                }
            }
        }
    }
    let inner = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let mut volume = 0.0;
    for p in planes {
        let mut face: Vec<DVec3> = pts.iter().copied().filter(|x| (p.0.dot(*x) - p.1).abs() < 1e-9).collect();
        if face.len() < 3 {
            continue;
        }
        let m = face.iter().copied().sum::<DVec3>() / face.len() as f64;
        let u = (face[0] - m).normalize();
        let w = p.0.cross(u);
        face.sort_by(|a, b| (*a - m).dot(w).atan2((*a - m).dot(u)).total_cmp(&(*b - m).dot(w).atan2((*b - m).dot(u))));
        face.dedup_by(|a, b| (*a - *b).length() < 1e-9);
        let mut area = DVec3::ZERO;
        for k in 0..face.len() {
            area += (face[k] - m).cross(face[(k + 1) % face.len()] - m) / 2.0;
        }
        volume += area.length() * (p.1 - p.0.dot(inner)) / 3.0;
    }
    volume
}

/// What the cavity must satisfy at one wall: beyond both of its inner face's triangles' planes
/// (the wall is concave at their crease), or beyond either (convex there).
enum Beyond {
    Both((DVec3, f64), (DVec3, f64)),
    Either((DVec3, f64), (DVec3, f64)),
}

/// The volume of `fixed` ∩ each wall's condition, by inclusion–exclusion over the "either" ones.
fn beyond_volume(fixed: &[(DVec3, f64)], walls: &[Beyond]) -> f64 {
    let Some((first, rest)) = walls.split_first() else { return polytope_volume(fixed) };
    let with = |extra: &[(DVec3, f64)]| {
        let mut p = fixed.to_vec();
        p.extend_from_slice(extra);
        beyond_volume(&p, rest)
    };
    match first {
        Beyond::Both(a, b) => with(&[*a, *b]),
        Beyond::Either(a, b) => with(&[*a]) + with(&[*b]) - with(&[*a, *b]),
    }
}

#[test]
fn the_real_tray_of_five_boxes_holds_the_space_they_enclose() {
    let Some(tray) = shared_mesh("tray_textured.obj") else { return };
    let cut = 0.25;
    let path = shared_vessel("real_tray", &tray, cut);
    // Independently: the cavity lies above the floor's top, below the cut, and beyond each
    // wall's face toward the tray's axis (two triangles, not quite coplanar: the walls are a
    // little twisted).
    let (v, t, o, _) = read_obj(&tray, 100.0);
    let mut fixed: Vec<(DVec3, f64)> = vec![(DVec3::Y, cut * 100.0)];
    let mut walls = Vec::new();
    let mut names: Vec<&String> = o.iter().collect();
    names.sort();
    names.dedup();
    for name in names {
        let tris: Vec<[DVec3; 3]> = (0..t.len()).filter(|&k| &o[k] == name).map(|k| t[k].map(|i| v[i])).collect();
        let centre = tris.iter().flatten().copied().sum::<DVec3>() / (3 * tris.len()) as f64;
        let toward = if name.starts_with("base") { DVec3::Y } else { -DVec3::new(centre.x, 0.0, centre.z).normalize() };
        let mut faces: Vec<([DVec3; 3], DVec3, f64)> = tris
            .iter()
            .map(|tri| {
                let [a, b, c] = *tri;
                let mut n = (b - a).cross(c - a).normalize();
                if n.dot(a - centre) < 0.0 {
                    n = -n;
                }
                (*tri, n, n.dot(a))
            })
            .collect();
        faces.sort_by(|x, y| y.1.dot(toward).total_cmp(&x.1.dot(toward)));
        let (t1, n1, d1) = faces[0];
        let (t2, n2, d2) = faces[1];
        let beyond1 = (-n1, -d1);
        let beyond2 = (-n2, -d2);
        if name.starts_with("base") {
            assert!((n1 - n2).length() < 1e-12, "the floor's top is flat");
            fixed.push(beyond1);
            continue;
        }
        // The corner of the second triangle off the first: inside the first's plane means the
        // wall is convex at the crease (the cavity beyond either plane).
        let q = *t2.iter().max_by(|a, b| (n1.dot(**a) - d1).abs().total_cmp(&(n1.dot(**b) - d1).abs())).unwrap();
        assert!(
            t1.iter().filter(|p| t2.contains(p)).count() == 2,
            "{name}: the inner face's two triangles share an edge"
        );
        walls.push(if n1.dot(q) - d1 < 0.0 {
            Beyond::Either(beyond1, beyond2)
        } else {
            Beyond::Both(beyond1, beyond2)
        });
    }
    assert_eq!(walls.len(), 4);
    let want = beyond_volume(&fixed, &walls);
    let loaded = decant::vessel::file::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let enclosed = loaded.mesh.as_ref().unwrap().cavity.mesh_volume;
    assert!((enclosed - want).abs() <= 1e-9 * want, "enclosed {enclosed} cc against {want} cc");
    // Its convex parts share the mouth, so decant holds it as its hull, and says by how much.
    let v = loaded.vessel;
    let error = v.cavity.volume - enclosed;
    assert!(error >= 0.0 && error < 2e-4 * want, "hull error {error} cc");
    assert!(loaded.warnings.iter().any(|w| w.contains(&format!("{error:.6} cc more"))), "{:?}", loaded.warnings);
    let corners = polytope_corners(
        &fixed
            .iter()
            .copied()
            .chain(walls.iter().map(|w| match w {
                Beyond::Both(a, _) | Beyond::Either(a, _) => *a,
            }))
            .collect::<Vec<_>>(),
    );
    for (theta, phi) in [(0.0, 0.0), (5.0, 30.0), (12.0, -70.0), (20.0, 135.0)] {
        let n = up(theta, phi);
        let top = corners
            .iter()
            .filter(|p| (p.y - cut * 100.0).abs() < 1e-9)
            .map(|p| n.dot(*p))
            .fold(f64::INFINITY, f64::min);
        let bottom = corners.iter().map(|p| n.dot(*p)).fold(f64::INFINITY, f64::min);
        for s in [0.2, 0.6, 0.95] {
            let h = bottom + s * (top - bottom);
            let mut p = fixed.clone();
            p.push((n, h));
            let (a, b) = (v.at_up(n).volume(h - n.dot(v.center)), beyond_volume(&p, &walls));
            assert!(
                a >= b - 1e-9 * want && a - b <= error + 1e-9 * want,
                "θ {theta} φ {phi} H {h}: {a} against {b} (hull error {error})"
            );
        }
    }
    let i = info(&path);
    let solids = i["pieces"].as_array().unwrap().iter().filter(|p| p["role"] == "solid").count();
    assert_eq!(solids, 5, "{}", i["pieces"]);
    eprintln!("tray: enclosed {enclosed:.9} cc, independently {want:.9} cc; held as its hull, {error:.6} cc more");
}

/// The corners of a bounded convex polytope given by planes.
fn polytope_corners(planes: &[(DVec3, f64)]) -> Vec<DVec3> {
    let mut pts = Vec::new();
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            for k in j + 1..planes.len() {
                let (a, b, c) = (planes[i], planes[j], planes[k]);
                let det = a.0.dot(b.0.cross(c.0));
                if det.abs() < 1e-12 {
                    continue;
                }
                let x = (b.0.cross(c.0) * a.1 + c.0.cross(a.0) * b.1 + a.0.cross(b.0) * c.1) / det;
                if planes.iter().all(|p| p.0.dot(x) <= p.1 + 1e-9) {
                    pts.push(x);
                }
            }
        }
    }
    pts
}

// ---- Generated meshes: each defect and what it must give ----

/// An OBJ of `vertices` and 1-based polygon `faces`, with an optional object name per face run.
fn obj(vertices: &[[f64; 3]], faces: &[Vec<usize>]) -> String {
    let mut s = String::new();
    for v in vertices {
        s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for f in faces {
        s += "f";
        for i in f {
            s += &format!(" {i}");
        }
        s += "\n";
    }
    s
}

/// The open box cup's five outward quads as corner positions (bottom and four walls, no top).
fn cup_quads(a: f64) -> Vec<[[f64; 3]; 4]> {
    let p = |x: f64, y: f64, z: f64| [x * a, y * a, z * a];
    vec![
        [p(0., 0., 0.), p(1., 0., 0.), p(1., 0., 1.), p(0., 0., 1.)], // bottom, normal −y
        [p(0., 0., 0.), p(0., 1., 0.), p(1., 1., 0.), p(1., 0., 0.)], // z = 0, normal −z
        [p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.)], // z = a, normal +z
        [p(0., 0., 0.), p(0., 0., 1.), p(0., 1., 1.), p(0., 1., 0.)], // x = 0, normal −x
        [p(1., 0., 0.), p(1., 1., 0.), p(1., 1., 1.), p(1., 0., 1.)], // x = a, normal +x
    ]
}

/// Quads as an OBJ with shared (welded) vertices, or each with its own four (a seam everywhere).
fn quads_obj(quads: &[[[f64; 3]; 4]], shared: bool) -> String {
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut faces = Vec::new();
    for q in quads {
        let mut f = Vec::new();
        for c in q {
            let at = if shared { verts.iter().position(|v| v == c) } else { None };
            let i = match at {
                Some(i) => i,
                None => {
                    verts.push(*c);
                    verts.len() - 1
                }
            };
            f.push(i + 1);
        }
        faces.push(f);
    }
    obj(&verts, &faces)
}

fn load_volume(path: &Path) -> f64 {
    decant_v(path).1
}

#[test]
fn duplicated_seams_are_welded_and_the_cup_holds_its_box() {
    let path = scratch("seams.obj", &quads_obj(&cup_quads(4.0), false));
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    assert_eq!(i["mouth"].as_array().unwrap().len(), 4);
    assert!(repairs(&i).iter().any(|(k, n)| k == "weld" && *n == 12), "{:?}", repairs(&i));
}

/// A mesh in metres read as centimetres (a 4 cm cup, 0.04 cm across) loads with a warning that
/// names the units to give; given them, it holds its 64 cc and says nothing of its scale. A mesh
/// that fails to load so says it in its fix (the real mug, when it is here).
#[test]
fn a_mesh_in_metres_read_as_centimetres_is_told_to_give_its_units() {
    let says_units =
        |v: &Value| v["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains(r#""units": "m""#));
    let path = scratch("metres_cup.obj", &quads_obj(&cup_quads(0.04), true));
    let bare = info(&path);
    assert!(says_units(&bare), "{bare}");
    let vessel = scratch("metres_cup.json", &format!(r#"{{"mesh": "{}", "units": "m"}}"#, path.display()));
    let given = info(&vessel);
    assert!((given["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{given}");
    assert!(!says_units(&given), "{given}");
    let Some(mug) = shared_mesh("mug.obj") else { return };
    let run = decant(&["vessel", "info", mug.to_str().unwrap()], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains(r#"give "units": "m" (and, z up, "up": "z")"#), "{}", run.stderr);
}

#[test]
fn flipped_faces_are_turned_to_match_their_neighbours() {
    let mut q = cup_quads(4.0);
    q[1].reverse();
    q[4].reverse();
    let path = scratch("flipped.obj", &quads_obj(&q, true));
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    // Two quads, fanned into two triangles each.
    assert!(repairs(&i).contains(&("orient".to_string(), 4)), "{:?}", repairs(&i));
    // All faces flipped (an inside-out export): the same cup.
    let mut q = cup_quads(4.0);
    for f in &mut q {
        f.reverse();
    }
    let path = scratch("inside_out.obj", &quads_obj(&q, true));
    assert!((load_volume(&path) - 64.0).abs() < 1e-9);
}

#[test]
fn rim_points_on_straight_runs_are_left_out_of_the_mouth() {
    // Each wall a pentagon with a point midway along its top edge (a carton's rim as exported):
    // the rim has eight points, four of them no corner of the mouth.
    let quads = cup_quads(4.0);
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let index = |c: [f64; 3], verts: &mut Vec<[f64; 3]>| match verts.iter().position(|v| *v == c) {
        Some(i) => i + 1,
        None => {
            verts.push(c);
            verts.len()
        }
    };
    let mut faces = Vec::new();
    for (k, q) in quads.iter().enumerate() {
        let mut f = Vec::new();
        for j in 0..4 {
            let (a, b) = (q[j], q[(j + 1) % 4]);
            f.push(index(a, &mut verts));
            if k > 0 && a[1] == 4.0 && b[1] == 4.0 {
                f.push(index([(a[0] + b[0]) / 2.0, 4.0, (a[2] + b[2]) / 2.0], &mut verts));
            }
        }
        faces.push(f);
    }
    let path = scratch("carton.obj", &obj(&verts, &faces));
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    assert_eq!(i["mouth"].as_array().unwrap().len(), 4, "{}", i["mouth"]);
    assert!(repairs(&i).contains(&("rim".to_string(), 4)), "{:?}", repairs(&i));
}

/// The cup's z = 0 wall (outward −z) as triangles around a hole, in (x, y) on z = 0, with the
/// other four quads: an OBJ.
fn cup_with_wall(wall: &[[[f64; 2]; 3]]) -> String {
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut faces = Vec::new();
    let index = |c: [f64; 3], verts: &mut Vec<[f64; 3]>| match verts.iter().position(|v| *v == c) {
        Some(i) => i + 1,
        None => {
            verts.push(c);
            verts.len()
        }
    };
    for (k, q) in cup_quads(4.0).iter().enumerate() {
        if k != 1 {
            faces.push(q.iter().map(|c| index(*c, &mut verts)).collect());
        }
    }
    for t in wall {
        faces.push(t.iter().map(|p| index([p[0], p[1], 0.0], &mut verts)).collect());
    }
    obj(&verts, &faces)
}

/// The z = 0 wall as a grid around the square hole [lo, hi]² (cells ordered to face −z).
fn wall_with_square_hole(lo: f64, hi: f64) -> Vec<[[f64; 2]; 3]> {
    let g = [0.0, lo, hi, 4.0];
    let mut t = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            if i == 1 && j == 1 {
                continue;
            }
            let (x0, x1, y0, y1) = (g[i], g[i + 1], g[j], g[j + 1]);
            t.push([[x0, y0], [x0, y1], [x1, y1]]);
            t.push([[x0, y0], [x1, y1], [x1, y0]]);
        }
    }
    t
}

#[test]
fn a_small_hole_in_a_wall_is_closed_and_a_large_one_is_refused_naming_where_it_is() {
    let path = scratch("small_hole.obj", &cup_with_wall(&wall_with_square_hole(1.8, 2.2)));
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    assert!(repairs(&i).contains(&("hole".to_string(), 1)), "{:?}", repairs(&i));
    // 9 of the mouth's 16 cm²: too large to close.
    let path = scratch("large_hole.obj", &cup_with_wall(&wall_with_square_hole(0.5, 3.5)));
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stdout.is_empty());
    // With no cut, the mouth taken (the largest open loop: the rim, 16 cm² about its middle) is
    // named, and the fix says how to cut one.
    let mouth = "the mesh's largest open loop, 6 edges near (2, 4, 2) cm (16 cm²)";
    for needle in ["holes", "56.250%", "(2, 2, 0) cm", mouth, "fix:", r#""mouth": {"cut": H}"#, "from 0 to 4 cm"] {
        assert!(run.stderr.contains(needle), "`{needle}` missing: {}", run.stderr);
    }
    // With the share raised, the hole is closed (a flat patch: the box's volume).
    let json = format!(r#"{{"mesh": "{}", "holes": 0.6}}"#, path.display());
    let raised = scratch("large_hole.json", &json);
    assert!((load_volume(&raised) - 64.0).abs() < 1e-9);
}

#[test]
fn a_hole_that_touches_the_rim_is_split_off_the_mouth_and_closed() {
    // A triangular notch hole whose top corner T is on the rim: the open boundary meets itself
    // at T (a figure eight).
    let (a, b, c, d) = ([0.0, 0.0], [0.0, 4.0], [4.0, 4.0], [4.0, 0.0]);
    let (t, l, r) = ([2.0, 4.0], [1.9, 3.6], [2.2, 3.6]);
    let wall = [[a, b, t], [a, t, l], [a, l, r], [a, r, d], [d, r, c], [r, t, c]];
    let path = scratch("notch.obj", &cup_with_wall(&wall));
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    let r = repairs(&i);
    assert!(r.contains(&("figure_eight".to_string(), 1)) && r.contains(&("hole".to_string(), 1)), "{r:?}");
    assert_eq!(i["mouth"].as_array().unwrap().len(), 4, "{}", i["mouth"]);
}

/// A closed box [x0,x1]×[y0,y1]×[z0,z1] as six outward quads (corner positions).
fn box_quads(lo: [f64; 3], hi: [f64; 3]) -> Vec<[[f64; 3]; 4]> {
    let c = |i: usize| [[lo[0], hi[0]][i & 1], [lo[1], hi[1]][(i >> 1) & 1], [lo[2], hi[2]][(i >> 2) & 1]];
    // Index x + 2y + 4z; each face counter-clockwise seen from outside.
    [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
        .iter()
        .map(|f| f.map(c))
        .collect()
}

/// Objects of quads as one OBJ (`o name` before each; vertices shared within an object only).
fn objects_obj(objects: &[(&str, Vec<[[f64; 3]; 4]>)]) -> String {
    let mut s = String::new();
    let mut base = 0;
    for (name, quads) in objects {
        s += &format!("o {name}\n");
        let mut verts: Vec<[f64; 3]> = Vec::new();
        let mut faces = Vec::new();
        for q in quads {
            let mut f = Vec::new();
            for c in q {
                let i = verts.iter().position(|v| v == c).unwrap_or_else(|| {
                    verts.push(*c);
                    verts.len() - 1
                });
                f.push(base + i + 1);
            }
            faces.push(f);
        }
        for v in &verts {
            s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
        }
        for f in faces {
            s += &format!("f {}\n", f.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" "));
        }
        base += verts.len();
    }
    s
}

#[test]
fn a_closed_solid_is_opened_by_a_cut_in_its_own_units_and_axes() {
    // A 40 mm cube, z up, cut at 30 mm: 4 × 4 × 3 cm; the mouth faces decant's +y.
    let path = scratch("cube_mm.obj", &objects_obj(&[("cube", box_quads([0.0; 3], [40.0; 3]))]));
    let json = format!(r#"{{"mesh": "{}", "units": "mm", "up": "z", "mouth": {{"cut": 30}}}}"#, path.display());
    let form = scratch("cube_mm.json", &json);
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 48.0).abs() < 1e-9, "{i}");
    let n = i["mouth_normal"].as_array().unwrap();
    assert!((n[1].as_f64().unwrap() - 1.0).abs() < 1e-12, "{n:?}");
    assert!((i["mouth_area"].as_f64().unwrap() - 16.0).abs() < 1e-9, "{i}");
    // Without a cut, a closed solid has no mouth: the error gives the heights a cut can take.
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 2);
    assert!(
        run.stderr.contains("closed") && run.stderr.contains("mouth") && run.stderr.contains("\"cut\""),
        "{}",
        run.stderr
    );
    // A cut above or below the mesh, in the file's units.
    for (cut, word) in [(45.0, "above"), (-1.0, "below")] {
        let json = format!(r#"{{"mesh": "{}", "units": "mm", "up": "z", "mouth": {{"cut": {cut}}}}}"#, path.display());
        let bad = scratch("cube_mm_bad.json", &json);
        let run = decant(&["vessel", "info", bad.to_str().unwrap()], "");
        assert_eq!(run.code, 2, "{}", run.stderr);
        for needle in ["mouth.cut", word, "from 0 to 40 mm", "fix:", bad.to_str().unwrap()] {
            assert!(run.stderr.contains(needle), "`{needle}` missing: {}", run.stderr);
        }
    }
}

/// A walled box as one closed solid: outer [0,6]×[0,5]×[0,6], an inner pocket [1,5]×[1,5]×[1,5]
/// open at the top, and the rim between them at y = 5.
fn walled_box() -> Vec<[[f64; 3]; 4]> {
    let outer: Vec<[[f64; 3]; 4]> =
        box_quads([0.0; 3], [6.0, 5.0, 6.0]).into_iter().filter(|q| !q.iter().all(|c| c[1] == 5.0)).collect();
    let mut inner: Vec<[[f64; 3]; 4]> =
        box_quads([1.0; 3], [5.0, 5.0, 5.0]).into_iter().filter(|q| !q.iter().all(|c| c[1] == 5.0)).collect();
    for q in &mut inner {
        q.reverse(); // the pocket's walls face into it (out of the solid)
    }
    let y = 5.0;
    let rim = vec![
        [[0.0, y, 0.0], [0.0, y, 6.0], [1.0, y, 5.0], [1.0, y, 1.0]],
        [[0.0, y, 6.0], [6.0, y, 6.0], [5.0, y, 5.0], [1.0, y, 5.0]],
        [[6.0, y, 6.0], [6.0, y, 0.0], [5.0, y, 1.0], [5.0, y, 5.0]],
        [[6.0, y, 0.0], [0.0, y, 0.0], [1.0, y, 1.0], [5.0, y, 1.0]],
    ];
    outer.into_iter().chain(inner).chain(rim).collect()
}

#[test]
fn a_walled_box_holds_its_inner_wall_and_displaces_its_outer_one() {
    // Outer [0,6]×[0,5]×[0,6], inner pocket [1,5]×[1,5]×[1,5] open at the top, the rim between
    // them at y = 5; cut at 4.5: the cavity is 4 × 3.5 × 4, the outer solid 6 × 4.5 × 6.
    let quads = walled_box();
    let path = scratch("walled.obj", &quads_obj(&quads, true));
    let json = format!(r#"{{"mesh": "{}", "mouth": {{"cut": 4.5}}}}"#, path.display());
    let form = scratch("walled.json", &json);
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 56.0).abs() < 1e-9, "{i}");
    assert!((i["outer_volume"].as_f64().unwrap() - 162.0).abs() < 1e-9, "{i}");
    assert!((i["wall_thickness"]["least"].as_f64().unwrap() - 1.0).abs() < 1e-9, "{i}");
    let roles: Vec<&str> = i["pieces"].as_array().unwrap().iter().map(|p| p["role"].as_str().unwrap()).collect();
    assert!(roles.contains(&"cavity") && roles.contains(&"outer wall"), "{roles:?}");
    // Dipped, it displaces its outer solid: v⁺ below 2 cm upright is 6 × 2 × 6.
    let v = decant::vessel::file::load(&form).unwrap().vessel;
    let got = v.at_up(DVec3::Y).outer_volume(2.0 - v.center.y);
    assert!((got - 72.0).abs() < 1e-9, "v⁺ {got}");
}

#[test]
fn a_handle_bounds_no_cavity_and_counts_for_what_the_vessel_displaces() {
    // The walled box with a handle: a box [6,8]×[1,3]×[2,4], open where it meets the outer wall
    // at x = 6, its own piece. The cavity is the pocket's 56 cc; v⁺ is the outer solid's 162 cc
    // and the handle's 8 (convex, so its decomposition is the box itself).
    let handle: Vec<[[f64; 3]; 4]> =
        box_quads([6.0, 1.0, 2.0], [8.0, 3.0, 4.0]).into_iter().filter(|q| !q.iter().all(|c| c[0] == 6.0)).collect();
    let path = scratch("handled.obj", &objects_obj(&[("mug", walled_box()), ("handle", handle)]));
    let form = scratch("handled.json", &format!(r#"{{"mesh": "{}", "mouth": {{"cut": 4.5}}}}"#, path.display()));
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 56.0).abs() < 1e-9, "{i}");
    assert!((i["handles"][0]["encloses"].as_f64().unwrap() - 8.0).abs() < 1e-9, "{i}");
    assert!((i["outer_volume"].as_f64().unwrap() - 170.0).abs() < 1e-9, "{i}");
    let roles: Vec<&str> = i["pieces"].as_array().unwrap().iter().map(|p| p["role"].as_str().unwrap()).collect();
    assert!(roles.contains(&"outside"), "{roles:?}");
    // Dipped to y = 2 upright, it displaces 6 × 2 × 6 of its body and 2 × 1 × 2 of its handle:
    // the outer solids' signed volumes below the plane, each clipped independently.
    let c = decant::vessel::file::load_compound(&form).unwrap().expect("a compound vessel").compound;
    let below: f64 = c
        .outer_solids()
        .iter()
        .map(|(h, negative)| {
            let mut planes: Vec<(DVec3, f64)> = h.planes().iter().map(|p| (p.normal, p.offset)).collect();
            planes.push((DVec3::Y, 2.0));
            let [lo, hi] = h.bounds();
            let v = if hi.y <= 2.0 + 1e-12 {
                h.volume
            } else if lo.y < 2.0 {
                polytope_volume(&planes)
            } else {
                0.0
            };
            if *negative { -v } else { v }
        })
        .sum();
    assert!((below - 76.0).abs() < 1e-9, "v⁺ below y = 2: {below}");
    // Taken as one convex vessel, it says the handle is left out of v⁺.
    let convex = decant::vessel::file::load(&form).unwrap();
    assert!((convex.vessel.outer.volume - 162.0).abs() < 1e-9);
    assert!(convex.warnings.iter().any(|w| w.contains("handle") && w.contains("without it")), "{:?}", convex.warnings);
}

#[test]
fn an_internal_membrane_is_removed_and_the_bottle_holds_body_and_neck() {
    // A closed bottle: body [0,4]³, neck [1,3]×[4,6]×[1,3], and the disc where they meet kept
    // as faces (each edge of it shared by three triangles); cut at 5.5.
    let body: Vec<[[f64; 3]; 4]> =
        box_quads([0.0; 3], [4.0; 3]).into_iter().filter(|q| !q.iter().all(|c| c[1] == 4.0)).collect();
    let neck: Vec<[[f64; 3]; 4]> =
        box_quads([1.0, 4.0, 1.0], [3.0, 6.0, 3.0]).into_iter().filter(|q| !q.iter().all(|c| c[1] == 4.0)).collect();
    let y = 4.0;
    let shoulder = vec![
        [[0.0, y, 0.0], [0.0, y, 4.0], [1.0, y, 3.0], [1.0, y, 1.0]],
        [[0.0, y, 4.0], [4.0, y, 4.0], [3.0, y, 3.0], [1.0, y, 3.0]],
        [[4.0, y, 4.0], [4.0, y, 0.0], [3.0, y, 1.0], [3.0, y, 3.0]],
        [[4.0, y, 0.0], [0.0, y, 0.0], [1.0, y, 1.0], [3.0, y, 1.0]],
    ];
    let membrane = vec![[[1.0, y, 1.0], [1.0, y, 3.0], [3.0, y, 3.0], [3.0, y, 1.0]]];
    let quads: Vec<[[f64; 3]; 4]> = body.into_iter().chain(neck).chain(shoulder).chain(membrane).collect();
    let path = scratch("membrane.obj", &quads_obj(&quads, true));
    let json = format!(r#"{{"mesh": "{}", "mouth": {{"cut": 5.5}}}}"#, path.display());
    let form = scratch("membrane.json", &json);
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 70.0).abs() < 1e-9, "{i}");
    assert!(repairs(&i).contains(&("membrane".to_string(), 2)), "{:?}", repairs(&i));
    // Upright, the neck holds its 2 × 2 section above the shoulder.
    let (v, _) = decant_v(&form);
    assert!((v(DVec3::Y, 5.0) - (64.0 + 4.0)).abs() < 1e-9);
}

#[test]
fn a_multi_object_file_reads_the_object_named_or_all_of_them() {
    let cup: Vec<[[f64; 3]; 4]> = cup_quads(4.0).to_vec();
    let saucer = box_quads([-10.0, 0.0, -10.0], [-6.0, 0.5, -6.0]);
    let path = scratch("two_objects.obj", &objects_obj(&[("saucer", saucer), ("cup", cup)]));
    let json = format!(r#"{{"mesh": "{}", "object": "cup"}}"#, path.display());
    let form = scratch("two_objects.json", &json);
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    assert_eq!(i["pieces"].as_array().unwrap().len(), 1);
    // All objects: the cup is the one with the open loop; the saucer bounds no cavity.
    let all = info(&path);
    assert!((all["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9);
    let roles: Vec<&str> = all["pieces"].as_array().unwrap().iter().map(|p| p["role"].as_str().unwrap()).collect();
    assert_eq!(roles.len(), 2, "{roles:?}");
    assert!(roles.contains(&"outside"));
    // An object that is not there: exit 2, naming the ones that are.
    let json = format!(r#"{{"mesh": "{}", "object": "mug"}}"#, path.display());
    let bad = scratch("no_object.json", &json);
    let run = decant(&["vessel", "info", bad.to_str().unwrap()], "");
    assert_eq!(run.code, 2);
    for needle in ["object", "`mug`", "`cup`", "`saucer`", bad.to_str().unwrap()] {
        assert!(run.stderr.contains(needle), "`{needle}` missing: {}", run.stderr);
    }
}

/// A tray of five boxes: a floor [0,10]×[0,1]×[0,10] and four walls overlapping it and each
/// other at the corners, up to `top`; `gap` lifts the first wall's bottom by that much.
fn tray(top: f64, gap: f64) -> String {
    objects_obj(&[
        ("floor", box_quads([0.0, 0.0, 0.0], [10.0, 1.0, 10.0])),
        ("west", box_quads([-1.0, 0.5 + gap, -1.0], [0.2, top, 11.0])),
        ("east", box_quads([9.8, 0.5, -1.0], [11.0, top, 11.0])),
        ("north", box_quads([-1.0, 0.5, 9.8], [11.0, top, 11.0])),
        ("south", box_quads([-1.0, 0.5, -1.0], [11.0, top, 0.2])),
    ])
}

#[test]
fn five_boxes_enclose_a_cavity_and_a_gap_in_them_is_refused() {
    let path = scratch("tray5.obj", &tray(5.0, 0.0));
    let json = format!(r#"{{"mesh": "{}", "mouth": {{"cut": 4}}}}"#, path.display());
    let form = scratch("tray5.json", &json);
    // Inside the walls [0.2, 9.8]², above the floor (y = 1), below the cut: 9.6² × 3.
    let want = 9.6 * 9.6 * 3.0;
    let (v, volume) = decant_v(&form);
    assert!((volume - want).abs() <= 1e-9 * want, "{volume} against {want}");
    assert!((v(DVec3::Y, 2.5) - 9.6 * 9.6 * 1.5).abs() <= 1e-9 * want);
    // The west wall lifted 1 cm off the floor: the space under it opens the tray to the side.
    let path = scratch("tray5_gap.obj", &tray(5.0, 1.0));
    let json = format!(r#"{{"mesh": "{}", "mouth": {{"cut": 4}}}}"#, path.display());
    let form = scratch("tray5_gap.json", &json);
    let run = decant(&["vessel", "info", form.to_str().unwrap()], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("enclose no cavity") && run.stderr.contains("fix:"), "{}", run.stderr);
}

#[test]
fn the_same_cup_reads_alike_from_obj_stl_and_ply() {
    let quads = cup_quads(4.0);
    let tris: Vec<[[f64; 3]; 3]> = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    // Binary STL through the crate decant reads it with.
    let mesh: Vec<stl_io::Triangle> = tris
        .iter()
        .map(|t| {
            let v = t.map(|p| stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32]));
            stl_io::Triangle { normal: stl_io::Normal::new([0.0, 0.0, 0.0]), vertices: v }
        })
        .collect();
    let stl = crate::common::temp_dir("stl").join("cup.stl");
    let mut f = std::fs::File::create(&stl).unwrap();
    stl_io::write_stl(&mut f, mesh.iter()).unwrap();
    drop(f);
    // ASCII PLY, quads as they are.
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut faces = Vec::new();
    for q in &quads {
        faces.push(
            q.iter()
                .map(|c| {
                    verts.iter().position(|v| v == c).unwrap_or_else(|| {
                        verts.push(*c);
                        verts.len() - 1
                    })
                })
                .collect::<Vec<_>>(),
        );
    }
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        verts.len(),
        faces.len()
    );
    for v in &verts {
        ply += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    for f in &faces {
        ply += &format!("4 {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
    let ply = scratch("cup.ply", &ply);
    for path in [stl, ply] {
        let i = info(&path);
        assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{}: {i}", path.display());
        assert_eq!(i["mouth"].as_array().unwrap().len(), 4, "{}", path.display());
    }
}

#[test]
fn vessel_show_draws_the_mesh_as_read_beside_the_cavity() {
    // The walled box's file as read (before the cut), in the vessel frame: its volume from the
    // recorded triangles is the closed solid's, 6·5·6 less the 4·4·4 pocket.
    let quads = walled_box();
    let path = scratch("walled_show.obj", &quads_obj(&quads, true));
    let form = scratch("walled_show.json", &format!(r#"{{"mesh": "{}", "mouth": {{"cut": 4.5}}}}"#, path.display()));
    let out = crate::common::temp_dir("mesh_show").join("show.rrd");
    let run = decant(&["vessel", "show", form.to_str().unwrap(), "--save", out.to_str().unwrap(), "--step", "30"], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    let log = decant::logging::readback::Logged::from_file(&out).unwrap();
    let source = log.meshes.get("world/vessel/source").expect("the mesh as read is logged");
    let (p, t) = source.values().next().unwrap();
    let v = crate::common::mesh_volume(p, t).abs();
    assert!((v - (180.0 - 64.0)).abs() < 1e-4, "the file's solid: {v} cc");
    assert!(log.documents["meta/about"].contains("The mesh as read"), "about explains it");
}

#[test]
fn a_dented_floor_is_cut_exactly_into_convex_parts_and_fills_as_the_closed_form() {
    // A 2 cm open box whose floor is pushed up into a pyramid of height 1 (a bottle's kick-up):
    // its sections are rings, so no slabs; its own faces' planes cut it exactly.
    let obj = crate::common::DENTED_BOX;
    let path = scratch("kick_up.obj", obj);
    let (v, volume) = decant_v(&path);
    assert!((volume - (8.0 - 4.0 / 3.0)).abs() < 1e-12, "{volume}");
    // Upright: the box's 4H less the dent below H, ∫₀ᴴ 4(1 − y)² dy.
    for h in [0.25f64, 0.5, 0.9, 1.0, 1.5, 2.0] {
        let dent = 4.0 / 3.0 * (1.0 - (1.0 - h.min(1.0)).powi(3));
        let want = 4.0 * h - dent;
        assert!((v(DVec3::Y, h) - want).abs() < 1e-12, "H {h}: {} against {want}", v(DVec3::Y, h));
    }
    let loaded = decant::vessel::file::load_compound(&path).unwrap().expect("compound");
    assert!(loaded.warnings.iter().any(|w| w.contains("cut exactly into")), "{:?}", loaded.warnings);
}

#[test]
fn a_wall_that_passes_through_another_is_refused_naming_where() {
    // The cup's z = 0 wall fanned about a point pushed out to z = 5: it pierces the z = 4 wall.
    let (a, b, c, d, m) = ([0.0, 0.0], [0.0, 4.0], [4.0, 4.0], [4.0, 0.0], [2.0, 2.0]);
    let mut text = cup_with_wall(&[[a, b, m], [b, c, m], [c, d, m], [d, a, m]]);
    text = text.replace("v 2 2 0\n", "v 2 2 5\n");
    let path = scratch("pierced.obj", &text);
    let run = decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stdout.is_empty());
    for needle in ["passes through itself", " cm", "fix:", path.to_str().unwrap()] {
        assert!(run.stderr.contains(needle), "`{needle}` missing: {}", run.stderr);
    }
}

/// A GLB of one node (`translation`, uniform `scale`) holding the triangles, built by hand per
/// the glTF 2.0 binary layout.
fn glb(tris: &[[[f64; 3]; 3]], translation: [f64; 3], scale: f64) -> Vec<u8> {
    let mut verts: Vec<[f32; 3]> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    for t in tris {
        for c in t {
            let c = c.map(|x| x as f32);
            let i = verts.iter().position(|v| *v == c).unwrap_or_else(|| {
                verts.push(c);
                verts.len() - 1
            });
            idx.push(i as u32);
        }
    }
    let mut bin: Vec<u8> = verts.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let positions = bin.len();
    bin.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
    let (lo, hi) = verts.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), v| {
        ([lo[0].min(v[0]), lo[1].min(v[1]), lo[2].min(v[2])], [hi[0].max(v[0]), hi[1].max(v[1]), hi[2].max(v[2])])
    });
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "cup", "mesh": 0, "translation": translation, "scale": [scale, scale, scale]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": positions},
                        {"buffer": 0, "byteOffset": positions, "byteLength": bin.len() - positions}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": verts.len(), "type": "VEC3", "min": lo, "max": hi},
                      {"bufferView": 1, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}]
    })
    .to_string();
    let mut j = json.into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut out = Vec::new();
    out.extend(0x4654_6C67u32.to_le_bytes());
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + j.len() + 8 + bin.len()) as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(j);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(bin);
    out
}

#[test]
fn a_glb_cup_is_read_with_its_node_transform_and_units() {
    // The 4 cm cup in metres (0.04), its node scaled by 2 and moved: an 8 cm cup, 512 cc.
    let tris: Vec<[[f64; 3]; 3]> =
        cup_quads(0.04).iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    let path = crate::common::temp_dir("glb").join("cup.glb");
    std::fs::write(&path, glb(&tris, [1.0, 2.0, 3.0], 2.0)).unwrap();
    let form = scratch("cup_glb.json", &format!(r#"{{"mesh": "{}", "units": "m", "object": "cup"}}"#, path.display()));
    let i = info(&form);
    assert!((i["volume"].as_f64().unwrap() - 512.0).abs() < 1e-3, "{i}");
    // The mouth at the node's y: 2 m + 2 × 0.04 m, in cm.
    let c = i["center"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<_>>();
    let top = c[1] + i["mouth"][0][1].as_f64().unwrap();
    assert!((top - 208.0).abs() < 1e-3, "mouth at y {top}");
}

#[test]
fn a_fin_hanging_off_an_edge_is_removed_and_the_cup_holds_its_box() {
    // A stray triangle glued along the cup's bottom edge (three triangles share that edge).
    let mut quads = quads_obj(&cup_quads(4.0), true);
    let corner = |c: [f64; 3], text: &str| {
        let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("v ")).collect();
        1 + lines.iter().position(|l| *l == format!("v {} {} {}", c[0], c[1], c[2])).unwrap()
    };
    let (a, b) = (corner([0.0, 0.0, 0.0], &quads), corner([4.0, 0.0, 0.0], &quads));
    let n = quads.lines().filter(|l| l.starts_with("v ")).count();
    quads = quads.replacen("f ", &format!("v 2 -0.3 -0.3\nf {a} {b} {}\nf ", n + 1), 1);
    let path = scratch("fin.obj", &quads);
    let i = info(&path);
    assert!((i["volume"].as_f64().unwrap() - 64.0).abs() < 1e-9, "{i}");
    assert!(repairs(&i).contains(&("fin".to_string(), 1)), "{:?}", repairs(&i));
}

#[test]
fn a_recording_of_a_session_with_mesh_vessels_embeds_the_meshes_and_reproduces() {
    // A binary STL cup and a mesh form around an OBJ cup, under faucets; the recording carries
    // both meshes (the STL as bytes), and `decant reproduce` runs it again from them alone.
    let dir = crate::common::temp_dir("mesh_session");
    let quads = cup_quads(4.0);
    let tris: Vec<stl_io::Triangle> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .map(|t| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0; 3]),
            vertices: t.map(|p| stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32])),
        })
        .collect();
    let mut f = std::fs::File::create(dir.join("cup.stl")).unwrap();
    stl_io::write_stl(&mut f, tris.iter()).unwrap();
    drop(f);
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/cup.obj"), quads_obj(&quads, true)).unwrap();
    std::fs::write(dir.join("form.json"), r#"{"name": "obj_cup", "mesh": "meshes/cup.obj", "units": "cm"}"#).unwrap();
    let session = r#"{ "name": "mesh_cups", "frame_rate": 24, "frames": 48,
      "vessels": [
        { "id": "a", "shape": "cup.stl", "pose": { "center": [0, 5, 0] } },
        { "id": "b", "shape": "form.json", "pose": { "center": [20, 5, 0] } } ],
      "faucets": [
        { "id": "ta", "position": [0, 20, 0], "velocity": [0, 0, 0], "rate_cc_per_s": 20 },
        { "id": "tb", "position": [20, 20, 0], "velocity": [0, 0, 0], "rate_cc_per_s": 20 } ] }"#;
    std::fs::write(dir.join("session.json"), session).unwrap();
    let rrd = dir.join("out.rrd");
    let run = decant(&["run", dir.join("session.json").to_str().unwrap(), "--save", rrd.to_str().unwrap()], "");
    assert_eq!(run.code, 0, "{}", run.stderr);
    let log = decant::logging::readback::Logged::from_file(&rrd).unwrap();
    let bundle: Value = serde_json::from_str(&log.documents["meta/bundle"]).unwrap();
    assert!(bundle["binary"].as_object().unwrap().keys().any(|k| k.ends_with("cup.stl")), "{}", bundle["binary"]);
    assert!(bundle["files"].as_object().unwrap().keys().any(|k| k.ends_with("meshes/cup.obj")));
    // Both cups caught liquid.
    for id in ["a", "b"] {
        let v = log.scalars[&format!("plots/vessels/{id}/volume")].values().last().copied().unwrap();
        assert!(v > 10.0, "{id} holds {v} cc");
    }
    let again = decant(&["reproduce", rrd.to_str().unwrap(), "--json"], "");
    assert_eq!(again.code, 0, "{}{}", again.stdout, again.stderr);
    let v: Value = serde_json::from_str(&again.stdout).unwrap();
    assert_eq!(v["identical"], true, "{v}");
}

/// Area of the convex hull of points in a plane (x, z), by the monotone chain.
fn hull_area_2d(mut p: Vec<[f64; 2]>) -> f64 {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut chain: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = chain.len();
        let pts: Vec<[f64; 2]> = if pass == 0 { p.clone() } else { p.iter().rev().copied().collect() };
        for q in pts {
            while chain.len() >= start + 2 && cross(chain[chain.len() - 2], chain[chain.len() - 1], q) <= 0.0 {
                chain.pop();
            }
            chain.push(q);
        }
        chain.pop();
    }
    (0..chain.len()).map(|k| cross([0.0, 0.0], chain[k], chain[(k + 1) % chain.len()])).sum::<f64>() / 2.0
}

/// A vase of `n`-gon rings (radii `radii`, 1.5 cm apart, each turned `twist` degrees from the one
/// below, so the quads between them are warped), a flat bottom, open at the top: its rings'
/// corners and its faces (the sides as quads, or each quad as two triangles).
fn twisted_vase(radii: &[f64], n: usize, twist: f64, triangles: bool) -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
    let mut verts = Vec::new();
    for (k, r) in radii.iter().enumerate() {
        for j in 0..n {
            let a = (j as f64 / n as f64 * 360.0 + twist * k as f64).to_radians();
            verts.push([r * a.cos(), 1.5 * k as f64, r * a.sin()]);
        }
    }
    let at = |k: usize, j: usize| k * n + j % n + 1;
    let mut faces: Vec<Vec<usize>> = vec![(0..n).rev().map(|j| at(0, j)).collect()]; // the bottom, outward −y
    for k in 0..radii.len() - 1 {
        for j in 0..n {
            let q = [at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1)];
            if triangles {
                faces.push(vec![q[0], q[1], q[2]]);
                faces.push(vec![q[0], q[2], q[3]]);
            } else {
                faces.push(q.to_vec());
            }
        }
    }
    (verts, faces)
}

/// The same twisted vase (narrower at its waist, so it is cut into slabs) reads alike whether the
/// file keeps its warped quads or, as an STL exporter does, cuts each into two triangles: the
/// triangles that pair into a quad count its warp as the quads do (the slabs, each the hull of two
/// rings, hold more than the triangles where a quad was cut along its inward diagonal), so both
/// are the same four exact convex slabs, each the prismatoid h/6 (A₀ + 4A_mid + A₁) of its two
/// rings, its middle section their Minkowski mean. Given as triangles it used to be refused
/// slabs and fall back to something else (the real mug so became its hull, 5% larger).
#[test]
fn a_vase_of_warped_quads_cut_into_triangles_reads_as_the_quads_do() {
    let (radii, n, twist) = ([3.0, 2.4, 2.1, 2.6, 3.1], 12, 6.0);
    let corners = twisted_vase(&radii, n, twist, false).0;
    let ring = |k: usize| -> Vec<[f64; 2]> { corners[k * n..(k + 1) * n].iter().map(|c| [c[0], c[2]]).collect() };
    let expected: f64 = (0..radii.len() - 1)
        .map(|k| {
            let (p, q) = (ring(k), ring(k + 1));
            let mid: Vec<[f64; 2]> =
                p.iter().flat_map(|a| q.iter().map(move |b| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])).collect();
            1.5 / 6.0 * (hull_area_2d(p.clone()) + 4.0 * hull_area_2d(mid) + hull_area_2d(q.clone()))
        })
        .sum();
    let mut ambiguity = [0.0; 2];
    for (w, triangles) in [false, true].into_iter().enumerate() {
        let (verts, faces) = twisted_vase(&radii, n, twist, triangles);
        let path = scratch(if triangles { "vase_tris.obj" } else { "vase_quads.obj" }, &obj(&verts, &faces));
        let i = info(&path);
        assert_eq!(i["mesh"]["cavity"], "4 convex slabs", "{}: {i}", path.display());
        let v = i["volume"].as_f64().unwrap();
        assert!(
            (v - expected).abs() < 1e-9 * expected,
            "{}: {v} cc against the prismatoids' {expected}",
            path.display()
        );
        let warped = i["repairs"].as_array().unwrap().iter().find(|r| r["kind"] == "warped").expect("a warped repair");
        ambiguity[w] = warped["volume_change"].as_f64().unwrap();
        let mesh = i["mesh_volume"].as_f64().unwrap();
        assert!((v - mesh).abs() <= ambiguity[w], "{}: slabs {v}, mesh {mesh}, warp {}", path.display(), ambiguity[w]);
        assert!(
            !triangles || warped["detail"].as_str().unwrap().contains(&format!("{} of its triangles pair", 2 * 4 * n)),
            "{warped}"
        );
    }
    // Each quad's warp is the tetrahedron of its corners, however it is given.
    assert!((ambiguity[0] - ambiguity[1]).abs() < 1e-12 * ambiguity[0], "{ambiguity:?}");
}

/// The real mug as an exporter that triangulates writes it (its quads and n-gons fanned into
/// triangles: an OBJ of triangles, and a binary STL in f32) reads as the file with its quads does:
/// three exact convex slabs holding the same volume (the STL to its f32 rounding), where before
/// the triangles were taken for a non-convex surface no slab could hold and the mug for its hull,
/// 316.18 cc against 301.10. Skipped without `../shared`.
#[test]
fn the_real_mug_cut_into_triangles_reads_as_its_quads_do() {
    let Some(mug) = shared_mesh("mug.obj") else { return };
    // The test's own reader fans the file's polygons; its (x, z, −y) undone gives the file's
    // coordinates exactly.
    let (v, tris, _, _) = read_obj(&mug, 1.0);
    let file: Vec<[f64; 3]> = v.iter().map(|p| [p.x, -p.z, p.y]).collect();
    let faces: Vec<Vec<usize>> = tris.iter().map(|t| t.iter().map(|i| i + 1).collect()).collect();
    let tris_obj = obj(&file, &faces);
    let verts: Vec<[f32; 3]> = file.iter().map(|p| p.map(|c| c as f32)).collect();
    let stl = crate::common::temp_dir("stl").join("mug.stl");
    let facets: Vec<stl_io::Triangle> = tris
        .iter()
        .map(|t| stl_io::Triangle {
            normal: stl_io::Normal::new([0.0; 3]),
            vertices: t.map(|i| stl_io::Vertex::new(verts[i])),
        })
        .collect();
    stl_io::write_stl(&mut std::fs::File::create(&stl).unwrap(), facets.iter()).unwrap();
    let read = |name: &str, mesh: &Path| info(&shared_vessel(name, mesh, 0.0995));
    let quads = read("mug_quads", &mug);
    let v = quads["volume"].as_f64().unwrap();
    for (name, mesh, within) in [("mug_tris", scratch("mug_tris.obj", &tris_obj), 1e-12), ("mug_stl", stl, 1e-6)] {
        let i = read(name, &mesh);
        assert_eq!(i["mesh"]["cavity"], "3 convex slabs", "{name}: {}", i["warnings"]);
        let w = i["volume"].as_f64().unwrap();
        assert!((w - v).abs() <= within * v, "{name}: {w} cc against the quads' {v}");
        assert!(!i["warnings"].to_string().contains("outer wall is not convex"), "{name}: {}", i["warnings"]);
    }
}
