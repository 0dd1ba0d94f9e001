//! The cases of the stability suite, in the order. Each states what it expects; the
//! sessions are in `recordings/stability/`, the vessels they add in `vessels/stability/`.

use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::{Case, Ctx, Outcome, SessionRun};
use crate::error::Error;
use crate::interaction::uphold::{self, Ending};
use crate::logging::CaseLog;
use crate::session::Session;
use crate::simulation::{Event, Options};
use crate::tables::{Method, VesselTables, View};
use crate::tilt::{self, Tilt};
use crate::vessel::Vessel;

pub(super) fn all() -> Vec<Case> {
    vec![
        Case {
            name: "empty_and_full",
            stresses: "V = 0 and V = Vm exactly",
            expected: "the full cup keeps exactly Vm and spills nothing; no uphold solve runs for the empty tank though a bowl is lowered into it",
            run: empty_and_full,
        },
        Case {
            name: "overfull_start",
            stresses: "an initial volume above Vm",
            expected: "the 50 cc excess spills in the first frame (500 particles) and nothing else changes",
            run: overfull_start,
        },
        Case {
            name: "inverted",
            stresses: "a vessel upside down (φ = 180°): Vm = 0 and every mouth vertex ties for F",
            expected: "Vm = 0, everything spills in the first frame, F is the first mouth vertex (the tie rule) in every run",
            run: inverted,
        },
        Case {
            name: "poles_and_seam",
            stresses: "tilting continuously through θ = ±90° and φ across ±180°",
            expected: "v, h and F_y change no faster than their Lipschitz bounds allow, exactly and in every table; no jump at the pole or the seam",
            run: poles_and_seam,
        },
        Case {
            name: "flat_bottom_and_rim",
            stresses: "an upright vessel with a horizontal bottom and rim: A jumps at the bottom, A = 0 at the top",
            expected: "v, A and h finite and consistent at and around both ends; filling it to overflow keeps every number finite",
            run: flat_bottom_and_rim,
        },
        Case {
            name: "stiff_uphold",
            stresses: "a dipped box filling 99.9% of its container's cross-section",
            expected: "Newton converges in ≤ 10 iterations to the closed-form level; the fixed-point method's iterations and true error are reported",
            run: stiff_uphold,
        },
        Case {
            name: "level_reaches_mouth",
            stresses: "the upheld level reaching the dipped bowl's rim (the switch to flow-in)",
            expected: "free → upheld → flooded once each while it is pushed down, no cycling, volume conserved",
            run: level_reaches_mouth,
        },
        Case {
            name: "through_bottom_and_too_big",
            stresses: "a bowl pushed through the tank's bottom; a box larger than its container",
            expected: "both reported as cuts-through events; no divergence, the liquid below undisturbed by what cannot enter it",
            run: through_bottom_and_too_big,
        },
        Case {
            name: "several_dipped",
            stresses: "three vessels dipped into one tank at once",
            expected: "one solve for all three, converged in ≤ 10 iterations; the level satisfies Eq. 10 when checked independently",
            run: several_dipped,
        },
        Case {
            name: "timestep",
            stresses: "dt = 1 s and dt = 1/1000 s on the same motion",
            expected: "the same particles caught at every time step (no tunnelling through the mouth), volume conserved",
            run: timestep,
        },
        Case {
            name: "fast_vessel",
            stresses: "a cup shaken, rocked and spun fast under a stream",
            expected: "catches within 5% of a run at a 100× finer time step, volume conserved",
            run: fast_vessel,
        },
        Case {
            name: "million_particles",
            stresses: "more than 10⁶ particles in flight",
            expected: "volume conserved to 1e-9 of the supply, every position finite",
            run: million_particles,
        },
        Case {
            name: "scale",
            stresses: "the paper scene at 1/1000 and 1000× size",
            expected: "the same particle counts in every frame and volumes × λ³ to 1e-9",
            run: scale,
        },
        Case {
            name: "plate_and_needle",
            stresses: "a 1 : 100 flat tray and a 1 : 100 needle lying nearly level",
            expected: "v(h(V)) = V to 1e-9 of Vm, h monotone, everything finite; pouring onto the tray conserves volume",
            run: plate_and_needle,
        },
        Case {
            name: "nothing_to_do",
            stresses: "a faucet with rate 0, and a session of 0 frames",
            expected: "nothing emitted, no particle stream; 0 frames leave the state and the recording valid",
            run: nothing_to_do,
        },
        Case {
            name: "plane_through_features",
            stresses: "a level plane exactly through a vertex, an edge and a face of the 30 cm cube",
            expected: "v equals the closed forms there (0, 30d², (√3/2)d³, 900d), finite and continuous on both sides",
            run: plane_through_features,
        },
        Case {
            name: "body_split_and_merge",
            stresses: "a full compound tray tilted to 20° and back, then refilled: its body split by a tilt and re-merged",
            expected: "the body splits on the way (the high cells keep what their rims hold), the bodies merge again when the refill rises over the rims; one body at the end, full; volume conserved; a second run identical",
            run: body_split_and_merge,
        },
        Case {
            name: "pocket_at_saddle",
            stresses: "a box filled exactly to the saddle of a pipe near its top, then 10 cc more",
            expected: "at the saddle nothing passes (one body, level exactly the pipe's floor); the 10 cc more run over it into the far box, and the first box keeps exactly 800 cc",
            run: pocket_at_saddle,
        },
        Case {
            name: "pocket_left_behind",
            stresses: "a dipper filled by flow-in in one cell of a tray filled 1 mm over its dividers, then lifted out slowly, or pulled out in one frame: the surface falls below the dividers",
            expected: "the other five cells stay full to the dividers (48 cc each, the closed form) as bodies of their own, the dipped cell keeps the rest; the same end whether lifted or pulled; volume conserved",
            run: pocket_left_behind,
        },
        Case {
            name: "compound_tables",
            stresses: "the tray tilted, split and refilled (body_split_and_merge) with its per-part hull tables: upright every cell has level faces and answers exactly, tilted the tables answer, so the run switches between the two",
            expected: "on every frame each body holds, at the level the tables gave it, the exact parts' volume there to within the stated bound (at most one particle); the tables answer on the tilted frames; the body splits and merges as exact; one full body at the end; volume conserved",
            run: compound_tables,
        },
        Case {
            name: "zero_volume_part",
            stresses: "a compound vessel with a part of no volume; one with a part of 0.004 cc (an opening in a wall 0.001 cm thick)",
            expected: "the flat part is refused, naming parts[1].vertices and the fix; through the thin one both boxes fill to one level (the closed form)",
            run: zero_volume_part,
        },
    ]
}

