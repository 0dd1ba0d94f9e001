//! The bound a table states, held on vessels no test ships: generated convex vessels of every
//! family (random hulls cut by slanted mouths, prisms, troughs, wedges, thin plates, needles,
//! hulls from 1/30 to 100 times the size, walled ones), each table against exact evaluation at
//! random tilts over the whole sphere and levels over the whole height. Fixed seeds.

use rayon::prelude::*;

use decant::tables::audit::{Audit, audit};
use decant::tables::{HullLut, HullLutSpec, Table, TiltRange};
use decant::vessel::random;

/// The table runs use by default: 5° × 5° × 2 r/100, cells that could err by more than one
/// particle (0.1 cc) answered exactly.
const DEFAULT: HullLutSpec = HullLutSpec { dtheta: 5.0, dphi: 5.0, dh: 2.0, tolerance: Some(0.1) };

fn audits(spec: HullLutSpec, vessels: usize, samples: usize, seed: u64) -> Vec<(String, &'static str, Audit)> {
    (0..vessels)
        .into_par_iter()
        .map(|k| {
            let (v, family) = random::vessel(k, seed);
            let t = HullLut::build(&v, spec, TiltRange::ALL).unwrap_or_else(|e| panic!("{}: {e}", v.name));
            (v.name.clone(), family, audit(&v, &t, samples, seed + k as u64))
        })
        .collect()
}

