//! Compound vessels in the simulation (issue 13): closed forms for what a tilted tray, a tilted
//! bottle and communicating vessels hold, cells filling one after another, bodies in the state.

use decant::session::{self, Session};
use decant::simulation::{Event, Options, World};
use decant::tables::View;
use decant::tilt;
use decant::vessel::pockets::Body;
use glam::DVec3;

use crate::common;
use crate::common::scratch_session;

fn shipped_session(name: &str) -> Session {
    session::file::load(&common::recordings_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Step `w` to the end of its session, checking conservation on every frame.
fn run_conserving(w: &mut World, mut each: impl FnMut(&World)) {
    for _ in 0..w.session.frames {
        let r = w.step();
        let err = w.conservation_error();
        assert!(err.abs() <= 1e-9 * w.supplied().max(1.0), "{} frame {}: error {err} cc", w.session.name, r.frame);
        let held: f64 = w.vessels[0].bodies.iter().map(|b| b.volume).sum();
        assert!(
            held <= w.vessels[0].volume + 1e-9,
            "bodies hold {held}, more than the vessel's {}",
            w.vessels[0].volume
        );
        each(w);
    }
}

/// Volume of the box [lo, hi] below the plane up·x = level, with up = (n₁, n₂, 0), n₁, n₂ > 0:
/// the rectangle's area below n₁x + n₂y ≤ level by inclusion–exclusion over its corners,
/// Σ_S (−1)^|S| max(0, level − n·lo − Σ_{i∈S} nᵢaᵢ)² / (2 n₁ n₂), times the depth in z.
pub fn box_below(lo: [f64; 3], hi: [f64; 3], up: DVec3, level: f64) -> f64 {
    let (n1, n2) = (up.x, up.y);
    let (a1, a2) = (hi[0] - lo[0], hi[1] - lo[1]);
    let d = level - n1 * lo[0] - n2 * lo[1];
    let sq = |x: f64| x.max(0.0).powi(2);
    (sq(d) - sq(d - n1 * a1) - sq(d - n2 * a2) + sq(d - n1 * a1 - n2 * a2)) / (2.0 * n1 * n2) * (hi[2] - lo[2])
}

#[test]
fn a_full_tray_tilted_slowly_keeps_in_each_high_cell_its_box_below_its_own_rim() {
    let deg = 40.0f64;
    let s = scratch_session(
        "tray_tilt.json",
        &r#"{ "frame_rate": 60, "frames": 600, "exchange_rate": 10, "vessels": [ { "id": "tray",
              "shape": "VESSELS/compound/ice_tray.json", "volume": "full",
              "pose": [ { "t": 0, "center": [0, 10, 0] }, { "t": 10, "center": [0, 10, 0], "theta": DEG } ] } ] }"#
            .replace("DEG", &deg.to_string()),
    );
    let mut w = World::new(&s, Options::default());
    assert!((w.vessels[0].volume - 409.5).abs() < 1e-9, "full upright: every cell and the head space");
    run_conserving(&mut w, |_| {});
    // The tray in file coordinates (vessels/compound/ice_tray.json): a head space
    // [0, 13.5] × [3, 4] × [0, 9] open at the top, six cells 4 × 3 × 4 below it.
    let c = s.vessels[0].vessel.center;
    let up = tilt::up_in_vessel(w.vessels[0].pose.rotation);
    assert!((up.angle_between(DVec3::Y).to_degrees() - deg).abs() < 1e-9 && up.x > 0.0 && up.z.abs() < 1e-12);
    let at = |p: [f64; 3]| up.dot(DVec3::from(p));
    let f = at([0.0, 4.0, 0.0]); // the mouth's lowest corner
    let mut want_main = box_below([0.0, 3.0, 0.0], [13.5, 4.0, 9.0], up, f);
    let mut trapped: Vec<(f64, f64)> = Vec::new(); // (x of the cell, volume)
    for x in [0.5, 5.0, 9.5] {
        let rim = at([x, 3.0, 0.0]); // its rim's lowest point
        for z in [0.5, 5.0] {
            let (lo, hi) = ([x, 0.0, z], [x + 4.0, 3.0, z + 4.0]);
            if rim < f {
                want_main += box_below(lo, hi, up, f);
            } else {
                trapped.push((x, box_below(lo, hi, up, rim)));
            }
        }
    }
    assert_eq!(trapped.len(), 4, "at 40° the two high columns are above F");
    let bodies = &w.vessels[0].bodies;
    assert_eq!(bodies.len(), 1 + trapped.len(), "{bodies:?}");
    // Body levels are relative to C: shift the closed forms' file coordinates.
    let main = bodies.iter().find(|b| b.parts.contains(&0)).expect("the head space's body");
    assert_eq!(main.parts, vec![0, 1, 2], "the head space and the low column's two cells");
    assert!((main.level - (f - up.dot(c))).abs() < 1e-9, "the main body stands at F: {main:?}");
    assert!((main.volume - want_main).abs() < 1e-9 * want_main, "main body {} against {want_main}", main.volume);
    let mut cells: Vec<&Body> = bodies.iter().filter(|b| !b.parts.contains(&0)).collect();
    cells.sort_by_key(|b| b.parts[0]);
    for (b, (_, want)) in cells.iter().zip(&trapped) {
        assert_eq!(b.parts.len(), 1);
        assert!(
            (b.volume - want).abs() < 1e-9 * want,
            "cell {:?}: {} against its box below its rim {want}",
            b.parts,
            b.volume
        );
    }
    let want_total = want_main + trapped.iter().map(|t| t.1).sum::<f64>();
    let held = w.vessels[0].volume;
    assert!(
        held >= want_total - 1e-9 && held < want_total + 0.1,
        "holds {held} against {want_total} (+ < 1 particle due)"
    );
    let spilled = w.totals.spilled as f64 / s.exchange_rate;
    assert!((held + spilled - 409.5).abs() < 1e-9, "the rest has spilled: {spilled}");
}