/// Vessel `j`'s bodies at every frame of `run`.
fn bodies_of(run: &SessionRun, j: usize) -> impl Iterator<Item = &Vec<crate::vessel::pockets::Body>> {
    run.bodies.iter().map(move |f| &f[j])
}

fn body_split_and_merge(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("split_merge")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let splits = events(&run, |e| matches!(e, Event::BodySplits { .. }));
    let merges = events(&run, |e| matches!(e, Event::BodiesMerge { .. }));
    let refill = (6.0 * s.frame_rate) as usize;
    let merged_late = run.events.iter().skip(refill).flatten().any(|e| matches!(e, Event::BodiesMerge { .. }));
    let most = bodies_of(&run, 0).map(Vec::len).max().unwrap_or(0);
    o.figure("most_bodies", most as f64);
    o.check(
        "the body splits on the tilt (several bodies at once)",
        splits >= 1 && most >= 2,
        format!("{splits} split events, at most {most} bodies"),
    );
    o.check("the refill merges them again", merged_late, format!("{merges} merge events in all"));
    let end = bodies_of(&run, 0).last().cloned().unwrap_or_default();
    let full = s.vessels[0].vessel.capacity();
    let held = run.states.last().map_or(0.0, |f| f[0].0);
    o.check(
        "one body at the end, the tray full again",
        end.len() == 1 && (held - full).abs() <= 1e-9 * full,
        format!("{} bodies holding {held} cc of {full}", end.len()),
    );
    let again = super::run_session(&s, &super::exact(s.frames, Options::default()), None, o)?;
    o.check("a second run is identical", again.hash == run.hash, format!("{:016x} vs {:016x}", run.hash, again.hash));
    conserved(o, &run, supplied(&s));
    Ok(())
}

fn pocket_at_saddle(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("pocket_at_saddle")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let cy = s.vessels[0].vessel.center.y;
    // Before the faucet opens (t < 1 s): one body in the first box, its level the pipe's floor.
    let first = bodies_of(&run, 0).next().cloned().unwrap_or_default();
    o.check(
        "at the saddle nothing passes: one body in the first box, at y = 8",
        first.len() == 1 && first[0].parts == vec![0] && (first[0].level + cy - 8.0).abs() <= 1e-12 * 10.0,
        format!("{first:?}"),
    );
    let end = bodies_of(&run, 0).last().cloned().unwrap_or_default();
    let caught = run.totals.caught as f64 / s.exchange_rate;
    let near = end.iter().find(|b| b.parts.contains(&0));
    let far = end.iter().find(|b| b.parts == vec![2]);
    o.check(
        "what comes on runs over the saddle into the far box; the first keeps 800 cc at y = 8",
        near.is_some_and(|b| (b.volume - 800.0).abs() <= 1e-9 * 800.0 && (b.level + cy - 8.0).abs() <= 1e-9)
            && far.is_some_and(|b| (b.volume - caught).abs() <= 1e-9 && (b.level + cy - caught / 100.0).abs() <= 1e-9),
        format!("{caught} cc caught; bodies {end:?}"),
    );
    conserved(o, &run, supplied(&s));
    Ok(())
}

fn pocket_left_behind(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    for name in ["cell_drain", "cell_yank"] {
        let s = ctx.session(name)?;
        let (tray, dipper) = (index(&s, "tray")?, index(&s, "dipper")?);
        let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
        let c = s.vessels[tray]
            .vessel
            .compound()
            .ok_or_else(|| Error::Other(format!("{name}: the tray is not a compound vessel")))?;
        let cy = s.vessels[tray].vessel.center.y;
        let flowed = run.events.iter().flatten().any(|e| matches!(e, Event::FlowIn { .. }));
        let (held, caught) = run.states.last().map_or((0.0, 0.0), |f| (f[tray].0, f[dipper].0));
        o.check(
            &format!("{name}: the dipper fills through its mouth"),
            flowed && caught > 0.9 * s.vessels[dipper].vessel.capacity(),
            format!("{caught} cc in the dipper"),
        );
        // The cell the dipper stood in (its centre while held, in the tray's frame).
        let kept = c.part_at(s.vessels[dipper].track.at(4.0).center - s.vessels[tray].track.at(0.0).center);
        let end = bodies_of(&run, tray).last().cloned().unwrap_or_default();
        // Each of the other cells is a 4 × 3 × 4 cm box: full to its rim (file y = 3), 48 cc.
        let full_cells = end.iter().filter(|b| {
            b.parts.len() == 1
                && b.parts[0] != kept
                && (b.volume - 48.0).abs() <= 1e-9 * 48.0
                && (b.level + cy - 3.0).abs() <= 1e-9
        });
        let rest = end.iter().find(|b| b.parts == vec![kept]);
        o.check(
            &format!("{name}: five cells stay full to the dividers, the dipped cell keeps the rest"),
            full_cells.count() == 5
                && end.len() == 6
                && rest.is_some_and(|b| {
                    // A 4 × 4 cm cell: its level is its volume over 16 cm² above its floor (y = 0).
                    (b.volume - (held - 240.0)).abs() <= 1e-9 * held && (b.level + cy - b.volume / 16.0).abs() <= 1e-9
                }),
            format!("the dipper stood in part {kept}; the tray holds {held} cc in {end:?}"),
        );
        conserved(o, &run, supplied(&s));
    }
    Ok(())
}

