//! The weir outflow (issue 28) against its closed forms, on a box whose low rim edge is level:
//! width w along that edge, tilted θ about it, so the free surface at F is the rectangle
//! w × d / cos θ (while d tan θ < H) and the flow over the edge is `k h^{3/2}`, `k = (2/3) Cd √(2g) w` (the two
//! rising side edges add `(8/15) Cd √(2g) h^{5/2} / tan θ`, under 1% here).

use crate::common::scratch;
use decant::simulation::{Options, World};
use glam::DVec3;

const W: f64 = 20.0;
const D: f64 = 20.0;
const H: f64 = 40.0;
const THETA: f64 = 60.0;
const CD: f64 = 0.6;
const G: f64 = 980.665;

/// The box as a vessel file of its own for test `tag` (tests run at once: none rewrites a file
/// another is reading), and its path.
fn box_file(tag: &str) -> std::path::PathBuf {
    let (x, z) = (W / 2.0, D / 2.0);
    let json = serde_json::json!({
        "name": "weir_box",
        "vertices": [[-x, 0, -z], [x, 0, -z], [-x, 0, z], [x, 0, z], [-x, H, -z], [x, H, -z], [-x, H, z], [x, H, z]],
        "mouth": [4, 5, 7, 6],
        "thickness": 0.0
    });
    scratch(&format!("weir_box_{tag}.json"), &json.to_string())
}