#[test]
fn a_bottle_tilted_slowly_holds_the_least_vm_it_has_passed_to_one_particle() {
    let s = scratch_session(
        "bottle_tilt.json",
        r#"{ "frame_rate": 60, "frames": 540, "exchange_rate": 10, "vessels": [ { "id": "bottle",
              "shape": "VESSELS/compound/bottle.json", "volume": 600,
              "pose": [ { "t": 0, "center": [0, 0, 0] }, { "t": 9, "center": [0, 0, 0], "theta": 90 } ] } ] }"#,
    );
    let c = s.vessels[0].vessel.compound().unwrap();
    let mut w = World::new(&s, Options::default());
    let mut least = f64::INFINITY;
    let mut spilled_at = None;
    run_conserving(&mut w, |w| {
        let up = tilt::up_in_vessel(w.vessels[0].pose.rotation);
        least = least.min(c.max_volume(up));
        let (held, want) = (w.vessels[0].volume, least.min(600.0));
        assert!(held >= want - 1e-9 && held < want + 0.1, "frame {}: holds {held}, least Vm so far {want}", w.frame);
        if held < 600.0 {
            spilled_at.get_or_insert(w.frame);
        }
    });
    assert!(spilled_at.is_some_and(|f| f > 60 && f < 540), "it starts spilling on the way: {spilled_at:?}");
    assert_eq!(w.vessels[0].bodies.len(), 1);
}

#[test]
fn communicating_vessels_filled_on_one_side_stand_at_one_level() {
    let s = shipped_session("communicating.json");
    let mut w = World::new(&s, Options::default());
    run_conserving(&mut w, |_| {});
    // Two 10 × 10 boxes and a 2 × 2 pipe 10 long at the bottom: below L ≥ 2 they hold
    // 200 L + 40 cc; 1000 cc stand at L = 4.8 (file coordinates, y up from the bottoms).
    assert!((w.vessels[0].volume - 1000.0).abs() < 1e-9, "all of it caught: {}", w.vessels[0].volume);
    let b = &w.vessels[0].bodies;
    assert_eq!(b.len(), 1, "one body: {b:?}");
    assert_eq!(b[0].parts, vec![0, 1, 2], "in both boxes and the pipe");
    let level = b[0].level + s.vessels[0].vessel.center.y;
    assert!((level - 4.8).abs() < 1e-9, "one level {level} on both sides, against 4.8");
}