fn compound_tables(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    use crate::plan::choice::{self, Choice};
    use crate::vessel::pockets::PartTable;
    let s = ctx.session("split_merge")?;
    let steps = crate::tables::Steps { dtheta: 1.0, dphi: 1.0, dh: 1.0 };
    let choice = Choice::Forced(Method::HullLut, Some(steps));
    let functions = choice::choose(&s, &choice, s.frames);
    let tables = choice::build(&s, &functions).map_err(|e| Error::Other(e.to_string()))?;
    let t = tables[0].clone().ok_or_else(|| Error::Other("the tray's tables were not built".into()))?;
    let (lut, bound) = (t.parts.clone().expect("per-part tables"), t.cavity.error_bound().unwrap_or(f64::NAN));
    let setup = crate::run::Setup { choice, ..crate::run::Setup::frames(s.frames) };
    let run = super::run_session(&s, &setup, ctx.settings.record.then_some("hull-lut per part"), o)?;
    o.absorb(&run);
    o.figure("stated_bound", bound);
    let c = s.vessels[0]
        .vessel
        .compound()
        .ok_or_else(|| Error::Other("compound_tables: the tray is not a compound vessel".into()))?;
    let (mut worst, mut answered): (f64, usize) = (0.0, 0);
    for (i, bodies) in bodies_of(&run, 0).enumerate() {
        let up = tilt::up_in_vessel(s.vessels[0].track.at((i + 1) as f64 * s.dt()).rotation);
        answered += usize::from(lut.at(up).is_some());
        for b in bodies {
            let exact: f64 =
                b.parts.iter().map(|&k| crate::vessel::functions::hull_below(&c.parts[k], up, b.level).0).sum();
            worst = worst.max((b.volume - exact).abs());
        }
    }
    o.figure("worst_body_dv", worst);
    o.check(
        "each body holds the exact parts' volume at its level within the stated bound, at most one particle",
        bound <= 1.0 / s.exchange_rate && worst <= bound + 1e-9,
        format!("worst {worst:.3e} cc, stated {bound:.3e} cc"),
    );
    let upright = bodies_of(&run, 0).count() - answered;
    o.check(
        "the tables answer the tilted frames, the upright ones answer exactly",
        answered > 0 && upright > 0,
        format!("{answered} frames by the tables, {upright} exactly"),
    );
    let splits = events(&run, |e| matches!(e, Event::BodySplits { .. }));
    let merges = events(&run, |e| matches!(e, Event::BodiesMerge { .. }));
    let end = bodies_of(&run, 0).last().cloned().unwrap_or_default();
    let (full, held) = (s.vessels[0].vessel.capacity(), run.states.last().map_or(0.0, |f| f[0].0));
    o.check(
        "the body splits and merges again; one full body at the end",
        splits >= 1 && merges >= 1 && end.len() == 1 && (held - full).abs() <= 1e-9 * full,
        format!("{splits} splits, {merges} merges; {} bodies holding {held} cc of {full}", end.len()),
    );
    conserved(o, &run, supplied(&s));
    Ok(())
}

fn zero_volume_part(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let flat = crate::vessel::file::load_compound(&ctx.settings.root.join("vessels/stability/flat_part.json"));
    match flat {
        Err(e) => o.check(
            "a part of no volume is refused, naming it and the fix",
            e.location == "parts[1].vertices" && !e.fix.is_empty(),
            format!("{}: {} (fix: {})", e.location, e.problem, e.fix),
        ),
        Ok(_) => o.check("a part of no volume is refused, naming it and the fix", false, "it loaded"),
    }
    let s = ctx.session("thin_joint")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    // Two 10 × 10 boxes and a 2 × 2 opening 0.001 long: 200 L + 0.004 = V above L = 2.
    let v = run.states.last().map_or(0.0, |f| f[0].0);
    let want = (v - 0.004) / 200.0;
    let end = bodies_of(&run, 0).last().cloned().unwrap_or_default();
    o.check(
        "through the thin part both boxes stand at one level",
        end.len() == 1
            && end[0].parts == vec![0, 1, 2]
            && (end[0].level + s.vessels[0].vessel.center.y - want).abs() <= 1e-9,
        format!("{v} cc; bodies {end:?}; closed form L = {want}"),
    );
    conserved(o, &run, supplied(&s));
    Ok(())
}

fn index(s: &Session, id: &str) -> Result<usize, Error> {
    s.vessels.iter().position(|v| v.id == id).ok_or_else(|| Error::Other(format!("{}: no vessel `{id}`", s.name)))
}

fn events(run: &SessionRun, pred: impl Fn(&Event) -> bool) -> usize {
    run.events.iter().flatten().filter(|e| pred(e)).count()
}

fn conserved(o: &mut Outcome, run: &SessionRun, supplied: f64) {
    let tol = 1e-9 * supplied.max(1.0);
    o.check(
        "volume conserved (held + airborne + drained = supplied)",
        run.worst_conservation <= tol,
        format!("worst error {:.3e} cc (tolerance {tol:.1e})", run.worst_conservation),
    );
}

fn supplied(s: &Session) -> f64 {
    s.vessels.iter().map(|v| v.volume).sum::<f64>()
        + s.faucets.iter().map(|f| f.rate * (f.stop.min(1e9) - f.start).max(0.0)).sum::<f64>()
}