fn assert_within(rows: &[(String, &'static str, Audit)], tolerance: Option<f64>) {
    for family in random::FAMILIES {
        assert!(rows.iter().filter(|r| r.1 == family).count() >= 20, "too few {family} vessels");
    }
    let over: Vec<String> = rows
        .iter()
        .filter(|(_, _, a)| a.exceeded())
        .map(|(name, _, a)| {
            format!(
                "{name}: {:.3e} cc at θ {:.2}° φ {:.2}° H {:.4}, stated {:.3e}",
                a.worst, a.worst_at[0], a.worst_at[1], a.worst_at[2], a.bound
            )
        })
        .collect();
    assert!(
        over.is_empty(),
        "{} of {} vessels err above the bound their table states:\n{}",
        over.len(),
        rows.len(),
        over.join("\n")
    );
    if let Some(tol) = tolerance {
        for (name, _, a) in rows {
            assert!(a.bound <= tol, "{name}: a table certified to {tol} cc states {} cc", a.bound);
        }
    }
    let worst = rows.iter().map(|r| r.2.ratio()).fold(0.0, f64::max);
    eprintln!("{} vessels: worst sample / stated bound {worst:.3}", rows.len());
}

#[test]
fn the_default_tables_bound_holds_on_two_hundred_generated_vessels() {
    assert_within(&audits(DEFAULT, 200, 2000, 1), DEFAULT.tolerance);
}

/// Seeds whose vessels erred above the stated bound while a cell was checked at its centre and
/// halfway to its corners only (plates and scaled hulls, by up to 2.10×, where the blend errs
/// most midway along an edge): they pass now that the edges' middles are checked too.
#[test]
fn the_default_tables_bound_holds_on_the_seeds_that_found_the_unchecked_edges() {
    for seed in [115, 216, 221, 227] {
        assert_within(&audits(DEFAULT, 200, 2000, seed), DEFAULT.tolerance);
    }
}

/// A coarse table (10° × 10° × 4 r/100, a step a user may ask for with `--dtheta 10`): its cells
/// are four times the default's, so a hull's vertices and edges cross the level further from the
/// tilts checked; its bound holds too, certified and pure.
#[test]
fn a_coarse_tables_bound_holds_on_two_hundred_generated_vessels() {
    let coarse = HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: Some(0.1) };
    assert_within(&audits(coarse, 200, 2000, 509), coarse.tolerance);
    let pure = HullLutSpec { tolerance: None, ..coarse };
    assert_within(&audits(pure, 200, 2000, 7), None);
}

#[test]
fn a_pure_tables_bound_holds_on_two_hundred_generated_vessels() {
    let pure = HullLutSpec { tolerance: None, ..DEFAULT };
    assert_within(&audits(pure, 200, 2000, 11), None);
}

/// The real meshes (`../shared/data/meshes/`, skipped without them) as a user loads them, in
/// metres with z up and cut at the rim: a mug with walls, a rounded rim and a handle, and a tray
/// of five boxes. The convex vessel a table is built for (`vessel query`, `report accuracy`: the
/// mug's hull, the tray's cavity) with the default, coarse and pure tables; and the mug as a
/// session holds it, three exact convex slabs, with its part tables, for any body and the
/// outer solid. 2 000 samples each.
#[test]
fn the_tables_bound_holds_on_the_real_meshes() {
    let coarse = HullLutSpec { dtheta: 10.0, dphi: 10.0, dh: 4.0, tolerance: Some(0.1) };
    let pure = HullLutSpec { tolerance: None, ..DEFAULT };
    let mut compound = 0;
    for (name, cut) in [("mug.obj", 0.0995), ("tray_textured.obj", 0.25)] {
        let Some(mesh) = crate::common::shared_mesh(name) else { return };
        let path = crate::common::shared_vessel(&format!("bounds_{name}"), &mesh, cut);
        let v = decant::vessel::file::load(&path).unwrap_or_else(|e| panic!("{e}")).vessel;
        for (k, spec) in [DEFAULT, coarse, pure].into_iter().enumerate() {
            let t = HullLut::build(&v, spec, TiltRange::ALL).unwrap_or_else(|e| panic!("{name}: {e}"));
            let a = audit(&v, &t, 2000, 60 + k as u64);
            eprintln!(
                "{name} {}: worst {:.3e} cc of {:.3e} stated, {:.1}% cells exact",
                t.name(),
                a.worst,
                a.bound,
                100.0 * a.exact_cells
            );
            assert!(
                !a.exceeded(),
                "{name} {}: {:.3e} cc at θ {:.2}° φ {:.2}° H {:.4}, stated {:.3e}",
                t.name(),
                a.worst,
                a.worst_at[0],
                a.worst_at[1],
                a.worst_at[2],
                a.bound
            );
            if let Some(tol) = spec.tolerance {
                assert!(a.bound <= tol, "{name}: a table certified to {tol} cc states {} cc", a.bound);
            }
        }
        let Some(c) = decant::vessel::file::load_compound(&path).unwrap_or_else(|e| panic!("{e}")) else { continue };
        // At the whole sphere's 5° and 10° steps every cell of its thin slabs is answered
        // exactly (the bound 0); at a session's range and steps, as `decant run` picks them for
        // a pour to 60° (its plan: 0.5°), most cells are answered from the table.
        let pour = TiltRange { theta: [0.0, 60.0], phi_start: -10.0, phi_span: 20.0 };
        let fine = HullLutSpec { dtheta: 1.0, dphi: 1.0, dh: 1.0, tolerance: Some(0.1) };
        let lut = decant::tables::PartsLut::build(&c.vessel, fine, pour, true).unwrap();
        let a = decant::tables::audit::audit_parts(&c.vessel, &lut, 2000, 70).unwrap();
        eprintln!(
            "{name} parts: worst {:.3e} cc of {:.3e} stated, {:.1}% exact",
            a.worst,
            a.bound,
            100.0 * a.exact_cells
        );
        assert!(a.exact_cells < 0.5, "{name} parts: {:.1}% of the pour's tilts exact", 100.0 * a.exact_cells);
        assert!(
            !a.exceeded(),
            "{name} parts: {:.3e} cc at θ {:.2}° φ {:.2}° level {:.4}, stated {:.3e}",
            a.worst,
            a.worst_at[0],
            a.worst_at[1],
            a.worst_at[2],
            a.bound
        );
        compound += 1;
    }
    assert_eq!(compound, 1, "the mug is compound (three slabs), the tray convex");
}

#[test]
fn the_generated_vessels_span_the_shapes_they_are_named_for() {
    // Checked on the shapes themselves, not on decant's tables: a trough is long, a plate flat,
    // a needle thin, the scaled ones far from a cup's size, the walled ones walled.
    for k in 0..64 {
        let (v, family) = random::vessel(k, 5);
        let [lo, hi] = v.bounds;
        let mut size = [hi.x - lo.x, hi.y - lo.y, hi.z - lo.z];
        size.sort_by(f64::total_cmp);
        match family {
            "trough" | "needle" => assert!(size[2] > 3.0 * size[1], "{}: {size:?}", v.name),
            "plate" => assert!(size[0] < 0.4 * size[2], "{}: {size:?}", v.name),
            "walled" => assert!(v.thickness > 0.0 && v.outer.volume > v.cavity.volume, "{}", v.name),
            _ => {}
        }
        assert!(v.cavity.volume > 0.0, "{}", v.name);
    }
    let sizes: Vec<f64> = (0..64).filter(|k| k % 8 == 6).map(|k| random::vessel(k, 5).0.radius).collect();
    let (small, large) = sizes.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(*r), b.max(*r)));
    assert!(large / small > 20.0, "the scaled vessels span {small}..{large} cm");
}