#[test]
fn a_tray_under_a_faucet_fills_its_cells_one_after_another() {
    let s = shipped_session("tray_fill.json");
    let mut w = World::new(&s, Options::default());
    let cell = 48.0;
    let mut formed = Vec::new();
    let mut fill_frames = 0;
    run_conserving(&mut w, |w| {
        if w.time() > 7.5 {
            return;
        }
        fill_frames += 1;
        // At most one cell is part-full at a time; the others are full or empty.
        let partial = w.vessels[0]
            .bodies
            .iter()
            .filter(|b| b.parts.len() == 1 && b.parts[0] != 0 && b.volume < cell - 1e-9)
            .count();
        assert!(partial <= 1, "frame {}: {:?}", w.frame, w.vessels[0].bodies);
    });
    // Every cell got its own body, one after another, the first under the faucet (part 1).
    let mut w = World::new(&s, Options::default());
    for _ in 0..(7.5 * s.frame_rate) as u64 {
        for e in w.step().events {
            if let Event::BodyForms { part, .. } = e {
                formed.push(part);
            }
        }
    }
    assert!(fill_frames > 0);
    assert_eq!(formed.first(), Some(&1), "the cell under the faucet first: {formed:?}");
    let mut cells = formed.clone();
    cells.sort_unstable();
    cells.dedup();
    assert_eq!(cells, vec![1, 2, 3, 4, 5, 6], "each cell fills: {formed:?}");
    // 350 cc: six full cells and 62 cc in the head space, one body at one level.
    let b = &w.vessels[0].bodies;
    assert_eq!(b.len(), 1, "{b:?}");
    let level = b[0].level + s.vessels[0].vessel.center.y;
    assert!((level - (3.0 + 62.0 / 121.5)).abs() < 1e-9, "head space level {level}");
}

#[test]
fn a_bottle_pours_into_the_cube_and_every_cc_is_accounted_for() {
    let s = shipped_session("bottle_pour.json");
    let mut w = World::new(&s, Options::default());
    run_conserving(&mut w, |_| {});
    let (tank, bottle) = (&w.vessels[0], &w.vessels[1]);
    assert!(tank.volume > 500.0, "the cube catches the pour: {}", tank.volume);
    assert!((tank.volume + bottle.volume + w.airborne() + w.drained() - 600.0).abs() < 1e-9);
    // Past 90° the bottle keeps only what its shoulder traps below the neck (Vm filled from the
    // lowest point, the mouth, is 0): a few cc, in one body.
    assert_eq!(bottle.max_volume, 0.0);
    assert!(bottle.volume > 0.0 && bottle.volume < 20.0, "{}", bottle.volume);
}

/// v(H) from the bottom of a lathe of regular n-gons with `profile` ([radius, height] from the
/// bottom up): the sum of its slabs' pyramid frustums, V = h (A₀ + A₁ + √(A₀A₁)) / 3, with
/// A = n r² sin(2π/n) / 2.
fn lathe_frustums(profile: &[[f64; 2]], n: f64, h: f64) -> f64 {
    let area = |r: f64| 0.5 * n * r * r * (std::f64::consts::TAU / n).sin();
    profile
        .windows(2)
        .map(|w| {
            let ([r0, y0], [r1, y1]) = (w[0], w[1]);
            if h <= y0 {
                return 0.0;
            }
            let y = h.min(y1);
            let r = r0 + (r1 - r0) * (y - y0) / (y1 - y0);
            let (a0, a1) = (area(r0), area(r));
            (y - y0) * (a0 + a1 + (a0 * a1).sqrt()) / 3.0
        })
        .sum()
}

/// The shipped bottle's v(H) from its bottom (its file's lathe, 48 segments).
fn bottle_frustums(h: f64) -> f64 {
    lathe_frustums(&[[3.0, 0.0], [4.0, 2.0], [4.0, 12.0], [1.5, 15.0], [1.2, 19.0]], 48.0, h)
}