fn empty_and_full(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("empty_and_full")?;
    let (full, empty, bowl) = (index(&s, "full")?, index(&s, "empty")?, index(&s, "bowl")?);
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let vm = s.vessels[full].volume;
    let kept = run.states.iter().all(|f| f[full].0 == vm);
    o.check(
        "the full cup holds exactly Vm in every frame",
        kept,
        format!("Vm {vm} cc; at the end {} cc", run.states.last().map_or(vm, |f| f[full].0)),
    );
    let top = s.vessels[full].vessel.oriented(s.vessels[full].track.at(0.0).rotation).overflow_height();
    let level = run.states.last().map_or(top, |f| f[full].1);
    o.check(
        "its level is F_y",
        (level - top).abs() <= 1e-12 * s.vessels[full].vessel.radius,
        format!("{level} against {top} cm"),
    );
    o.check(
        "no particle appears (no stray spill from rounding)",
        run.totals.spilled == 0 && run.peak_airborne == 0,
        format!("{} spilled, {} in flight at most", run.totals.spilled, run.peak_airborne),
    );
    let dipped = run.regimes.iter().filter(|r| r[bowl].0.is_some()).count();
    let solves = run.upholds.iter().flatten().filter(|u| u.0 == empty).count();
    let lowered = !run.states.is_empty() && s.vessels[bowl].track.at(s.frames as f64 * s.dt()).center.y < 15.0;
    o.check(
        "no uphold solve for the empty tank while the bowl is inside it",
        solves == 0 && dipped == 0 && lowered,
        format!("{solves} solves, {dipped} frames dipped"),
    );
    o.check("conservation is exact", run.worst_conservation == 0.0, format!("{:.1e} cc", run.worst_conservation));
    ctx.compare_tables(o, &s, &run)
}

fn overfull_start(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("overfull_start")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let vm = run.max_volumes[0];
    let excess = s.vessels[0].volume - vm;
    let expect = (excess * s.exchange_rate).round() as u64;
    let first = run.spilled.first().map_or(0, |c| c[0]);
    let later: u64 = run.spilled.iter().skip(1).map(|c| c[0]).sum();
    o.figure("excess_cc", excess);
    o.check("the excess spills in the first frame", first == expect, format!("{first} particles, expected {expect}"));
    o.check(
        "the vessel then holds Vm in every frame",
        run.states.iter().all(|f| (f[0].0 - vm).abs() <= 1e-9 * vm),
        format!("Vm {vm} cc, at the end {} cc", run.states.last().map_or(0.0, |f| f[0].0)),
    );
    o.check(
        "nothing else happens: no later spill, no catch",
        later == 0 && run.totals.caught == 0,
        format!("{later} particles spilled later, {} caught", run.totals.caught),
    );
    let n = events(&run, |_| true);
    o.check("two events: spill start, then spill stop", n == 2, format!("{n} events"));
    conserved(o, &run, supplied(&s));
    ctx.compare_tables(o, &s, &run)
}

fn inverted(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("inverted")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let v = &s.vessels[0];
    let at = v.vessel.oriented(v.track.at(0.0).rotation);
    o.check("Vm = 0", at.max_volume().abs() <= 1e-12 * v.vessel.cavity.volume, format!("Vm {:e} cc", at.max_volume()));
    let all = (v.volume * s.exchange_rate).round() as u64;
    let first = run.spilled.first().map_or(0, |c| c[0]);
    o.check(
        "everything spills in the first frame",
        first == all && run.states.iter().all(|f| f[0].0.abs() <= 1e-9),
        format!("{first} of {all} particles"),
    );
    o.check(
        "F is the first mouth vertex (ties go to mouth order)",
        at.overflow_index() == 0,
        format!("vertex {}", at.overflow_index()),
    );
    let again = super::run_session(&s, &super::exact(s.frames, Options::default()), None, o)?;
    o.check("a second run is identical", again.hash == run.hash, format!("{:016x} vs {:016x}", run.hash, again.hash));
    conserved(o, &run, supplied(&s));
    Ok(())
}

/// Largest |Δf| / (L·δ) along `path` (δ: the angle between consecutive up vectors).
fn worst_rate(values: &[f64], ups: &[DVec3], lipschitz: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 1..values.len() {
        let delta = ups[k].angle_between(ups[k - 1]);
        if delta > 0.0 {
            worst = worst.max((values[k] - values[k - 1]).abs() / (lipschitz * delta));
        }
    }
    worst
}