#[test]
fn the_part_tables_bound_holds_for_any_body_and_the_outer_solid_of_generated_bottles() {
    use decant::tables::PartsLut;
    use decant::tables::audit::audit_parts;
    let mut walled = 0;
    // At tilts the tables answer, any set of parts (a body is one) at any level over the
    // cavity's height, and the outer solid, each against the exact parts below the level.
    let over: Vec<String> = (0..32)
        .into_par_iter()
        .filter_map(|k| {
            let v = random::compound(k, 3);
            let lut = PartsLut::build(&v, DEFAULT, TiltRange::ALL, true).unwrap();
            let a = audit_parts(&v, &lut, 1000, 100 + k as u64).unwrap();
            eprintln!(
                "{}: {:.3} of 1000 tilts answered by the tables, worst {:.2e} of {:.2e} cc",
                v.name,
                1.0 - a.exact_cells,
                a.worst,
                a.bound
            );
            a.exceeded().then(|| {
                format!(
                    "{}: {:.3e} cc at θ {:.2}° φ {:.2}° level {:.4}, stated {:.3e}",
                    v.name, a.worst, a.worst_at[0], a.worst_at[1], a.worst_at[2], a.bound
                )
            })
        })
        .collect();
    for k in 0..32 {
        walled += usize::from(random::compound(k, 3).compound().unwrap().walls.is_some());
    }
    assert!(walled >= 12, "walled bottles: {walled} of 32");
    assert!(over.is_empty(), "{} bottles err above their table's stated bound:\n{}", over.len(), over.join("\n"));
}