#[test]
fn a_bottle_pushed_under_displaces_its_parts_then_fills_through_its_neck_and_comes_out_full() {
    let s = shipped_session("bottle_dip.json");
    let (tank, bottle) = (0, 1);
    let full = bottle_frustums(19.0);
    assert!((s.vessels[bottle].vessel.capacity() - full).abs() < 1e-9 * full);
    let mut w = World::new(&s, Options::default());
    let (mut displacing, mut submerged, mut flowed) = (0, 0, false);
    let bottom_above_c = s.vessels[bottle].vessel.center.y; // file y of C: the bottom is at 0
    run_conserving(&mut w, |w| {
        let (t, b) = (&w.vessels[tank], &w.vessels[bottle]);
        let surface = t.pose.center.y + t.height; // the tank's bottom is at y = 0: 900 cm² above it
        let bottom = b.pose.center.y - bottom_above_c;
        if b.dipped_into == Some(tank) && b.volume == 0.0 {
            // Eq. 10 with the bottle's parts below the surface, independently.
            displacing += 1;
            let want = bottle_frustums(surface - bottom);
            assert!((900.0 * surface - 22000.0 - want).abs() < 1e-9 * 22000.0, "t {}: {surface}", w.time());
        }
        if b.flooded {
            // Under and full: the bottle is all water, the level that of 22 000 cc alone.
            submerged += 1;
            assert!((b.volume - full).abs() < 1e-9 * full, "{}", b.volume);
            assert!((surface - 22000.0 / 900.0).abs() < 1e-9, "{surface}");
        }
    });
    let (t, b) = (&w.vessels[tank], &w.vessels[bottle]);
    assert!(displacing > 10 && submerged > 10, "{displacing} frames displacing, {submerged} under");
    assert!((b.volume - full).abs() < 1e-9 * full, "it comes out full: {}", b.volume);
    assert!((t.volume - (22000.0 - full)).abs() < 1e-9 * 22000.0);
    assert_eq!(b.bodies.len(), 1);
    let mut w = World::new(&s, Options::default());
    for _ in 0..s.frames {
        flowed |= w.step().events.iter().any(|e| matches!(e, Event::FlowIn { vessel: 1, container: 0, .. }));
    }
    assert!(flowed, "the water flows in through the neck");
}

/// The communicating vessels with 1000 cc and a 4 × 4 box lowered into one side over 3 s, to
/// rest with its bottom at y = 1.
const BOX_INTO_PAIR: &str = r#"{ "frame_rate": 24, "frames": 120, "vessels": [
    { "id": "pair", "shape": "VESSELS/compound/communicating.json", "volume": 1000,
      "pose": { "center": [0, 7.5, 0] } },
    { "id": "box", "shape": "VESSELS/stability/box_4.json", "volume": 0,
      "pose": [ { "t": 0, "center": [-10, 30, 0] }, { "t": 3, "center": [-10, 7, 0] } ] } ] }"#;

#[test]
fn a_box_dipped_into_one_side_of_communicating_vessels_raises_the_level_on_both_sides() {
    let s = scratch_session("dip_into_compound.json", BOX_INTO_PAIR);
    let mut w = World::new(&s, Options::default());
    let mut upheld = 0;
    run_conserving(&mut w, |w| {
        let (pair, dipped) = (&w.vessels[0], &w.vessels[1]);
        assert_eq!(pair.volume, 1000.0, "no liquid moves");
        if dipped.dipped_into == Some(0) {
            upheld += 1;
            // 200 L + 40 = 1000 + 16 (L − y_b): the 4 × 4 box displaces its cross-section
            // times its depth below the level L (file y; y_b its bottom, world = file here).
            let y_b = dipped.pose.center.y - 6.0;
            let level = pair.height + 7.5;
            if level > y_b {
                let want = (960.0 - 16.0 * y_b) / 184.0;
                assert!((level - want).abs() < 1e-9, "t {}: level {level} against {want}", w.time());
                assert!((pair.displaced - 16.0 * (want - y_b)).abs() < 1e-9, "{}", pair.displaced);
                let b = pair.upheld.expect("the body is upheld");
                assert_eq!(pair.bodies[b.0].parts, vec![0, 1, 2], "one body, both sides");
                assert!((pair.bodies[b.0].level + 7.5 - 4.8).abs() < 1e-9, "its own liquid alone stands at 4.8");
            }
        }
    });
    assert!(upheld > 10, "{upheld} frames dipped");
    assert!((w.vessels[0].height + 7.5 - (960.0 - 16.0) / 184.0).abs() < 1e-9, "at rest with y_b = 1");
}