fn poles_and_seam(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let k = if ctx.quick() { 400 } else { 4000 };
    let steps = ctx.steps().unwrap_or(crate::tables::Steps { dtheta: 2.5, dphi: 2.5, dh: 1.0 });
    let log = if ctx.settings.record {
        Some(CaseLog::new("poles_and_seam", "# v(H), h(½Vm) and F_y along tilt paths through the poles and the seam")?)
    } else {
        None
    };
    // The paper's bowl, and a jar that still holds liquid lying on its side (the bowl holds
    // nothing at θ = ±90°, where its h is not defined).
    for file in ["hemisphere_r5.json", "stability/jar.json"] {
        let v = ctx.vessel(file)?;
        let r = v.radius;
        let mut tables: Vec<(String, Option<Arc<VesselTables>>)> = vec![("exact".into(), None)];
        for m in [Method::PaperLut, Method::HullLut] {
            let t = VesselTables::build(&v, m, steps, crate::tables::TiltRange::ALL, false, 0.1)?;
            tables.push((m.name().into(), Some(Arc::new(t))));
        }
        // Through the pole θ = +90°, through θ = −90°, and across φ = ±180° at θ = 85°.
        type Path = (&'static str, fn(f64) -> DQuat, f64);
        let paths: [Path; 3] = [
            ("θ through +90°", DQuat::from_rotation_z, 90f64.to_radians()),
            ("θ through −90°", DQuat::from_rotation_z, -90f64.to_radians()),
            (
                "φ across ±180°",
                |a| DQuat::from_rotation_z(85f64.to_radians()) * DQuat::from_rotation_x(a),
                180f64.to_radians(),
            ),
        ];
        let height = -0.3 * r;
        for (pi, (label, q_of, seam)) in paths.iter().enumerate() {
            let span = 5f64.to_radians();
            let qs: Vec<DQuat> = (0..=k).map(|i| q_of(seam - span + 2.0 * span * i as f64 / k as f64)).collect();
            let ups: Vec<DVec3> = qs.iter().map(|&q| tilt::up_in_vessel(q)).collect();
            for (name, t) in &tables {
                let view = |q: DQuat| View::new(&v, q, t.as_ref());
                let half = |w: &View| 0.5 * w.max_volume();
                let vs: Vec<f64> = qs.iter().map(|&q| view(q).volume(height)).collect();
                let hs: Vec<f64> = qs
                    .iter()
                    .map(|&q| {
                        let w = view(q);
                        w.height(half(&w))
                    })
                    .collect();
                let fs: Vec<f64> = qs.iter().map(|&q| view(q).overflow_height()).collect();
                let bound = if t.is_some() { 4.0 } else { 1.0 + 1e-9 };
                let rates = [worst_rate(&vs, &ups, std::f64::consts::PI * r * r * r), worst_rate(&fs, &ups, r)];
                let tag = format!("{}_path{pi}_{name}", v.name);
                o.figure(&format!("{tag}_v_rate"), rates[0]);
                o.figure(&format!("{tag}_h_rate"), worst_rate(&hs, &ups, r));
                o.check(
                    &format!("{}, {label}, {name}: v and F_y within {bound}× their Lipschitz bounds", v.name),
                    rates.iter().all(|&x| x <= bound),
                    format!("v {:.3}, F_y {:.3} of the bound", rates[0], rates[1]),
                );
                // Straddle the pole or seam itself by ±1e-7 rad: a continuous function moves by
                // its slope × 2e-7 there; a jump shows as more than 1e-4 of the vessel's scale.
                let e = 1e-7;
                let (a, b) = (view(q_of(seam - e)), view(q_of(seam + e)));
                let dv = (a.volume(height) - b.volume(height)).abs();
                let dh = (a.height(half(&a)) - b.height(half(&b))).abs();
                let df = (a.overflow_height() - b.overflow_height()).abs();
                let jump =
                    dv <= 1e-4 * v.cavity.volume && (v.name == "hemisphere_r5" || dh <= 1e-4 * r) && df <= 1e-4 * r;
                o.check(
                    &format!("{}, {label}, {name}: no jump at the crossing", v.name),
                    jump,
                    format!("|Δv| {dv:.2e} cc, |Δh(½Vm)| {dh:.2e} cm, |ΔF_y| {df:.2e} cm across ±1e-7 rad"),
                );
                if let Some(log) = &log {
                    log.series(&format!("{}/path{pi}/{name}/v", v.name), &vs)?;
                    log.series(&format!("{}/path{pi}/{name}/h", v.name), &hs)?;
                    log.series(&format!("{}/path{pi}/{name}/F_y", v.name), &fs)?;
                }
            }
        }
    }
    if let Some(log) = log {
        o.recordings.push(log.finish()?);
    }
    Ok(())
}

/// v, A and h at and around the bottom and F of `at` (upright), through a view.
fn ends_consistent(o: &mut Outcome, label: &str, view: &View, vessel: &Vessel) {
    let at = view.exact();
    let (b, f, vm) = (at.bottom(), view.overflow_height(), view.max_volume());
    let r = vessel.radius;
    // A table answers within the bound it states; exact evaluation to rounding.
    let tol = view.table().and_then(|t| t.error_bound()).unwrap_or(0.0) + 1e-9 * vm.max(1.0);
    let mut hs: Vec<f64> = (0..=400).map(|i| b - 0.1 * r + (f - b + 0.2 * r) * i as f64 / 400.0).collect();
    hs.extend([b, b - 1e-12, b + 1e-12, f, f - 1e-12, f + 1e-12]);
    hs.sort_by(f64::total_cmp);
    let vals: Vec<(f64, f64)> = hs.iter().map(|&h| view.volume_and_area(h)).collect();
    let finite = vals.iter().all(|(v, a)| v.is_finite() && a.is_finite() && *a >= 0.0);
    let monotone = vals.windows(2).all(|w| w[1].0 >= w[0].0);
    let exact_vm = at.max_volume();
    let above = hs.iter().zip(&vals).filter(|(h, _)| **h > f).all(|(_, (v, _))| (*v - exact_vm).abs() <= tol);
    o.check(
        &format!("{label}: v, A finite, A ≥ 0, v non-decreasing"),
        finite && monotone,
        format!("{} levels", hs.len()),
    );
    o.check(
        &format!("{label}: above F, v = Vm (within {tol:.2e} cc)"),
        above,
        format!("Vm {vm} cc, exact {exact_vm} cc"),
    );
    let at_b = view.volume(b);
    o.check(&format!("{label}: v(bottom) = 0 (within {tol:.2e} cc)"), at_b.abs() <= tol, format!("{at_b:e} cc"));
    let mut worst: f64 = 0.0;
    let mut ok = true;
    let mut last = f64::NEG_INFINITY;
    for i in 0..=200 {
        let vol = vm * i as f64 / 200.0;
        let h = view.height(vol);
        ok &= h.is_finite() && h >= last - 1e-12 * r;
        last = h;
        if i > 0 && i < 200 {
            worst = worst.max((view.volume(h) - vol).abs());
        }
    }
    for (vol, guess) in
        [(0.0, Some(b)), (vm, Some(f)), (vm * 1.5, Some(f + r)), (-1.0, Some(b - r)), (0.5 * vm, Some(b))]
    {
        let hn = view.height_near(vol, guess);
        ok &= hn.height.is_finite() && hn.area.is_finite();
    }
    let (h0, hm) = (view.height(0.0), view.height(vm));
    // The paper's table brings its own F (where its interpolant reaches Vm) and its own bottom.
    let own = view.table().is_some_and(|t| t.name().starts_with("paper-lut"));
    let ends = own || ((hm - f).abs() <= 1e-9 * r && h0 <= b + 1e-9 * r);
    o.check(
        &format!(
            "{label}: h finite and monotone; v(h(V)) = V{}",
            if own { "" } else { "; h(Vm) = F_y; h(0) at the bottom" }
        ),
        ok && ends && worst <= 1e-9 * vm.max(1.0),
        format!("h(0) {h0:.6}, bottom {b:.6}, h(Vm) {hm:.6}, F_y {f:.6}; worst |v(h(V)) − V| {worst:.2e} cc"),
    );
}

/// Run the faucet session `name` into a single vessel: it must spill, no spilled particle may be
/// caught back (only faucet particles are), volume is conserved; then the tables against it.
fn spills_once(ctx: &Ctx, o: &mut Outcome, name: &str, what: &str) -> Result<(), Error> {
    let s = ctx.session(name)?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    o.check(
        &format!("{what}: it spills, and no spilled particle is caught again"),
        run.totals.spilled > 0 && run.totals.caught <= run.totals.emitted,
        format!("{} emitted, {} caught, {} spilled", run.totals.emitted, run.totals.caught, run.totals.spilled),
    );
    conserved(o, &run, supplied(&s));
    ctx.compare_tables(o, &s, &run)
}

fn flat_bottom_and_rim(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    for file in ["cylinder_cup.json", "stability/box_10.json"] {
        let v = ctx.vessel(file)?;
        let up = DQuat::IDENTITY;
        ends_consistent(o, &format!("{} exact", v.name), &View::new(&v, up, None), &v);
        let steps = ctx.steps().unwrap_or(crate::tables::Steps { dtheta: 2.5, dphi: 2.5, dh: 1.0 });
        for m in [Method::PaperLut, Method::HullLut] {
            let t = Arc::new(VesselTables::build(&v, m, steps, crate::tables::TiltRange::ALL, false, 0.1)?);
            // Slightly off upright, so the hull table answers (upright, its mouth is level: exact).
            let q = tilt::rotation(Tilt::from_degrees(0.3, 0.2), 0.0);
            let view = View::new(&v, q, Some(&t));
            ends_consistent(o, &format!("{} {}", v.name, m.name()), &view, &v);
        }
    }
    spills_once(ctx, o, "flat_fill", "filled to overflow")
}

fn stiff_uphold(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("stiff_uphold")?;
    let (c, p) = (index(&s, "container")?, index(&s, "plunger")?);
    let run = ctx.run(o, &s, s.frames, Options::default(), "newton")?;
    let solves: Vec<_> = run.upholds.iter().flatten().collect();
    let most = solves.iter().map(|u| u.1).max().unwrap_or(0);
    o.check(
        "Newton converges in ≤ 10 iterations in every frame",
        !solves.is_empty() && most <= 10 && solves.iter().all(|u| u.2 == Ending::Converged),
        format!("{} solves, {most} iterations at most", solves.len()),
    );
    // Closed form for vertical walls: V = A₂·(s − bottom₂) − A₁·(s − bottom₁) above bottom₁.
    let (a2, a1) = (100.0, 9.995f64 * 9.995);
    let volume = s.vessels[c].volume;
    let bottom2 = s.vessels[c].track.at(0.0).center.y - 5.0;
    let mut worst: f64 = 0.0;
    for (f, frame) in run.upholds.iter().enumerate() {
        for u in frame {
            let t = (f + 1) as f64 * s.dt();
            let b1 = s.vessels[p].track.at(t).center.y - 6.0;
            let level = (volume + a2 * bottom2 - a1 * b1) / (a2 - a1);
            if level > b1 {
                worst = worst.max((u.3 - level).abs());
            }
        }
    }
    o.figure("newton_worst_error_cm", worst);
    o.check("Newton's level equals the closed form", worst <= 1e-9, format!("worst |Δs| {worst:.2e} cm"));
    let fixed = super::run_session(
        &s,
        &super::exact(
            if ctx.quick() { 72 } else { s.frames },
            Options { uphold: uphold::Method::FixedPoint, ..Options::default() },
        ),
        ctx.settings.record.then_some("fixed-point"),
        o,
    )?;
    o.absorb(&fixed);
    let (mut its, mut err, mut stuck): (usize, f64, usize) = (0, 0.0, 0);
    for (a, b) in fixed.upholds.iter().zip(&run.upholds) {
        for (x, y) in a.iter().zip(b) {
            its = its.max(x.1);
            err = err.max((x.3 - y.3).abs());
            stuck += (x.2 == Ending::NotConverged) as usize;
        }
    }
    o.figure("fixed_point_iterations", its as f64);
    o.figure("fixed_point_true_error_cm", err);
    o.figure("fixed_point_not_converged", stuck as f64);
    conserved(o, &run, supplied(&s));
    Ok(())
}

/// 0: free, 1: upheld, 2: flooded.
fn regime(r: (Option<usize>, bool)) -> u8 {
    match r {
        (None, _) => 0,
        (Some(_), false) => 1,
        (Some(_), true) => 2,
    }
}

fn level_reaches_mouth(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("level_reaches_mouth")?;
    let cup = index(&s, "cup")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let push_end = (8.0 * s.frame_rate) as usize;
    let seq: Vec<u8> = run.regimes.iter().take(push_end).map(|r| regime(r[cup])).collect();
    let back = seq.windows(2).filter(|w| w[1] < w[0]).count();
    let changes = seq.windows(2).filter(|w| w[1] != w[0]).count();
    o.figure("regime_changes", changes as f64);
    o.figure("flow_in_events", events(&run, |e| matches!(e, Event::FlowIn { .. })) as f64);
    o.check(
        "free → upheld → flooded, never back while pushed down",
        back == 0 && seq.contains(&2),
        format!("{changes} changes, {back} backwards; regimes reached {:?}", {
            let mut r = seq.clone();
            r.dedup();
            r
        }),
    );
    let total = s.vessels.iter().map(|v| v.volume).sum::<f64>();
    let held = run.states.iter().map(|f| (f.iter().map(|x| x.0).sum::<f64>() - total).abs()).fold(0.0, f64::max);
    o.check("tank + cup hold the same volume in every frame", held <= 1e-9 * total, format!("worst {held:.2e} cc"));
    conserved(o, &run, supplied(&s));
    ctx.compare_tables(o, &s, &run)
}

fn through_bottom_and_too_big(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    for (name, stays) in [("through_bottom", None), ("too_big", Some("small"))] {
        let s = ctx.session(name)?;
        let run = ctx.run(o, &s, s.frames, Options::default(), name)?;
        let cuts = events(&run, |e| matches!(e, Event::CutsThrough { .. }));
        o.check(&format!("{name}: reported as a cuts-through event"), cuts >= 1, format!("{cuts} events"));
        let bad = run.upholds.iter().flatten().filter(|u| u.2 == Ending::NotConverged).count();
        o.check(&format!("{name}: every solve ends (no divergence)"), bad == 0, format!("{bad} solves not converged"));
        if let Some(id) = stays {
            let j = index(&s, id)?;
            let (v0, h0) = (s.vessels[j].volume, run.states.first().map_or(0.0, |f| f[j].1));
            let still = run.states.iter().all(|f| f[j].0 == v0 && f[j].1 == h0);
            o.check(&format!("{name}: the liquid in `{id}` is untouched"), still, format!("{v0} cc at level {h0} cm"));
        }
        conserved(o, &run, supplied(&s));
    }
    Ok(())
}

fn several_dipped(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("several_dipped")?;
    let tank = index(&s, "tank")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    let all = run.upholds.iter().flatten().filter(|u| u.0 == tank).count();
    let together = run.regimes.iter().filter(|r| r.iter().filter(|x| x.0 == Some(tank)).count() == 3).count();
    let most = run.upholds.iter().flatten().map(|u| u.1).max().unwrap_or(0);
    o.check(
        "all three dipped at once, one converged solve per frame in ≤ 10 iterations",
        together > 0 && most <= 10 && run.upholds.iter().flatten().all(|u| u.2 == Ending::Converged),
        format!("{together} frames with all three, {all} solves, {most} iterations at most"),
    );
    // Eq. 10 checked independently at the last frame: v_tank(s) − Σ v⁺ᵢ(s) = V_tank.
    let t = s.frames as f64 * s.dt();
    let surface = run.upholds.last().and_then(|f| f.first()).map(|u| u.3);
    if let Some(sy) = surface {
        let pose = |j: usize| s.vessels[j].track.at(t);
        let vt = s.vessels[tank].vessel.oriented(pose(tank).rotation).volume(sy - pose(tank).center.y);
        let displaced: f64 = (0..s.vessels.len())
            .filter(|&j| j != tank)
            .map(|j| s.vessels[j].vessel.oriented(pose(j).rotation).outer_volume(sy - pose(j).center.y))
            .sum();
        let residual = vt - displaced - s.vessels[tank].volume;
        o.check("the level satisfies Eq. 10", residual.abs() <= 1e-9 * vt, format!("residual {residual:.2e} cc"));
    } else {
        o.check("the level satisfies Eq. 10", false, "no solve at the last frame");
    }
    conserved(o, &run, supplied(&s));
    ctx.compare_tables(o, &s, &run)
}

fn with_rate(s: &Session, frame_rate: f64) -> Session {
    let mut t = s.clone();
    t.frames = (s.frames as f64 / s.frame_rate * frame_rate).round() as u64;
    t.frame_rate = frame_rate;
    t
}

fn timestep(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let base = ctx.session("timestep")?;
    let mut caught = Vec::new();
    for rate in [1.0, 24.0, 1000.0] {
        let s = with_rate(&base, rate);
        let run = ctx.run(o, &s, s.frames, Options::default(), &format!("{rate} frames/s"))?;
        let swept: u64 = run.swept.iter().flatten().sum();
        o.figure(&format!("through_the_mouth_at_{rate}_fps"), (run.totals.caught - swept) as f64);
        o.figure(&format!("swept_in_by_the_wall_at_{rate}_fps"), swept as f64);
        conserved(o, &run, supplied(&s));
        caught.push(run.totals.caught - swept);
    }
    let reference = caught[2] as f64;
    let ok = caught.iter().all(|&c| (c as f64 - reference).abs() <= (0.01 * reference).max(1.0));
    o.check(
        "the same particles caught through the mouth at dt = 1 s, 1/24 s and 1/1000 s (within 1%)",
        ok && reference > 0.0,
        format!("through the mouth {caught:?}"),
    );
    Ok(())
}

fn fast_vessel(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("fast_vessel")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "24 frames/s")?;
    let fine = with_rate(&s, s.frame_rate * 100.0);
    let reference = ctx.run(o, &fine, fine.frames, Options::default(), "2400 frames/s")?;
    let (c, r) = (run.totals.caught as f64, reference.totals.caught as f64);
    o.figure("caught", c);
    o.figure("caught_at_100x_finer_step", r);
    o.check(
        "catches within 5% of a 100× finer time step",
        (c - r).abs() <= 0.05 * r && r > 0.0,
        format!("{c} against {r}"),
    );
    conserved(o, &run, supplied(&s));
    conserved(o, &reference, supplied(&s));
    Ok(())
}

