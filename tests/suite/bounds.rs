//! The bound a table states, held on vessels no test ships: generated convex vessels of every
//! family (random hulls cut by slanted mouths, prisms, troughs, wedges, thin plates, needles,
//! hulls from 1/30 to 100 times the size, walled ones), each table against exact evaluation at
//! random tilts over the whole sphere and levels over the whole height. Fixed seeds.

use rayon::prelude::*;

use decant::tables::audit::{Audit, audit};
use decant::tables::{HullLut, HullLutSpec, TiltRange};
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

#[test]
fn a_pure_tables_bound_holds_on_two_hundred_generated_vessels() {
    let pure = HullLutSpec { tolerance: None, ..DEFAULT };
    assert_within(&audits(pure, 200, 2000, 11), None);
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
