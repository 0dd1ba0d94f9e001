//! The held liquid drawn as a solid (`world/vessels/{id}/liquid`): its volume, computed from the
//! mesh alone by the divergence theorem, against the volume the simulation holds.

use crate::common::{mesh_volume, recordings_dir, shipped_sessions};

use decant::logging::readback::Logged;
use decant::logging::{Sink, readback::STATIC};
use decant::session::file;
use decant::{Prepared, Record, Setup, prepare};

#[test]
fn the_liquid_solid_holds_the_held_volume_on_every_frame_of_every_session() {
    for s in shipped_sessions() {
        let mut run = prepare(&s, &Setup::frames(s.frames)).unwrap();
        let w = &mut run.world;
        for _ in 0..=s.frames {
            for j in 0..s.vessels.len() {
                let st = &w.vessels[j];
                let bodies = decant::surface::liquid(w, j);
                if st.volume <= 0.0 {
                    assert!(
                        bodies.is_empty(),
                        "{} frame {}: {} holds nothing but is drawn",
                        s.name,
                        w.frame,
                        s.vessels[j].id
                    );
                    continue;
                }
                let held: Vec<f64> = if st.bodies.is_empty() {
                    // A table run's level is the table's: its solid holds the exact volume there.
                    // Above Vm by less than a particle (waiting to spill as a whole one), the
                    // solid is the cavity up to F.
                    let vm = w.view(j).exact().max_volume();
                    let dipped = w.vessels.iter().any(|o| o.dipped_into == Some(j));
                    match w.view(j).table() {
                        Some(_) => vec![w.view(j).exact().volume(st.height) - st.displaced],
                        // A weir's head: the cavity up to it, the held volume to the fraction of
                        // a particle its outflow carries.
                        None if st.head > 0.0 => {
                            let at = w.view(j).exact();
                            let solid = at.volume_and_area_unclamped(st.height + st.head).0 - st.displaced;
                            assert!(
                                (st.volume - solid).abs() < 1.0 / s.exchange_rate,
                                "{} frame {}: the head holds {solid} cc, the vessel {} cc",
                                s.name,
                                w.frame,
                                st.volume
                            );
                            vec![solid]
                        }
                        None if !dipped && st.volume > vm => {
                            assert!(
                                st.volume - vm < 1.0 / s.exchange_rate,
                                "{}: more than a particle above Vm",
                                s.name
                            );
                            vec![vm]
                        }
                        None => vec![st.volume],
                    }
                } else {
                    st.bodies.iter().map(|b| b.volume).collect()
                };
                assert_eq!(bodies.len(), held.len(), "{} frame {}: one solid per body", s.name, w.frame);
                for (b, h) in bodies.iter().zip(&held) {
                    let v = b.volume();
                    assert!(
                        (v - h).abs() <= 1e-9 * h.max(1e-3),
                        "{} frame {} vessel {}: the solid holds {v} cc, the vessel {h} cc",
                        s.name,
                        w.frame,
                        s.vessels[j].id
                    );
                }
            }
            w.step();
        }
    }
}

/// Run `session` as `decant run` does into a memory sink and decode what was logged.
fn record(name: &str) -> (decant::session::Session, Logged) {
    let s = file::load(&recordings_dir().join(name)).unwrap();
    let log = record_session(&s);
    (s, log)
}

fn record_session(s: &decant::session::Session) -> Logged {
    let record = Record::to(Sink::Memory, vec!["test".into()]);
    let mut run = Prepared::new(s, &Setup::frames(s.frames), Some(&record)).unwrap();
    run.run(&mut []).unwrap();
    Logged::from_messages(run.recorder.unwrap().take()).unwrap()
}