/// The tilt derivatives a derived bound needs (`src/tables/README.md`), in the form sections at
/// nearby heights give: along a great circle of tilts (θ at fixed φ, u = ∂n/∂θ), with S the
/// section at H, ∂²v̂/∂θ² = H·A(H) + ∂/∂H ∫_S (u·x)² dA and ∂³v̂/∂θ³ = −2m − 3H ∂m/∂H −
/// ∂²/∂H² ∫_S (u·x)³ dA, m = ∫_S u·x dA. Checked against second and third differences of the
/// exact volumes in θ, on generated vessels at random tilts and heights.
#[test]
fn the_tilt_derivatives_of_the_volume_are_height_derivatives_of_the_sections_moments() {
    use decant::rng::SplitMix64;
    use decant::tilt::Tilt;
    use decant::vessel::functions::{hull_below, hull_section};
    use glam::DVec3;
    // ∫ (u·x)^p over a planar convex polygon, exact: a fan of triangles, each of area T giving
    // T·2·p!/(p+2)!·h_p(f_a, f_b, f_c), h_p the complete symmetric polynomial of degree p.
    let power = |poly: &[DVec3], u: DVec3, p: u32| -> f64 {
        (1..poly.len().saturating_sub(1))
            .map(|k| {
                let (a, b, c) = (poly[0], poly[k], poly[k + 1]);
                let t = 0.5 * (b - a).cross(c - a).length();
                let (fa, fb, fc) = (u.dot(a), u.dot(b), u.dot(c));
                let mut h = 0.0;
                for i in 0..=p {
                    for j in 0..=p - i {
                        h += fa.powi(i as i32) * fb.powi(j as i32) * fc.powi((p - i - j) as i32);
                    }
                }
                let fact = |n: u32| (1..=n).product::<u32>() as f64;
                t * 2.0 * fact(p) / fact(p + 2) * h
            })
            .sum()
    };
    let moment = |poly: &[DVec3], u: DVec3| power(poly, u, 2);
    let mut rng = SplitMix64::new(25);
    let (mut checked, mut worst) = (0, 0.0_f64);
    let (mut checked3, mut worst3) = (0, 0.0_f64);
    for k in 0..60 {
        let (v, _) = random::vessel(k, 7);
        let hull = &v.cavity;
        for _ in 0..20 {
            let (theta, phi) = ((rng.unit() - 0.5) * 2.6, (rng.unit() - 0.5) * 6.2);
            let n = Tilt { theta, phi }.up_in_vessel();
            let u = DVec3::new(theta.cos(), -theta.sin() * phi.cos(), theta.sin() * phi.sin());
            let heights: Vec<f64> = hull.vertices.iter().map(|p| n.dot(*p)).collect();
            let (lo, hi) = heights.iter().fold((f64::MAX, f64::MIN), |(a, b), &h| (a.min(h), b.max(h)));
            let h = lo + (0.1 + 0.8 * rng.unit()) * (hi - lo);
            let vol = |t: f64| hull_below(hull, Tilt { theta: t, phi }.up_in_vessel(), h).0;
            // The second difference at two steps: where they disagree a vertex crosses the plane
            // within the step (v̂ is only piecewise smooth in tilt) and the sample says nothing.
            let d2 = |d: f64| (vol(theta + d) - 2.0 * vol(theta) + vol(theta - d)) / (d * d);
            let (coarse, fine) = (d2(2e-3), d2(1e-3));
            let e = 1e-4 * v.radius;
            let di = (moment(&hull_section(hull, n, h + e), u) - moment(&hull_section(hull, n, h - e), u)) / (2.0 * e);
            let identity = h * hull_below(hull, n, h).1 + di;
            let scale = hull.volume.max(1e-12);
            if (coarse - fine).abs() > 1e-3 * scale {
                continue;
            }
            worst = worst.max((fine - identity).abs() / scale);
            // One order up, the same way: ∂³v̂/∂θ³ = −2 m − 3H ∂m/∂H − ∂²/∂H² ∫_S (u·x)³ dA, m the
            // section's first moment ∫_S u·x dA (∂v̂/∂θ = −m).
            let d3 = |d: f64| {
                (vol(theta + 2.0 * d) - 2.0 * vol(theta + d) + 2.0 * vol(theta - d) - vol(theta - 2.0 * d))
                    / (2.0 * d * d * d)
            };
            let (coarse3, fine3) = (d3(4e-3), d3(2e-3));
            let at = |dh: f64, p: u32| power(&hull_section(hull, n, h + dh), u, p);
            let third = |e: f64| {
                -2.0 * at(0.0, 1)
                    - 3.0 * h * (at(e, 1) - at(-e, 1)) / (2.0 * e)
                    - (at(e, 3) - 2.0 * at(0.0, 3) + at(-e, 3)) / (e * e)
            };
            // Smooth in θ and in H alike (a vertex crossing within either step says nothing).
            let (near, far) = (third(e), third(2.0 * e));
            if (coarse3 - fine3).abs() <= 1e-2 * scale && (near - far).abs() <= 1e-2 * scale {
                worst3 = worst3.max((fine3 - near).abs() / scale);
                checked3 += 1;
            }
            checked += 1;
        }
    }
    assert!(checked >= 600, "only {checked} of 1200 samples were away from a vertex crossing");
    assert!(worst < 5e-3, "∂²v̂/∂θ² differs from H·A + ∂I/∂H by {worst:.2e} of the volume");
    assert!(checked3 >= 500, "only {checked3} samples were smooth enough for the third derivative");
    assert!(worst3 < 1e-2, "∂³v̂/∂θ³ differs from −2m − 3H m′ − T″ by {worst3:.2e} of the volume");
}