#[test]
fn an_uphold_that_lifts_a_body_past_its_saddle_sends_the_excess_into_the_next_basin() {
    // The high pipe (boxes 10 × 10 × 10 joined at y 8..10), the first box at 750 cc (y 7.5);
    // a 4 × 4 box lowered to y = 1 would lift it to 7.5 + 16 · 6.5 / 84 ≈ 8.74 > 8: the level
    // stops at the saddle (y = 8) and what is above it runs into the far box.
    let s = scratch_session(
        "uphold_over_saddle.json",
        r#"{ "frame_rate": 24, "frames": 120, "vessels": [
              { "id": "pair", "shape": "VESSELS/stability/high_pipe.json", "volume": 750,
                "pose": { "center": [0, 5, 0] } },
              { "id": "box", "shape": "VESSELS/stability/box_4.json", "volume": 0,
                "pose": [ { "t": 0, "center": [-10, 30, 0] }, { "t": 3, "center": [-10, 7, 0] } ] } ] }"#,
    );
    let mut w = World::new(&s, Options::default());
    run_conserving(&mut w, |w| assert!((w.vessels[0].volume - 750.0).abs() < 1e-9));
    let pair = &w.vessels[0];
    // At rest: the first box's liquid plus the box's 16 × 7 cc below y = 8 fill it to 8 exactly;
    // the far box holds the rest.
    let near_own = 800.0 - 16.0 * 7.0;
    let far_want = 750.0 - near_own;
    let near = pair.bodies.iter().find(|b| b.parts.contains(&0)).expect("the first box's body");
    let far = pair.bodies.iter().find(|b| b.parts == vec![2]).expect("a body in the far box");
    assert!((near.volume - near_own).abs() < 1e-9, "{near:?}");
    assert!((far.volume - far_want).abs() < 1e-9 && (far.level + 5.0 - far_want / 100.0).abs() < 1e-9, "{far:?}");
    assert!((pair.height + 5.0 - 8.0).abs() < 1e-9, "the upheld level stands at the saddle: {}", pair.height + 5.0);
}