#[test]
fn the_logged_liquid_exists_exactly_while_a_vessel_holds_liquid_and_holds_its_volume() {
    // A convex vessel catching and spilling, a container with a vessel dipped in, a compound
    // vessel's bodies, a compound vessel dipped; and a hundred cups filling and tilting, whose
    // solids and surfaces fall due at the same frames (more than a message of the drawing
    // thread's queue holds).
    let cup = crate::common::vessels_dir().join("cylinder_cup.json");
    let mut cases: Vec<(String, decant::session::Session, Logged)> =
        ["catch_hold_spill.json", "skim.json", "tray_fill.json", "bottle_dip.json"]
            .into_iter()
            .map(|name| {
                let (s, log) = record(name);
                (name.to_string(), s, log)
            })
            .collect();
    let grid =
        crate::common::scratch_session("grid_100.json", &decant::bench::grid_json(&cup, 100).unwrap().to_string());
    let log = record_session(&grid);
    cases.push(("grid_100".into(), grid, log));
    for (name, s, log) in cases {
        for sv in &s.vessels {
            let compound = sv.vessel.is_compound();
            let volume = log.series(&format!("plots/vessels/{}/volume", sv.id)).unwrap();
            // (entity, held volume per frame) per body.
            let bodies: Vec<(String, std::collections::BTreeMap<i64, f64>)> = if compound {
                (0..16)
                    .filter_map(|k| {
                        let v = log.series(&format!("plots/vessels/{}/bodies/{k}/volume", sv.id))?;
                        Some((format!("world/vessels/{}/liquid/{k}", sv.id), v.clone()))
                    })
                    .collect()
            } else {
                vec![(format!("world/vessels/{}/liquid", sv.id), volume.clone())]
            };
            // Above Vm by less than a particle (waiting to spill), the solid is the cavity up
            // to F (a convex vessel's Vm is plotted every frame).
            let vm = log.series(&format!("plots/vessels/{}/max_volume", sv.id));
            let expected = |f: i64, v: f64| match vm.and_then(|m| m.get(&f)) {
                Some(&m) if !compound && v > m && v - m < 1.0 / s.exchange_rate => m,
                _ => v,
            };
            let mut drawn = 0;
            for (entity, held) in &bodies {
                let meshes = log.meshes.get(entity.as_str());
                let clears = log.clears.get(entity.as_str()).cloned().unwrap_or_default();
                for (&f, v) in held.iter().filter(|(f, _)| **f != STATIC) {
                    let v = &expected(f, *v);
                    let mesh = meshes.and_then(|m| m.range(..=f).next_back());
                    let cleared = clears.iter().filter(|&&c| c <= f).max();
                    let shown = mesh.filter(|(mf, _)| cleared.is_none_or(|c| c < *mf));
                    if *v > 0.0 {
                        let (mf, (p, t)) =
                            shown.unwrap_or_else(|| panic!("{name} {entity} frame {f}: holds {v} cc, no solid"));
                        let mv = mesh_volume(p, t);
                        if *mf == f {
                            // Drawn at this frame: its volume is the held volume (f32 vertices).
                            assert!((mv - v).abs() <= 2e-5 * v.max(1.0), "{name} {entity} frame {f}: {mv} vs {v}");
                            drawn += 1;
                        } else {
                            // Drawn earlier: within the redraw step of the capacity.
                            let step = 0.04 * sv.vessel.capacity();
                            assert!(
                                (mv - v).abs() <= step + 2e-5 * v.max(1.0),
                                "{name} {entity} frame {f}: stale {mv} vs {v}"
                            );
                        }
                    } else {
                        assert!(shown.is_none(), "{name} {entity} frame {f}: empty but a solid is shown");
                    }
                }
            }
            let held_ever = volume.values().any(|v| *v > 0.0);
            assert_eq!(drawn > 0, held_ever, "{name} {}: drawn while it held liquid", sv.id);
            // The last frame shows the held volume itself.
            let last = *volume.keys().max().unwrap();
            for (entity, held) in &bodies {
                if let (Some(v), Some(m)) = (held.get(&last), log.meshes.get(entity.as_str()))
                    && *v > 0.0
                {
                    let (_, (p, t)) = m.range(..=last).next_back().unwrap();
                    let v = expected(last, *v);
                    assert!((mesh_volume(p, t) - v).abs() <= 2e-5 * v.max(1.0), "{name} {entity}: last frame");
                }
            }
        }
    }
}

#[test]
fn no_liquid_body_leaves_the_solids_out() {
    let s = file::load(&recordings_dir().join("catch_hold_spill.json")).unwrap();
    let mut record = Record::to(Sink::Memory, vec!["test".into()]);
    record.drawing.liquid_body = false;
    let mut run = Prepared::new(&s, &Setup::frames(s.frames), Some(&record)).unwrap();
    run.run(&mut []).unwrap();
    let log = Logged::from_messages(run.recorder.unwrap().take()).unwrap();
    assert!(!log.entities.iter().any(|e| e.ends_with("/liquid")), "{:?}", log.entities);
    assert!(log.entities.iter().any(|e| e == "world/vessels/cup/surface"));
}

#[test]
fn a_cube_cut_by_a_plane_holds_the_closed_form_volume() {
    let cube = crate::common::shipped("cube_30.json");
    let hull = &cube.cavity;
    let (lo, hi) = hull
        .vertices
        .iter()
        .fold((glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let side = hi - lo;
    // Upright, cut at a third of its height: a box.
    let mut b = decant::surface::Body::default();
    let level = lo.y + side.y / 3.0;
    b.add_below(hull, glam::DVec3::Y, level, |p| p, false);
    let want = side.x * side.z * side.y / 3.0;
    assert!((b.volume() - want).abs() <= 1e-12 * want, "{} vs {want}", b.volume());
    // Turned 30° about z, cut through its centre: half of it (central symmetry).
    let up = glam::DQuat::from_rotation_z(30f64.to_radians()) * glam::DVec3::Y;
    let centre = (lo + hi) / 2.0;
    let mut half = decant::surface::Body::default();
    half.add_below(hull, up, up.dot(centre), |p| p, false);
    let whole = side.x * side.y * side.z;
    assert!((half.volume() - whole / 2.0).abs() <= 1e-12 * whole, "{} vs {}", half.volume(), whole / 2.0);
    // Taken away, the same solid is a negative volume; moved, the same volume.
    let mut hollow = decant::surface::Body::default();
    hollow.add_below(hull, up, up.dot(centre), |p| p + glam::DVec3::new(3.0, -2.0, 7.0), true);
    assert!((hollow.volume() + whole / 2.0).abs() <= 1e-12 * whole);
    // Below everything: nothing; above everything: the whole cube.
    let mut none = decant::surface::Body::default();
    none.add_below(hull, up, -1e6, |p| p, false);
    assert!(none.triangles.is_empty());
    let mut all = decant::surface::Body::default();
    all.add_below(hull, up, 1e6, |p| p, false);
    assert!((all.volume() - whole).abs() <= 1e-12 * whole);
}
