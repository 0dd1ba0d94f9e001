//! Interference (Eq. 7 with a containment test): which container's liquid each vessel is dipped
//! into, and which container's walls it cuts through instead.

use glam::DVec3;

use crate::pose::Pose;
use crate::tables::View;
use crate::vessel::Vessel;
use crate::vessel::pockets::{self, Body, Pockets};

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
    /// A compound vessel's bodies (empty for a convex one).
    pub bodies: &'a [Body],
}

/// What [`find`] found for each vessel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Found {
    /// The container whose liquid it is dipped into.
    pub into: Vec<Option<usize>>,
    /// For a compound container, the body (index into its bodies) its lowest point is in.
    pub body: Vec<Option<usize>>,
    /// For a compound container, the part its lowest point is in.
    pub part: Vec<Option<usize>>,
    /// The container whose walls it cuts through instead.
    pub cuts: Vec<Option<usize>>,
}

/// For each vessel, the container whose liquid it is dipped into (Eq. 7 plus a containment
/// test), and the container whose walls it cuts through instead (its centre inside the cavity,
/// its lowest point outside). Only pairs `may_interfere(j, c)` allows are tested. In a compound
/// container, a vessel is dipped into the body its lowest point is in (below that body's top: its
/// lowest saddle out, or the mouth); where no body is, it is not dipped. `partners[j]` (ascending)
/// lists the only containers vessel `j` is tested against, when given.
pub fn find(placed: &[Placed], may_interfere: impl Fn(usize, usize) -> bool, partners: Option<&[Vec<usize>]>) -> Found {
    let nv = placed.len();
    let mut into = vec![None; nv];
    let mut cuts = vec![None; nv];
    let mut body = vec![None; nv];
    let mut part = vec![None; nv];
    if nv < 2 {
        return Found { into, body, part, cuts };
    }
    // Each container's surface height for Eq. 7 (world, cm), solved once, when first needed.
    let surfaces: Vec<std::cell::OnceCell<f64>> = vec![std::cell::OnceCell::new(); nv];
    let surface = |c: usize| {
        *surfaces[c].get_or_init(|| {
            let c = &placed[c];
            // A compound container's: its highest body's (upheld) level.
            if c.volume > 0.0 && !c.vessel.is_compound() {
                c.pose.center.y + c.height.max(c.view.height(c.volume))
            } else if c.volume > 0.0 {
                c.pose.center.y + c.height
            } else {
                f64::NAN
            }
        })
    };
    for j in 0..nv {
        let pj = &placed[j];
        let vj = pj.vessel;
        // The lowest point of vessel j's outer hull, in the world (found when first needed).
        let mut lowest: Option<DVec3> = None;
        let mut low = || {
            *lowest.get_or_insert_with(|| {
                // World up (not its surface's normal: Eq. 7 is about world heights).
                let up = crate::tilt::up_in_vessel(pj.pose.rotation);
                let x = vj.outer.vertices.iter().copied().min_by(|a, b| up.dot(*a).total_cmp(&up.dot(*b)));
                pj.pose.to_world(x.unwrap_or_default())
            })
        };
        let mut best: Option<(usize, Option<(usize, usize)>)> = None;
        let all: Vec<usize>;
        let cs: &[usize] = match partners {
            Some(p) => &p[j],
            None => {
                all = (0..nv).collect();
                &all
            }
        };
        for &c in cs {
            let pc = &placed[c];
            let vc = pc.vessel;
            if c == j || pc.volume <= 0.0 || !may_interfere(j, c) {
                continue;
            }
            // Eq. 7: C₁y − r₁ < C₂y + h₂(V₂).
            if pj.pose.center.y - vj.radius >= surface(c) {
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
            let (top, in_body) = match vc.compound() {
                Some(cc) => {
                    let part = cc.part_at(local);
                    let Some(b) = pockets::holding(pc.bodies, part) else { continue };
                    (Pockets::empty(cc, pc.view.up()).top_of(&pc.bodies[b]).0, Some((b, part)))
                }
                None => (pc.view.overflow_height().max(pc.height), None),
            };
            if low.y >= pc.pose.center.y + top {
                continue;
            }
            // Prefer the innermost container (smallest cavity) when nested.
            if best.is_none_or(|b: (usize, Option<(usize, usize)>)| vc.capacity() < placed[b.0].vessel.capacity()) {
                best = Some((c, in_body));
            }
        }
        into[j] = best.map(|b| b.0);
        body[j] = best.and_then(|b| b.1).map(|b| b.0);
        part[j] = best.and_then(|b| b.1).map(|b| b.1);
    }
    // A pair dipped into each other: the larger cavity is the container.
    for j in 0..nv {
        if let Some(c) = into[j]
            && into[c] == Some(j)
        {
            let small = if placed[j].vessel.capacity() <= placed[c].vessel.capacity() { j } else { c };
            let big = if small == j { c } else { j };
            into[big] = None;
            body[big] = None;
            part[big] = None;
            into[small] = Some(big);
        }
    }
    Found { into, body, part, cuts }
}