/// Test `tag`'s session of the box tilted θ (its low rim edge level) with `outflow`, `volume`
/// cc, a faucet of `rate` cc/s into the mouth, at `frame_rate`, for `seconds`.
fn session(
    tag: &str,
    outflow: serde_json::Value,
    volume: f64,
    rate: f64,
    frame_rate: f64,
    seconds: f64,
) -> decant::session::Session {
    let json = serde_json::json!({
        "name": "weir",
        "frame_rate": frame_rate,
        "frames": (seconds * frame_rate).round() as u64,
        "drain_height": -200,
        "vessels": [{ "id": "box", "shape": box_file(tag), "volume": volume, "outflow": outflow,
                      "pose": { "center": [0, 0, 0], "theta": THETA } }],
        "faucets": if rate > 0.0 {
            serde_json::json!([{ "id": "tap", "position": [0, 40, 0], "velocity": [0, 0, 0], "rate_cc_per_s": rate }])
        } else {
            serde_json::json!([])
        }
    });
    let path = scratch(&format!("weir_{tag}.json"), &json.to_string());
    decant::session::file::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A file-name tag for an outflow (`instant`, `weirdischargecoefficient06`, ...).
fn file_tag(outflow: &serde_json::Value) -> String {
    outflow.to_string().chars().filter(|c| c.is_ascii_alphanumeric()).collect()
}

fn weir() -> serde_json::Value {
    serde_json::json!({ "weir": { "discharge_coefficient": CD } })
}

fn k() -> f64 {
    2.0 / 3.0 * CD * (2.0 * G).sqrt() * W
}

/// The overflow volume at θ: the box less the wedge above the plane through the low edge,
/// w·d·H − w · d² tan θ / 2 (the plane meets the far wall d tan θ below the rim).
fn vm() -> f64 {
    W * D * H - W * D * D * THETA.to_radians().tan() / 2.0
}

fn area() -> f64 {
    W * D / THETA.to_radians().cos()
}

#[test]
fn the_box_is_what_the_closed_forms_assume() {
    let s = session("shape", weir(), 0.0, 0.0, 24.0, 0.1);
    let w = World::new(&s, Options::default());
    let view = w.view(0);
    assert!((view.max_volume() - vm()).abs() < 1e-9 * vm(), "Vm {} vs {}", view.max_volume(), vm());
    let a = view.area(view.overflow_height());
    assert!((a - area()).abs() < 1e-9 * area(), "A_F {a} vs {}", area());
}

#[test]
fn under_a_steady_inflow_the_head_is_q_over_k_to_the_two_thirds() {
    let q = 10.0;
    let s = session("steady", weir(), vm(), q, 48.0, 30.0);
    let mut w = World::new(&s, Options::default());
    let mut heads = Vec::new();
    for f in 0..s.frames {
        w.step();
        if f as f64 / 48.0 > 20.0 {
            heads.push(w.vessels[0].head);
        }
        assert!(w.conservation_error().abs() <= 1e-9 * w.supplied().max(1.0));
    }
    let mean = heads.iter().sum::<f64>() / heads.len() as f64;
    let want = (q / k()).powf(2.0 / 3.0);
    assert!((mean - want).abs() <= 0.02 * want, "steady head {mean} cm, closed form {want} cm");
    eprintln!("steady head {mean:.5} cm against (Q/k)^(2/3) = {want:.5} cm");
}

#[test]
fn after_the_inflow_stops_the_head_drains_as_the_closed_form() {
    // The closed form takes the free surface's area as A_F at every head; the box's section
    // shrinks above F as its tilted lid cuts in, w (ℓ − κ h), κ = tan θ + cot θ, so a small head
    // (0.3 cm) keeps the two within 2%, and an independent integration of
    // w (ℓ − κ h) dh/dt = −(k h^{3/2} + k_s h^{5/2}) (k_s: the two rising side edges) matches to 0.3%.
    let h0 = 0.3;
    let th = THETA.to_radians();
    let (ell, kappa) = (D / th.cos(), th.tan() + 1.0 / th.tan());
    let u0 = W * (ell * h0 - kappa * h0 * h0 / 2.0);
    let s = session("draining", weir(), vm() + u0, 0.0, 240.0, 4.0);
    let mut w = World::new(&s, Options::default());
    let want = |t: f64| (h0.powf(-0.5) + k() * t / (2.0 * area())).powf(-2.0);
    let ks = 8.0 / 15.0 * CD * (2.0 * G).sqrt() / th.tan();
    let rhs = |h: f64| -(k() * h.powf(1.5) + ks * h.powf(2.5)) / (W * (ell - kappa * h));
    let (mut h_ode, mut t_ode) = (h0, 0.0);
    let step = 1e-4;
    for f in 1..=s.frames {
        w.step();
        let t = f as f64 / 240.0;
        while t_ode < t - 1e-12 {
            let (a1, a2) = (rhs(h_ode), rhs(h_ode + 0.5 * step * rhs(h_ode)));
            let a3 = rhs(h_ode + 0.5 * step * a2);
            let a4 = rhs(h_ode + step * a3);
            h_ode += step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
            t_ode += step;
        }
        if [0.25, 0.5, 1.0, 2.0, 4.0].iter().any(|&x| (t - x).abs() < 1e-9) {
            let h = w.vessels[0].head;
            assert!((h - want(t)).abs() <= 0.02 * want(t), "t = {t} s: head {h} cm, closed form {} cm", want(t));
            assert!((h - h_ode).abs() <= 0.003 * h_ode, "t = {t} s: head {h} cm, the box's own ODE {h_ode} cm");
            eprintln!("draining, t = {t} s: head {h:.5} cm; closed form {:.5}, the box's ODE {h_ode:.5}", want(t));
        }
    }
}

#[test]
fn the_stream_reaches_out_as_a_jet_of_speed_root_two_g_h() {
    // At steady state the edge lets the stream out horizontally at √(2 g h*): a depth δ below
    // the lip it is 2 √(h* δ) out from it. Every particle 2–40 cm below the lip over the last
    // 4 s, its reach over √δ, against 2 √h*.
    let q = 10.0;
    let s = session("reach", weir(), vm(), q, 48.0, 16.0);
    let mut w = World::new(&s, Options::default());
    let v = &s.vessels[0].vessel;
    let mouth: DVec3 = v.mouth_points().iter().copied().sum::<DVec3>() / v.mouth_points().len() as f64;
    let mut ratios = Vec::new();
    for f in 0..s.frames {
        w.step();
        if (f as f64) < 12.0 * 48.0 {
            continue;
        }
        let st = &w.vessels[0];
        let lip = DVec3::from(st.overflow);
        // The low edge runs along z (the tilt's axis): out is ±x, away from the mouth's centre.
        let out = DVec3::new((lip - st.pose.to_world(mouth)).x.signum(), 0.0, 0.0);
        let p = &w.particles;
        for i in 0..p.len() {
            let depth = lip.y - p.y[i];
            // The box's own stream (source 1: after the faucet), not the faucet's.
            if p.source[i] == 1 && (2.0..40.0).contains(&depth) {
                ratios.push((DVec3::new(p.x[i], p.y[i], p.z[i]) - lip).dot(out) / depth.sqrt());
            }
        }
    }
    assert!(ratios.len() > 1000, "{} particle positions", ratios.len());
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let want = 2.0 * (q / k()).powf(1.0 / 3.0);
    assert!((mean - want).abs() <= 0.2 * want, "mean reach / √depth {mean} cm^½, closed form {want}");
    eprintln!("reach / √depth: {mean:.4} cm^½ against 2 √h* = {want:.4} ({} positions)", ratios.len());
}

#[test]
fn a_very_large_discharge_coefficient_is_the_instant_spill() {
    // A cylinder cup tilted while a faucet fills it: the weir with Cd = 10 holds back only a thin
    // head, and the held volume follows the instant model's to within that head's volume.
    let cup = crate::common::vessels_dir().join("cylinder_cup.json");
    let run = |outflow: serde_json::Value| {
        let json = serde_json::json!({
            "name": "limit", "frame_rate": 24, "frames": 192,
            "vessels": [{ "id": "cup", "shape": cup, "volume": "full", "outflow": outflow,
                "pose": [{ "t": 0, "center": [0, 10, 0] }, { "t": 8, "center": [0, 10, 0], "theta": 80 }] }],
            "faucets": [{ "id": "tap", "position": [0, 30, 0], "velocity": [0, 0, 0], "rate_cc_per_s": 20 }]
        });
        let path = scratch(&format!("limit_{}.json", file_tag(&outflow)), &json.to_string());
        let s = decant::session::file::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut w = World::new(&s, Options::default());
        (0..s.frames)
            .map(|_| {
                w.step();
                (w.vessels[0].volume, w.vessels[0].head * w.view(0).area(w.view(0).overflow_height()))
            })
            .collect::<Vec<_>>()
    };
    let instant = run(serde_json::json!("instant"));
    let gap = |a: &[(f64, f64)]| a.iter().zip(&instant).map(|(x, y)| (x.0 - y.0).abs()).fold(0.0, f64::max);
    let gaps: Vec<f64> = [0.6, 60.0, 6e3, 6e5]
        .iter()
        .map(|&cd| gap(&run(serde_json::json!({ "weir": { "discharge_coefficient": cd } }))))
        .collect();
    assert!(gaps.windows(2).all(|g| g[1] < 0.5 * g[0]), "off the instant spill at Cd 0.6, 60, 6e3, 6e5: {gaps:?} cc");
    assert!(gaps[3] < 1.0, "{gaps:?}");
}

/// The side-by-side run: a cylinder cup (radius 3.5 cm, 10 cm tall) holding 250 cc,
/// tilted from 0° to 90° over 2 s about its low rim point, then held. `outflow` its outflow;
/// the held volume at 40°, 68°, 90° and a second later.
fn tilted_cup(outflow: serde_json::Value) -> [f64; 4] {
    let cup = serde_json::json!({ "name": "sph_cup", "generate": { "cylinder": { "radius": 3.5, "height": 10.0, "segments": 48 } }, "thickness": 0.0 });
    let cup = scratch("sph_cup.json", &cup.to_string());
    // C is the enclosing sphere's centre, 5 cm up the axis; the low rim point P = (−3.5, 5, 0)
    // from it stays put: C(θ) = P − R_z(θ) p.
    let (pivot, p) = (DVec3::new(-3.5, 15.0, 0.0), DVec3::new(-3.5, 5.0, 0.0));
    let mut keys = Vec::new();
    for k in 0..=72 {
        let th = (k as f64 * 1.25).to_radians();
        let rp = DVec3::new(p.x * th.cos() - p.y * th.sin(), p.x * th.sin() + p.y * th.cos(), 0.0);
        let c = pivot - rp;
        keys.push(
            serde_json::json!({ "t": k as f64 * 2.0 / 72.0, "center": [c.x, c.y, c.z], "theta": th.to_degrees() }),
        );
    }
    let last = keys.last().unwrap().clone();
    let mut held = last.clone();
    held["t"] = serde_json::json!(3.5);
    keys.push(held);
    let json = serde_json::json!({
        "name": "sph_cup", "frame_rate": 120, "frames": 420, "drain_height": -100,
        "vessels": [{ "id": "cup", "shape": cup, "volume": 250, "outflow": outflow.clone(), "pose": keys }]
    });
    let path = scratch(&format!("sph_cup_{}.json", file_tag(&outflow)), &json.to_string());
    let s = decant::session::file::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut w = World::new(&s, Options::default());
    let mut out = [0.0; 4];
    for f in 1..=s.frames {
        w.step();
        let t = f as f64 / 120.0;
        for (k, at) in [40.0 / 45.0, 68.0 / 45.0, 2.0, 3.0].iter().enumerate() {
            if (t - at).abs() < 0.5 / 120.0 {
                out[k] = w.vessels[0].volume;
            }
        }
        assert!(w.conservation_error().abs() < 1e-9 * 250.0);
    }
    out
}

#[test]
fn the_weir_lags_the_tilt_and_runs_on_after_it_as_liquid_does() {
    // SPH (DFSPH, 0.1 cc particles) held 199 cc at 68° and 91 cc at 90°, and drained within
    // the next second; the instant spill 102 cc and nothing.
    let instant = tilted_cup(serde_json::json!("instant"));
    let weir = tilted_cup(weir());
    eprintln!("held at 40°, 68°, 90°, 1 s later: instant {instant:.1?} cc, weir {weir:.1?} cc");
    assert!(instant[2] < 1.0 && instant[3] < 1.0, "{instant:?}");
    // The pour lags the tilt: more is held at 68° and at 90°, and it runs on after the hand stops.
    assert!(weir[1] > instant[1] + 20.0 && weir[2] > 20.0, "{weir:?} vs {instant:?}");
    assert!(weir[3] < 0.25 * weir[2], "the after-flow: {weir:?}");
}

/// The recording draws the wetted rim (`world/vessels/{id}/wetted`) while a head stands, on the
/// mouth: every point on the mouth's plane (it was drawn only for compound vessels, never for a
/// convex one).
#[test]
fn the_recording_draws_the_wetted_rim_on_the_mouth_while_a_head_stands() {
    use decant::logging::{Sink, readback::Logged};
    let s = decant::session::file::load(&crate::common::recordings_dir().join("weir_pour.json")).unwrap();
    let record = decant::Record::to(Sink::Memory, vec!["test".into()]);
    let mut run = decant::Prepared::new(&s, &decant::Setup::frames(s.frames), Some(&record)).unwrap();
    run.run(&mut []).unwrap();
    let log = Logged::from_messages(run.recorder.unwrap().take()).unwrap();
    let head = log.series("plots/vessels/jug/head").unwrap();
    let wetted = log.strips.get("world/vessels/jug/wetted").expect("the wetted rim is logged");
    let v = &s.vessels[0].vessel;
    let (n, offset) = (v.mouth_normal, v.mouth_offset());
    for (frame, strips) in wetted {
        assert!(head[frame] > 0.0, "frame {frame}: a wetted rim without a head");
        for p in strips.iter().flatten() {
            let d = n.dot(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)) - offset;
            assert!(d.abs() < 1e-4, "frame {frame}: {p:?} is {d} cm off the mouth's plane");
        }
    }
    let standing = head.values().filter(|&&h| h > 0.0).count();
    assert!(
        wetted.len() > 3 && wetted.len() <= standing,
        "{} rims drawn over {standing} frames with a head",
        wetted.len()
    );
}