#[test]
fn a_concave_obj_lathe_is_cut_into_exact_slabs_and_one_with_a_concave_section_keeps_its_hull() {
    let path = common::vessels_dir().join("compound/vase.obj");
    let loaded = decant::vessel::file::load_compound(&path).unwrap().expect("a concave mesh is compound");
    let c = &loaded.compound;
    assert_eq!(c.parts.len(), 5, "one slab between each two rings");
    assert!(loaded.warnings[0].contains("exact convex slabs"), "{:?}", loaded.warnings);
    // The vase's profile (the file's generator): frustums of regular 32-gons.
    let profile = [[3.0, 0.0], [4.5, 3.0], [4.5, 10.0], [2.0, 14.0], [1.5, 17.0], [2.5, 19.0]];
    let frustums = |h: f64| lathe_frustums(&profile, 32.0, h);
    for h in [1.0, 3.0, 7.5, 12.0, 15.5, 18.0, 19.0] {
        let (got, want) = (c.fill_volume(DVec3::Y, h), frustums(h));
        assert!((got - want).abs() <= 1e-12 * want.max(1.0), "H {h}: {got} against {want}");
    }
    // A square prism twisted by 30° from its bottom to its mouth, each side split along the
    // diagonal that folds it in: not convex, and its one slab is not the hull of its sections.
    let ring = |y: f64, turn: f64| -> Vec<[f64; 3]> {
        (0..4)
            .map(|k| {
                let a = (45.0 + 90.0 * k as f64 + turn).to_radians();
                [3.0 * a.cos(), y, -3.0 * a.sin()]
            })
            .collect()
    };
    let mut obj = String::new();
    for p in ring(0.0, 0.0).into_iter().chain(ring(5.0, 30.0)) {
        obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    obj += "f 4 3 2 1\n";
    for i in 0..4 {
        let (b0, b1, t0, t1) = (i + 1, (i + 1) % 4 + 1, i + 5, (i + 1) % 4 + 5);
        obj += &format!("f {b0} {b1} {t1}\nf {b0} {t1} {t0}\n");
    }
    let path = common::scratch("twisted.obj", &obj);
    let hull = decant::vessel::file::load(&path).unwrap();
    assert!(
        hull.warnings.iter().any(|w| w.contains("uses the hull") && w.contains("not all convex")),
        "{:?}",
        hull.warnings
    );
    assert!(decant::vessel::file::load_compound(&path).unwrap().is_none(), "not cut: its slab is not convex");
}

/// The eight corners of the box [lo, hi], index x + 2y + 4z.
fn corners(lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
    (0..8).map(|i| [[lo[0], hi[0]][i & 1], [lo[1], hi[1]][(i >> 1) & 1], [lo[2], hi[2]][(i >> 2) & 1]]).collect()
}

#[test]
fn walls_of_a_compound_vessel_displace_what_the_same_convex_vessel_with_walls_does() {
    // Two boxes stacked (the mouth on top) with walls of 0.5 cm are one 10 × 20 × 10 box with
    // walls: their outer solid's volume below any level, at any tilt, is the convex one's.
    let t = 0.5;
    let stack = common::scratch(
        "stack_walls.json",
        &serde_json::json!({ "name": "stack", "thickness": t, "mouth": { "part": 1, "vertices": [2, 3, 7, 6] },
            "parts": [ { "vertices": corners([0.0; 3], [10.0; 3]) }, { "vertices": corners([0.0, 10.0, 0.0], [10.0, 20.0, 10.0]) } ] })
        .to_string(),
    );
    let single = common::scratch(
        "box_walls.json",
        &serde_json::json!({ "name": "box", "thickness": t, "mouth": [2, 3, 7, 6], "vertices": corners([0.0; 3], [10.0, 20.0, 10.0]) })
            .to_string(),
    );
    let stack = decant::vessel::file::load_compound(&stack).unwrap().unwrap().vessel;
    let single = decant::vessel::file::load(&single).unwrap().vessel;
    let walls = stack.compound().unwrap().walls.as_ref().expect("walls");
    let whole = (10.0 + 2.0 * t) * (20.0 + t) * (10.0 + 2.0 * t);
    assert!((walls.volume - whole).abs() < 1e-9 * whole && walls.bound == 0.0, "{} vs {whole}", walls.volume);
    assert!((single.outer.volume - whole).abs() < 1e-9 * whole);
    let mut rng = decant::rng::SplitMix64::new(13);
    for _ in 0..300 {
        let q = glam::DQuat::from_euler(
            glam::EulerRot::ZXY,
            rng.range(-3.0, 3.0),
            rng.range(-1.5, 1.5),
            rng.range(-3.0, 3.0),
        );
        let up = q.inverse() * DVec3::Y;
        // One plane in file coordinates, seen from each vessel's C.
        let level = rng.range(-25.0, 25.0);
        let a = View::new(&stack, q, None).outer_volume_and_area(level - up.dot(stack.center));
        let b = View::new(&single, q, None).outer_volume_and_area(level - up.dot(single.center));
        assert!(
            (a.0 - b.0).abs() < 1e-9 * whole && (a.1 - b.1).abs() < 1e-9 * whole,
            "{q:?} at {level}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn communicating_vessels_with_walls_count_their_outer_solid_exactly_and_the_tray_states_its_bound() {
    let t: f64 = 0.3;
    let mut pair: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::vessels_dir().join("compound/communicating.json")).unwrap(),
    )
    .unwrap();
    pair["thickness"] = t.into();
    let path = common::scratch("pair_walls.json", &pair.to_string());
    let v = decant::vessel::file::load_compound(&path).unwrap().unwrap().vessel;
    let w = v.compound().unwrap().walls.as_ref().unwrap();
    // Box 0 open on top, box 2 closed, the pipe's walls outside both boxes' walls.
    let want = (10.0 + 2.0 * t) * (15.0 + t) * (10.0 + 2.0 * t)
        + (10.0 + 2.0 * t) * (15.0 + 2.0 * t) * (10.0 + 2.0 * t)
        + (10.0 - 2.0 * t) * (2.0 + 2.0 * t).powi(2);
    assert!((w.volume - want).abs() < 1e-9 * want && w.bound == 0.0, "{} vs {want}", w.volume);
    let r = common::decant(&["vessel", "info", path.to_str().unwrap()], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let info: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(info["thickness"], t);
    assert!((info["outer_volume"].as_f64().unwrap() - want).abs() < 1e-9 * want);
    // The tray's cells meet the head space's grown floor and each other at the dividers'
    // tops: three grown parts overlap there, and the count states how far it can be off.
    let mut tray: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(common::vessels_dir().join("compound/ice_tray.json")).unwrap())
            .unwrap();
    tray["thickness"] = t.into();
    let path = common::scratch("tray_walls.json", &tray.to_string());
    let w =
        decant::vessel::file::load_compound(&path).unwrap().unwrap().vessel.compound().unwrap().walls.clone().unwrap();
    let s1: f64 = w.grown.iter().map(|h| h.volume).sum();
    assert!(w.bound > 0.0 && w.bound < 0.01 * s1, "bound {}", w.bound);
}

#[test]
fn a_compound_containers_upheld_surface_has_the_dipped_vessel_cut_out() {
    // The 4 × 4 box at rest in one side of the communicating vessels: the drawn surface is both
    // boxes' 10 × 10 sections less the box's 4 × 4 (the level is above the pipe): 184 cm², the
    // denominator of the level's closed form.
    let s = scratch_session("dip_into_compound_drawn.json", BOX_INTO_PAIR);
    let record = decant::Record::to(decant::logging::Sink::Memory, vec!["test".into()]);
    let mut run = decant::Prepared::new(&s, &decant::Setup::frames(s.frames), Some(&record)).unwrap();
    run.run(&mut []).unwrap();
    let log = decant::logging::readback::Logged::from_messages(run.recorder.unwrap().take()).unwrap();
    let area = |(p, t): &decant::logging::readback::Mesh| -> f64 {
        let x = |i: u32| glam::Vec3::from_array(p[i as usize]).as_dvec3();
        t.iter().map(|t| (x(t[1]) - x(t[0])).cross(x(t[2]) - x(t[0])).length() / 2.0).sum()
    };
    let meshes = &log.meshes["world/vessels/pair/surface/0"];
    let last = area(meshes.values().next_back().unwrap());
    assert!((last - 184.0).abs() < 1e-3, "drawn surface {last} cm²");
    let before = area(meshes.values().next().unwrap());
    assert!((before - 200.0).abs() < 1e-3, "before the box is dipped: {before} cm²");
}

#[test]
fn an_upheld_body_holds_its_liquid_on_every_frame_though_drops_land_after_the_solve() {
    // A dipper stands in one cell of the tray, its mouth above the surface; a faucet just above
    // the surface (inside the tray) drops particles that are caught within the step they are
    // emitted, after the uphold solve. The upheld surface h must hold the body on every frame:
    // the tray's boxes below h (six cells of 48 cc under a head space of 13.5 × 9 cm, from
    // file y = 3) less the dipper's outer solid below h.
    let s = scratch_session(
        "late_catches.json",
        r#"{ "frame_rate": 24, "frames": 120, "vessels": [
              { "id": "tray", "shape": "VESSELS/compound/ice_tray.json", "volume": 300.15, "pose": { "center": [0, 10, 0] } },
              { "id": "dipper", "shape": "VESSELS/stability/dipper.json", "pose": { "center": [-4.25, 10.4, -2] } } ],
            "faucets": [ { "id": "tap", "position": [0.25, 11.6, -2], "velocity": [0, 0, 0], "rate_cc_per_s": 20 } ] }"#,
    );
    let mut w = World::new(&s, Options::default());
    let cy = s.vessels[0].vessel.center.y;
    let mut checked = 0;
    run_conserving(&mut w, |w| {
        let (tray, dipper) = (&w.vessels[0], &w.vessels[1]);
        let Some((b, h)) = tray.upheld else { return };
        let body = &tray.bodies[b];
        assert!(body.parts.contains(&1), "the upheld body is the dipper's: {:?}", tray.bodies);
        let y = h + cy; // file y of the surface
        assert!((3.0..=4.0).contains(&y), "above the dividers: y = {y}");
        let tray_below = 6.0 * 48.0 + 13.5 * 9.0 * (y - 3.0);
        let dip = w.view(1).exact().outer_volume_and_area_unclamped(tray.pose.center.y + h - dipper.pose.center.y).0;
        let err = tray_below - dip - body.volume;
        assert!(err.abs() <= 1e-9 * body.volume, "frame {}: the surface holds {err:e} cc more than the body", w.frame);
        checked += 1;
    });
    assert_eq!(checked, s.frames as usize, "upheld on every frame");
}

