//! Interference (Eq. 7 with a containment test): which container's liquid each vessel is dipped
//! into, and which container's walls it cuts through instead.

use glam::DVec3;

use crate::session::Pose;
use crate::tables::View;
use crate::vessel::Vessel;

/// One vessel as the interaction stages see it during a step.
#[derive(Clone, Copy, Debug)]
pub struct Placed<'a, 'v> {
    /// The vessel.
    pub vessel: &'a Vessel,
    /// Its pose now.
    pub pose: Pose,
    /// Its functions at that orientation.
    pub view: &'a View<'v>,
    /// The liquid it holds, cc.
    pub volume: f64,
    /// Its level before this step's interaction, cm relative to C.
    pub height: f64,
}

/// For each vessel, the container whose liquid it is dipped into (Eq. 7 plus a containment
/// test), and the container whose walls it cuts through instead (its centre inside the cavity,
/// its lowest point outside). Only pairs `may_interfere(j, c)` allows are tested.
pub fn find(
    placed: &[Placed],
    may_interfere: impl Fn(usize, usize) -> bool,
) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
    let nv = placed.len();
    let mut into = vec![None; nv];
    let mut cuts = vec![None; nv];
    if nv < 2 {
        return (into, cuts);
    }
    // Each container's surface height for Eq. 7 (world, cm), solved once for all vessels.
    let surface: Vec<f64> = placed
        .iter()
        .map(|c| {
            // A compound vessel is never a container (not simulated yet).
            if c.volume > 0.0 && c.vessel.parts.is_none() {
                c.pose.center.y + c.height.max(c.view.height(c.volume))
            } else {
                f64::NAN
            }
        })
        .collect();
    for j in 0..nv {
        let pj = &placed[j];
        let vj = pj.vessel;
        // The lowest point of vessel j's outer hull, in the world (found when first needed).
        let mut lowest: Option<DVec3> = None;
        let mut low = || {
            *lowest.get_or_insert_with(|| {
                let up = pj.view.up();
                let x = vj.outer.vertices.iter().copied().min_by(|a, b| up.dot(*a).total_cmp(&up.dot(*b)));
                pj.pose.to_world(x.unwrap_or_default())
            })
        };
        let mut best: Option<usize> = None;
        for c in 0..nv {
            let pc = &placed[c];
            let vc = pc.vessel;
            if c == j || pc.volume <= 0.0 || !may_interfere(j, c) {
                continue;
            }
            // Eq. 7: C₁y − r₁ < C₂y + h₂(V₂).
            if pj.pose.center.y - vj.radius >= surface[c] {
                continue;
            }
            let low = low();
            let local = pc.pose.to_local(low);
            if !vc.cavity_contains(local, 1e-9 * vc.radius) {
                if cuts[j].is_none() && vc.cavity_contains(pc.pose.to_local(pj.pose.center), 0.0) {
                    cuts[j] = Some(c);
                }
                continue;
            }
            if low.y >= pc.pose.center.y + pc.view.overflow_height().max(pc.height) {
                continue;
            }
            // Prefer the innermost container (smallest cavity) when nested.
            if best.is_none_or(|b: usize| vc.cavity.volume < placed[b].vessel.cavity.volume) {
                best = Some(c);
            }
        }
        into[j] = best;
    }
    // A pair dipped into each other: the larger cavity is the container.
    for j in 0..nv {
        if let Some(c) = into[j]
            && into[c] == Some(j)
        {
            let small = if placed[j].vessel.cavity.volume <= placed[c].vessel.cavity.volume { j } else { c };
            let big = if small == j { c } else { j };
            into[big] = None;
            into[small] = Some(big);
        }
    }
    (into, cuts)
}