/// The swept-strip bound on a blend across tilt (`tables::sweep`, README "Across tilt: the
/// swept-strip bound") holds on generated vessels of every family: along turns of the plane
/// about random axes through C (great circles and small ones) by 2.5°, 5° and 10°, at random
/// levels, the exact v̂ never leaves the straight line between the turn's ends by more than
/// s(1 − s)·δ·M. And it is a usable bound, not a vacuous one: at the median it is within 8× the
/// largest error along the turn (at a quarter of the bound the test fails).
#[test]
fn the_swept_strip_bound_holds_along_random_turns_of_generated_vessels() {
    use decant::rng::SplitMix64;
    use decant::tables::sweep::turn_sweep;
    use decant::vessel::functions::{HullAt, hull_below};
    use glam::{DQuat, DVec3};
    let unit = |rng: &mut SplitMix64| loop {
        let v = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        if v.length() > 0.1 && v.length() <= 1.0 {
            break v.normalize();
        }
    };
    // Per turn: (largest error, largest bound, a failure).
    let rows: Vec<(f64, f64, Option<String>)> = (0..200)
        .into_par_iter()
        .flat_map_iter(|k| {
            let (v, family) = random::vessel(k, 2026);
            let mut rng = SplitMix64::new(0x5eed ^ k as u64);
            (0..12)
                .map(|line| {
                    let n0 = unit(&mut rng);
                    let mut axis = unit(&mut rng);
                    if line % 2 == 0 {
                        axis = (axis - axis.dot(n0) * n0).normalize();
                    }
                    let delta = [2.5f64, 5.0, 10.0][line % 3].to_radians();
                    let (lo, hi) = HullAt::new(&v.cavity, n0).extent();
                    let level = rng.range(lo, hi) - n0.dot(v.center);
                    let at = |s: f64| {
                        let n = DQuat::from_axis_angle(axis, s * delta) * n0;
                        hull_below(&v.cavity, n, level + n.dot(v.center)).0
                    };
                    let m = turn_sweep(&v.cavity, v.center, n0, axis, delta, level);
                    let (e0, e1) = (at(0.0), at(1.0));
                    let (mut worst, mut fail) = (0.0f64, None);
                    for j in 1..24 {
                        let s = j as f64 / 24.0;
                        let err = (at(s) - ((1.0 - s) * e0 + s * e1)).abs();
                        let bound = s * (1.0 - s) * delta * m;
                        worst = worst.max(err);
                        if err > bound * (1.0 + 1e-9) + 1e-10 * v.cavity.volume {
                            fail = Some(format!(
                                "{} ({family}): at s = {s:.3} of a {:.1}° turn the blend errs {err:.4e} cc, above the bound {bound:.4e}",
                                v.name,
                                delta.to_degrees()
                            ));
                        }
                    }
                    (worst, delta * m / 4.0, fail)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    none_above(rows.iter().map(|r| &r.2), "turns");
    let ratios = sorted_ratios(rows.iter().map(|r| (r.0, r.1)));
    let median = ratios[ratios.len() / 2];
    eprintln!(
        "{} turns: bound / largest error at the median {median:.2}, at the 10th percentile {:.2}, least {:.2}",
        ratios.len(),
        ratios[ratios.len() / 10],
        ratios[0]
    );
    assert!(ratios.len() >= 2000, "only {} turns erred at all", ratios.len());
    assert!(median <= 8.0, "the bound is {median:.1}× the largest error at the median");
}

/// The swept-strip bound of a whole tilt cell over a node interval of levels (`cell_bound`: a θ
/// turn covered over the cell's φ range in 4 pieces, plus the φ turns of its two θ edges) holds
/// against the exact v̂ and its bilinear blend of the corners at 7 × 7 tilts and 5 levels of
/// random 5° × 5° cells of generated vessels; what it costs and how close it is are printed.
/// It is loose (the least margin is about 2.7×), so this guards against a bound wrong by more
/// than that, not against a cover term too many (taking the larger of the two terms instead of
/// their sum still passes).
#[test]
fn the_swept_strip_bound_of_a_cell_holds_over_its_tilts_and_levels() {
    use decant::rng::SplitMix64;
    use decant::tables::sweep::cell_bound;
    use decant::tilt::Tilt;
    use decant::vessel::functions::{HullAt, hull_below};
    let rows: Vec<(f64, f64, f64, Option<String>)> = (0..64)
        .into_par_iter()
        .flat_map_iter(|k| {
            let (v, family) = random::vessel(k, 2027);
            let mut rng = SplitMix64::new(0xce11 ^ k as u64);
            (0..6)
                .map(|_| {
                    let step = 5f64.to_radians();
                    let theta0 = (-18 + rng.below(35) as i64) as f64 * step;
                    let phi0 = (-36 + rng.below(72) as i64) as f64 * step;
                    let (theta, phi) = ([theta0, theta0 + step], [phi0, phi0 + step]);
                    let n = |t: f64, p: f64| Tilt { theta: t, phi: p }.up_in_vessel();
                    let vol = |t: f64, p: f64, h: f64| {
                        let n = n(t, p);
                        hull_below(&v.cavity, n, h + n.dot(v.center)).0
                    };
                    let nc = n(theta0 + step / 2.0, phi0 + step / 2.0);
                    let (lo, hi) = HullAt::new(&v.cavity, nc).extent();
                    let dh = 2.0 * v.radius / 100.0;
                    let h0 = rng.range(lo, hi - dh) - nc.dot(v.center);
                    let start = std::time::Instant::now();
                    let bound = cell_bound(&v.cavity, v.center, theta, phi, [h0, h0 + dh], 4);
                    let secs = start.elapsed().as_secs_f64();
                    let (mut worst, mut fail) = (0.0f64, None);
                    for a in 0..5 {
                        let h = h0 + dh * a as f64 / 4.0;
                        let c = [
                            vol(theta[0], phi[0], h),
                            vol(theta[1], phi[0], h),
                            vol(theta[0], phi[1], h),
                            vol(theta[1], phi[1], h),
                        ];
                        for i in 0..7 {
                            for j in 0..7 {
                                let (s, t) = (i as f64 / 6.0, j as f64 / 6.0);
                                let blend = (1.0 - s) * (1.0 - t) * c[0]
                                    + s * (1.0 - t) * c[1]
                                    + (1.0 - s) * t * c[2]
                                    + s * t * c[3];
                                let err = (vol(theta0 + s * step, phi0 + t * step, h) - blend).abs();
                                worst = worst.max(err);
                                if err > bound * (1.0 + 1e-9) + 1e-10 * v.cavity.volume {
                                    fail = Some(format!(
                                        "{} ({family}): {err:.4e} cc above the cell's bound {bound:.4e}",
                                        v.name
                                    ));
                                }
                            }
                        }
                    }
                    (worst, bound, secs, fail)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    none_above(rows.iter().map(|r| &r.3), "cells");
    let ratios = sorted_ratios(rows.iter().map(|r| (r.0, r.1)));
    let mut secs: Vec<f64> = rows.iter().map(|r| r.2).collect();
    secs.sort_by(f64::total_cmp);
    eprintln!(
        "{} cells: bound / largest error at the median {:.2}, at the 10th percentile {:.2}, least {:.2}; {:.0} µs a cell at the median",
        ratios.len(),
        ratios[ratios.len() / 2],
        ratios[ratios.len() / 10],
        ratios[0],
        secs[secs.len() / 2] * 1e6
    );
}

/// No failure among `fails` (one per turn or cell, `what`), or the first ten of them.
fn none_above<'a>(fails: impl Iterator<Item = &'a Option<String>>, what: &str) {
    let all: Vec<&Option<String>> = fails.collect();
    let over: Vec<&str> = all.iter().filter_map(|f| f.as_deref()).collect();
    assert!(
        over.is_empty(),
        "{} of {} {what} err above the bound:\n{}",
        over.len(),
        all.len(),
        over[..over.len().min(10)].join("\n")
    );
}

/// Bound over largest error, (error, bound) pairs with an error at all, in increasing order.
fn sorted_ratios(pairs: impl Iterator<Item = (f64, f64)>) -> Vec<f64> {
    let mut ratios: Vec<f64> = pairs.filter(|p| p.0 > 1e-9).map(|p| p.1 / p.0).collect();
    ratios.sort_by(f64::total_cmp);
    ratios
}

/// The certificate's derived bound of a cell (`tables::certify::cell`: its corners' errors
/// bounded along H plus the swept strip of the blend against v̂, no smoothness assumed) is above
/// the table's error at 9 × 9 tilts of the cell and 48 levels each over the whole height, on
/// random cells of generated vessels' default tables (every family): the whole cell's bound, and
/// the bound found splitting it in quarters up to three times against a target of a twelfth of
/// that (there the corners' errors are most of it: left out, 32 of 90 cells err above it).
/// How close each is is printed.
#[test]
fn the_certified_bound_of_a_cell_is_above_its_errors_at_every_tilt_and_level_tried() {
    use decant::rng::SplitMix64;
    use decant::tables::certify::{answered, cell};
    use decant::tilt::Tilt;
    let rows: Vec<(f64, f64, f64, Option<String>)> = (0..16)
        .into_par_iter()
        .flat_map_iter(|k| {
            let (v, family) = random::vessel(k, 41);
            let t = HullLut::build(&v, DEFAULT, TiltRange::ALL).unwrap_or_else(|e| panic!("{}: {e}", v.name));
            let cells = answered(&t);
            let mut rng = SplitMix64::new(0xce27 ^ k as u64);
            (0..6)
                .filter(|_| !cells.is_empty())
                .map(|_| {
                    let n = cells[rng.below(cells.len() as u64) as usize];
                    let whole = cell(&v, &t, n, f64::INFINITY, 0);
                    let split = cell(&v, &t, n, whole.bound / 12.0, 3);
                    let mut worst = 0.0f64;
                    for a in 0..=8 {
                        for b in 0..=8 {
                            let theta = whole.theta[0] + (whole.theta[1] - whole.theta[0]) * a as f64 / 8.0;
                            let phi = whole.phi[0] + (whole.phi[1] - whole.phi[0]) * b as f64 / 8.0;
                            let tilt = Tilt { theta, phi };
                            let at = v.at(tilt);
                            let (lo, hi) = (at.bottom(), at.top());
                            for l in 0..48 {
                                let h = lo - 0.02 * (hi - lo) + 1.04 * (hi - lo) * l as f64 / 47.0;
                                worst = worst.max((t.volume(tilt, h) - at.volume(h)).abs());
                            }
                        }
                    }
                    cell_row(&format!("{} ({family}) cell {n}", v.name), worst, whole, split, v.cavity.volume)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    judge_cells(&rows, "cells", 60, 15);
}

/// One sampled cell's row for [`judge_cells`]: its largest error, its whole and split bounds (NaN:
/// the split one not certified), and what erred above a bound (rounding's tolerance allowed).
fn cell_row(
    name: &str,
    worst: f64,
    whole: decant::tables::certify::CellBound,
    split: decant::tables::certify::CellBound,
    volume: f64,
) -> (f64, f64, f64, Option<String>) {
    let tol = 1e-9 * whole.bound + 1e-10 * volume;
    let fail = if worst > whole.bound + tol {
        Some(format!("{name}: {worst:.4e} cc above its whole bound {:.4e}", whole.bound))
    } else if split.certified && worst > split.bound + tol {
        Some(format!("{name}: {worst:.4e} cc above its split bound {:.4e}", split.bound))
    } else {
        None
    };
    (worst, whole.bound, if split.certified { split.bound } else { f64::NAN }, fail)
}

/// No cell's error above its bounds, at least `whole` cells that erred and `split` split ones
/// certified; how close the bounds are is printed.
fn judge_cells(rows: &[(f64, f64, f64, Option<String>)], what: &str, whole: usize, split: usize) {
    none_above(rows.iter().map(|r| &r.3), what);
    let (least_whole, least_split) = (whole, split);
    let whole = sorted_ratios(rows.iter().map(|r| (r.0, r.1)));
    let split = sorted_ratios(rows.iter().filter(|r| r.2.is_finite()).map(|r| (r.0, r.2)));
    assert!(
        whole.len() >= least_whole && split.len() >= least_split,
        "{} cells erred, {} split ones certified",
        whole.len(),
        split.len()
    );
    eprintln!(
        "{} {what}: whole bound / largest error at the median {:.2} (least {:.2}); split, {} certified: {:.2} (least {:.2})",
        whole.len(),
        whole[whole.len() / 2],
        whole[0],
        split.len(),
        split[split.len() / 2],
        split[0]
    );
}

/// The swept strip of a cell visiting only the triangles within `cell_reach` of the level along
/// the cell's middle normal (what certifying does) is the bound visiting every triangle, on random
/// 5° and 0.625° cells and node intervals of generated vessels (every family); with the reach cut
/// to a third some differ.
#[test]
fn the_swept_strip_of_a_cell_loses_nothing_to_the_triangles_it_skips() {
    use decant::rng::SplitMix64;
    use decant::tables::sweep::{cell_bound, cell_bound_among, cell_reach, radius_about};
    use decant::tilt::Tilt;
    use glam::DVec3;
    let checks: Vec<(bool, bool)> = (0..32)
        .into_par_iter()
        .flat_map_iter(|k| {
            let (v, _) = random::vessel(k, 2028);
            let mut rng = SplitMix64::new(0x5c1b ^ k as u64);
            let hull = &v.cavity;
            let r = radius_about(hull, DVec3::ZERO);
            (0..8)
                .map(|c| {
                    let step = if c % 2 == 0 { 5f64 } else { 0.625 }.to_radians();
                    let theta0 = rng.range(-85f64.to_radians(), 80f64.to_radians());
                    let phi0 = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
                    let (theta, phi) = ([theta0, theta0 + step], [phi0, phi0 + step]);
                    let mid = Tilt { theta: theta0 + step / 2.0, phi: phi0 + step / 2.0 }.up_in_vessel();
                    let heights: Vec<f64> = hull.vertices.iter().map(|x| mid.dot(*x)).collect();
                    let (lo, hi) =
                        heights.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| (a.min(*h), b.max(*h)));
                    let h0 = rng.range(lo, hi);
                    let level = [h0, h0 + 2.0 * v.radius / 100.0];
                    let among = |near: f64| -> Vec<usize> {
                        (0..hull.triangles.len())
                            .filter(|&t| {
                                let h = hull.triangles[t].map(|i| heights[i as usize]);
                                h.iter().cloned().fold(f64::NEG_INFINITY, f64::max) >= level[0] - near
                                    && h.iter().cloned().fold(f64::INFINITY, f64::min) <= level[1] + near
                            })
                            .collect()
                    };
                    let all = cell_bound(hull, DVec3::ZERO, theta, phi, level, 4);
                    let near = cell_reach(theta, phi, level, 4, r);
                    let same = |near: f64| {
                        let some = cell_bound_among(hull, DVec3::ZERO, theta, phi, level, 4, r, Some(&among(near)));
                        (some - all).abs() <= 1e-12 * all.abs() + 1e-15 * hull.volume
                    };
                    (same(near), same(near / 3.0))
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let kept = checks.iter().filter(|c| c.0).count();
    let cut = checks.iter().filter(|c| !c.1).count();
    assert_eq!(
        kept,
        checks.len(),
        "{} of {} cells lost bound to the skipped triangles",
        checks.len() - kept,
        checks.len()
    );
    assert!(cut > 0, "with a third of the reach no cell changed: the check cannot see a reach too short");
    eprintln!("{} cells the same; {cut} of them differ with a third of the reach", checks.len());
}

/// The certified bound of a compound vessel's part tables (`certify_parts`: each solid's bound
/// over a sub-rectangle, moved by its centre's heights there and summed over the solids at each
/// level) is above the table's error, for bodies of any set of parts and the outer solid, at 7 × 7
/// tilts and 32 levels of random cells of generated bottles (half of them walled): the whole
/// cell's bound, and the one found splitting it up to three times against a tenth of that (there
/// the sum over the parts matters: with the largest solid's bound in its place, 2 of the 24 cells
/// err above it). How close each is is printed.
#[test]
fn the_certified_bound_of_a_part_tables_cell_is_above_its_bodies_errors() {
    use decant::rng::SplitMix64;
    use decant::tables::PartsLut;
    use decant::tables::certify::{answered_parts, parts_cell};
    use decant::tilt::Tilt;
    use decant::vessel::pockets::{PartsBelow, volume_and_area};
    let rows: Vec<(f64, f64, f64, Option<String>)> = (0..8)
        .into_par_iter()
        .flat_map_iter(|k| {
            let v = random::compound(k, 41);
            let t = PartsLut::build(&v, DEFAULT, TiltRange::ALL, true).unwrap_or_else(|e| panic!("{}: {e}", v.name));
            let c = v.compound().unwrap().clone();
            let cells = answered_parts(&t);
            let mut rng = SplitMix64::new(0x9a27 ^ k as u64);
            (0..4)
                .filter(|_| !cells.is_empty())
                .map(|_| {
                    let n = cells[rng.below(cells.len() as u64) as usize];
                    let whole = parts_cell(&v, &t, n, f64::INFINITY, 0).unwrap();
                    let split = parts_cell(&v, &t, n, whole.bound / 10.0, 3).unwrap();
                    let mut worst = 0.0f64;
                    for a in 0..=6 {
                        for b in 0..=6 {
                            let theta = whole.theta[0] + (whole.theta[1] - whole.theta[0]) * a as f64 / 6.0;
                            let phi = whole.phi[0] + (whole.phi[1] - whole.phi[0]) * b as f64 / 6.0;
                            let tilt = Tilt { theta, phi };
                            let up = tilt.up_in_vessel();
                            let Some(at) = t.locate(tilt) else { continue };
                            let (lo, hi) = c.extent(up);
                            let masks: Vec<Vec<bool>> = vec![
                                vec![true; c.parts.len()],
                                (0..c.parts.len()).map(|_| rng.unit() < 0.5).collect(),
                                (0..c.parts.len()).map(|p| p == (a + b) % c.parts.len()).collect(),
                            ];
                            for l in 0..32 {
                                let h = lo - 0.02 * (hi - lo) + 1.04 * (hi - lo) * l as f64 / 31.0;
                                for mask in &masks {
                                    let exact = volume_and_area(&c, up, mask, h, None).0;
                                    worst = worst.max((at.below(&|p| mask[p], h).0 - exact).abs());
                                }
                                if let Some((o, _)) = at.outer(h) {
                                    worst = worst.max((o - c.outer_below(up, h).0).abs());
                                }
                            }
                        }
                    }
                    cell_row(&format!("{} cell {n}", v.name), worst, whole, split, v.cavity.volume)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    judge_cells(&rows, "part cells", 16, 1);
}