/// A compound vessel's bodies' surfaces are cut on the drawing thread from what was taken of the
/// world at their frame ([`decant::surface::BodySheets`]): cut after the run has moved on, they
/// are what cutting each part's section at the body's level in place, with the dipped vessels'
/// sections taken out of the upheld body's ([`decant::surface::holes_in`]), gives at that frame.
#[test]
fn the_bodies_surfaces_cut_later_are_those_cut_in_place_at_their_frame() {
    use decant::surface::{BodySurface, bodies, holes_in, triangulate};
    use decant::vessel::functions::hull_section;
    // Each body's surface and how many holes it has.
    let in_place = |w: &World, j: usize| -> Vec<Option<(BodySurface, usize)>> {
        let (st, c) = (&w.vessels[j], w.session.vessels[j].vessel.compound().unwrap());
        let up = w.view(j).up();
        (0..st.bodies.len())
            .map(|k| {
                let upheld = st.upheld.filter(|u| u.0 == k).map(|u| u.1);
                let level = upheld.unwrap_or(st.bodies[k].level);
                let sections: Vec<Vec<DVec3>> = st.bodies[k]
                    .parts
                    .iter()
                    .map(|&p| hull_section(&c.parts[p], up, level))
                    .filter(|s| s.len() >= 3)
                    .collect();
                if sections.is_empty() {
                    return None;
                }
                let holes: Vec<Vec<Vec<DVec3>>> =
                    sections.iter().map(|r| upheld.map_or_else(Vec::new, |h| holes_in(w, j, h, r))).collect();
                let (mut positions, mut triangles) = (Vec::new(), Vec::new());
                for (ring, holes) in sections.iter().zip(&holes) {
                    let first = positions.len() as u32;
                    let (p, t) = triangulate(ring, holes, up);
                    positions.extend(p);
                    triangles.extend(t.iter().map(|t| t.map(|i| i + first)));
                }
                let cut = holes.iter().map(Vec::len).sum();
                let rings = sections.into_iter().chain(holes.into_iter().flatten()).collect();
                Some((BodySurface { rings, positions, triangles }, cut))
            })
            .collect()
    };
    let mut sessions: Vec<Session> =
        ["tray_fill.json", "bottle_dip.json", "bottle_pour.json", "communicating.json"].map(shipped_session).into();
    sessions.push(scratch_session("dip_into_compound_cut_later.json", BOX_INTO_PAIR));
    let (mut checked, mut with_holes) = (0, 0);
    for s in &sessions {
        let mut w = World::new(s, Options::default());
        let mut taken = Vec::new();
        while w.frame < s.frames {
            w.step();
            for j in (0..s.vessels.len()).filter(|&j| s.vessels[j].vessel.is_compound()) {
                taken.push((w.frame, j, bodies(&w, j), in_place(&w, j)));
            }
        }
        for (frame, j, sheets, want) in taken {
            let got = sheets.surfaces(s.vessels[j].vessel.compound().unwrap(), |k| &s.vessels[k].vessel);
            with_holes += want.iter().flatten().filter(|b| b.1 > 0).count();
            let want: Vec<Option<BodySurface>> = want.into_iter().map(|b| b.map(|b| b.0)).collect();
            assert_eq!(got, want, "{} frame {frame}, vessel {}", s.name, s.vessels[j].id);
            checked += got.iter().flatten().count();
        }
    }
    assert!(checked > 1000, "{checked} body surfaces");
    assert!(with_holes > 0, "no surface had a dipped vessel cut out");
}