fn million_particles(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("million_particles")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "exact")?;
    o.figure("peak_airborne", run.peak_airborne as f64);
    let steps: f64 = run.airborne.iter().map(|&n| n as f64).sum();
    o.figure("ns_per_particle_step", run.ms * 1e6 / steps.max(1.0));
    o.check(
        "more than 10⁶ particles in flight at once",
        run.peak_airborne >= 1_000_000,
        format!("{} at most", run.peak_airborne),
    );
    conserved(o, &run, supplied(&s));
    Ok(())
}

fn scale(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.shipped_session("catch_hold_spill")?;
    let frames = if ctx.quick() { 150 } else { s.frames };
    let base = ctx.run(o, &s, frames, Options::default(), "×1")?;
    for lambda in [1e-3, 1e3] {
        let scaled = s.scaled(lambda);
        let run = ctx.run(o, &scaled, frames, Options::default(), &format!("×{lambda:e}"))?;
        let l3 = lambda.powi(3);
        let counts = run.airborne == base.airborne && run.totals == base.totals;
        let mut worst: f64 = 0.0;
        for (a, b) in run.states.iter().zip(&base.states) {
            for (x, y) in a.iter().zip(b) {
                worst = worst
                    .max((x.0 / l3 - y.0).abs() / s.vessels.iter().map(|v| v.vessel.cavity.volume).fold(0.0, f64::max));
            }
        }
        o.figure(&format!("relative_dv_at_{lambda:e}"), worst);
        o.check(
            &format!("×{lambda:e}: the same particle counts in every frame"),
            counts,
            format!("totals {:?} against {:?}", run.totals, base.totals),
        );
        o.check(
            &format!("×{lambda:e}: volumes × λ³ to 1e-9"),
            worst <= 1e-9,
            format!("worst relative difference {worst:.2e}"),
        );
    }
    conserved(o, &base, supplied(&s));
    Ok(())
}

