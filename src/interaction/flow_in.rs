//! One container with the vessels dipped into it, settled for a step: the uphold level
//! (Eq. 9–10, solved by [`uphold::solve`]), flow-in into a dipped vessel whose overflow point the
//! level reaches, and skim (Eq. 11–15). See `README.md` for the choices made where the paper is
//! silent.

use super::dip::Placed;
use super::uphold;

/// Something that happened while settling, in order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Happening {
    /// Dipped vessel `.0` does not fit (its cross-section exceeds the container's free surface):
    /// it is left out of the uphold.
    DoesNotFit(usize),
    /// `.1` cc flowed from the container into dipped vessel `.0`.
    FlowIn(usize, f64),
}

/// What settling one container found.
#[derive(Clone, Debug)]
pub struct Settled {
    /// The dipped vessels that took part (the misfits left out).
    pub dipped: Vec<usize>,
    /// The last uphold solve.
    pub solve: uphold::Solve,
    /// The container's level, cm relative to its C.
    pub height: f64,
    /// U: the container's liquid displaced by the dipped vessels, cc.
    pub displaced: f64,
    /// What happened, in order.
    pub happened: Vec<Happening>,
}

/// Settle container `c` with the vessels `dipped` into it: `volume` and `flooded` are every
/// vessel's, changed in place by flow-in.
pub fn settle(
    method: uphold::Method,
    c: usize,
    mut dipped: Vec<usize>,
    placed: &[Placed],
    volume: &mut [f64],
    flooded: &mut [bool],
) -> Settled {
    let nv = placed.len();
    let views = |j: usize| placed[j].view;
    let cy = placed[c].pose.center.y;
    let rc = placed[c].vessel.radius;
    let mut happened = Vec::new();
    let mut guess = Some(cy + placed[c].height);
    let mut solve;
    let mut rounds = 0;
    let dips_of = |dipped: &[usize]| -> Vec<uphold::Dipped> {
        dipped.iter().map(|&k| uphold::Dipped { at: placed[k].view, center_y: placed[k].pose.center.y }).collect()
    };
    loop {
        rounds += 1;
        let dips = dips_of(&dipped);
        solve = uphold::solve(method, views(c), cy, volume[c], &dips, rc, guess);
        if solve.ending == uphold::Ending::DoesNotFit {
            // Report it and leave the misfits out rather than iterate to a clamp.
            let misfits: Vec<usize> = dipped
                .iter()
                .copied()
                .filter(|&j| {
                    let (_, a) = views(j).outer_volume_and_area(solve.surface - placed[j].pose.center.y);
                    a >= views(c).area(solve.surface - cy)
                })
                .collect();
            let misfits = if misfits.is_empty() { dipped.clone() } else { misfits };
            happened.extend(misfits.iter().map(|&j| Happening::DoesNotFit(j)));
            dipped.retain(|j| !misfits.contains(j));
            if dipped.is_empty() || rounds > nv + 1 {
                break;
            }
            continue;
        }
        // Flow-in: the level reaches a dipped vessel's overflow point (Eq. 9 fails).
        let flood = dipped
            .iter()
            .copied()
            .filter(|&j| !flooded[j])
            .map(|j| (j, placed[j].pose.center.y + views(j).overflow_height()))
            .filter(|&(_, fy)| solve.surface >= fy)
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let Some((j, fy)) = flood else { break };
        if rounds > nv + 1 {
            break;
        }
        let h2 = fy - cy;
        let (u, _) = dips.iter().fold((0.0, 0.0), |acc, d| {
            let (v, a) = d.at.outer_volume_and_area(fy - d.center_y);
            (acc.0 + v, acc.1 + a)
        });
        let v2 = volume[c];
        let avail = v2 + u - views(c).volume(h2); // Eq. 11, left side
        let room = (views(j).max_volume() - volume[j]).max(0.0);
        let moved = if avail < room {
            // Eq. 12–14: the container's level drops to vessel j's overflow point.
            (v2 - (views(c).volume(h2) - u)).max(0.0)
        } else {
            // Eq. 14–15: vessel j fills; the container's surface stays above its mouth.
            flooded[j] = true;
            room
        };
        let moved = moved.min(v2);
        volume[c] -= moved;
        volume[j] += moved;
        if moved > 0.0 {
            happened.push(Happening::FlowIn(j, moved));
        }
        if avail < room {
            // Level sits at vessel j's mouth: solve again with the new volumes, which lands
            // exactly there.
            guess = Some(fy);
            flooded[j] = false;
            solve = uphold::solve(method, views(c), cy, volume[c], &dips_of(&dipped), rc, guess);
            break;
        }
    }
    for &j in &dipped {
        let fy = placed[j].pose.center.y + views(j).overflow_height();
        if solve.surface < fy - 1e-9 * rc {
            flooded[j] = false;
        }
    }
    let (height, displaced) = if !dipped.is_empty() && solve.ending != uphold::Ending::DoesNotFit {
        (solve.surface - cy, solve.displaced)
    } else {
        (views(c).height(volume[c]), 0.0)
    };
    Settled { dipped, solve, height, displaced, happened }
}