fn plate_and_needle(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let cases: [(&str, &[f64]); 2] = [
        ("stability/plate.json", &[0.0, 0.1, 0.5, 5.0, 45.0, 89.9]),
        ("stability/needle.json", &[89.0, 89.9, 89.99, 89.999999]),
    ];
    for (file, thetas) in cases {
        let v = ctx.vessel(file)?;
        let mut worst: f64 = 0.0;
        let mut ok = true;
        for &theta in thetas {
            for phi in [0.0, 0.3] {
                let at = v.at(Tilt::from_degrees(theta, phi));
                let vm = at.max_volume();
                ok &= vm.is_finite() && vm >= 0.0;
                let mut last = f64::NEG_INFINITY;
                for f in [1e-6, 0.01, 0.5, 0.99, 1.0] {
                    let h = at.height(f * vm);
                    let (back, a) = at.volume_and_area(h);
                    ok &= h.is_finite() && a.is_finite() && a >= 0.0 && h >= last;
                    last = h;
                    if vm > 0.0 {
                        worst = worst.max((back - f * vm).abs() / vm);
                    }
                }
            }
        }
        o.figure(&format!("{}_worst_relative_round_trip", v.name), worst);
        o.check(&format!("{}: everything finite, h monotone", v.name), ok, format!("tilts θ {thetas:?}"));
        o.check(&format!("{}: v(h(V)) = V to 1e-9 of Vm", v.name), worst <= 1e-9, format!("worst {worst:.2e} of Vm"));
    }
    spills_once(ctx, o, "plate_pour", "pouring onto the tilted tray")
}

fn nothing_to_do(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let s = ctx.session("closed_faucet")?;
    let run = ctx.run(o, &s, s.frames, Options::default(), "rate 0")?;
    o.check(
        "rate 0: nothing emitted, the cup stays empty",
        run.totals.emitted == 0 && run.states.iter().all(|f| f[0].0 == 0.0),
        format!("{} emitted", run.totals.emitted),
    );
    let plan = crate::plan::Plan::make(&s, s.frames, &crate::plan::choice::Choice::Auto(None), false);
    o.check("rate 0: no particle stream is logged", !plan.streams.particles, plan.lines(&s).join("; "));
    let none = ctx.run(o, &s, 0, Options::default(), "0 frames")?;
    o.check(
        "0 frames: no state, no particles, a valid recording",
        none.states.is_empty() && none.totals == Default::default(),
        format!("{} frames stepped", none.states.len()),
    );
    Ok(())
}

fn plane_through_features(ctx: &Ctx, o: &mut Outcome) -> Result<(), Error> {
    let v = ctx.vessel("cube_30.json")?;
    let s3 = 3f64.sqrt();
    // (label, up in the vessel frame, [(depth below the lowest point, closed-form v)]).
    type Feature = (&'static str, DVec3, Vec<(f64, f64)>);
    let cases: [Feature; 3] = [
        ("face (upright)", DVec3::Y, vec![(0.0, 0.0), (15.0, 13500.0), (30.0, 27000.0)]),
        ("edge (θ = 45°)", DVec3::new(1.0, 1.0, 0.0).normalize(), vec![(0.0, 0.0), (30.0 / 2f64.sqrt(), 13500.0)]),
        (
            "vertex (body diagonal vertical)",
            DVec3::ONE.normalize(),
            vec![(0.0, 0.0), (30.0 / s3, 4500.0), (15.0 * s3, 13500.0), (60.0 / s3, 22500.0)],
        ),
    ];
    let eps = 1e-9;
    for (label, up, points) in cases {
        let at = v.at_up(up);
        let low = at.bottom();
        for (d, closed) in points {
            let h = low + d;
            let (vh, a) = at.volume_and_area_unclamped(h);
            let (below, above) = (at.volume_and_area_unclamped(h - eps).0, at.volume_and_area_unclamped(h + eps).0);
            let section = crate::vessel::functions::polygon_area(&at.section(h), up);
            let finite = vh.is_finite() && a.is_finite() && section.is_finite();
            let cont = below <= vh + 1e-9 && vh <= above + 1e-9 && (above - below) <= 2.0 * eps * 900.0 * 1.5 + 1e-9;
            o.check(
                &format!("{label}, depth {d:.4} cm: v = {closed} cc, continuous on both sides"),
                finite && (vh - closed).abs() <= 1e-9 * 27000.0 && cont,
                format!("v {vh:.9} cc, A {a:.3} cm², section {section:.3} cm², v(H ± 1e-9) {below:.9} / {above:.9}"),
            );
        }
    }
    Ok(())
}
