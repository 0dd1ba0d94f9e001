//! The plan of a run, made before stepping from the whole session (scripted and recorded poses
//! are known in advance): which vessels need tables and over which tilts, which can be dipped
//! (and so need v⁺), which pairs can ever interfere, whether particles can exist, which streams
//! are logged — and what was left out, and why. `decant run --plan` prints it without running.

pub mod choice;

use glam::DVec3;

use crate::pose::Pose;
use crate::session::Session;
use crate::tables::Method;
use choice::{Choice, VesselFunctions};

/// Which streams a recording logs (the plan's: [`Plan::streams`]).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Streams {
    /// Particles can exist (faucets, or liquid that can spill).
    pub particles: bool,
    /// Some vessel can be dipped into another's liquid (two vessels or more).
    pub uphold: bool,
    /// Some vessel's functions come from a table (`lut/…` streams).
    pub tables: bool,
    /// Per vessel: its displaced volume is logged (it can be dipped).
    pub displaced: Vec<bool>,
    /// Per vessel: its surface swings or follows g − a (acceleration, tilt and g − a logged).
    #[serde(default)]
    pub swinging: Vec<bool>,
}

/// What a run will do and log.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Plan {
    /// Each vessel's functions: exact or a table, its steps and tilt range, and why.
    pub functions: Vec<VesselFunctions>,
    /// Vessel pairs (i < j) whose enclosing spheres come within reach of each other at some frame
    /// (allowing for each one's largest move in a step): only they are tested for interference.
    pub pairs: Vec<(usize, usize)>,
    /// Per vessel: in some pair, so it can be dipped (v⁺ is needed) or be a container.
    pub dippable: Vec<bool>,
    /// Particles can exist (a faucet flows, or some vessel can spill).
    pub particles: bool,
    /// The streams logged.
    pub streams: Streams,
    /// What the plan leaves out, and why.
    pub left_out: Vec<String>,
    /// Everything on (`--no-plan`): every pair tested, every stream logged.
    pub everything: bool,
}

/// Pairs left out of interference (and vessels left out of the displaced plots) listed one by one
/// in the plan's lines; the rest are counted.
const FAR_PAIRS_LISTED: usize = 10;

/// The vessel pairs (i < j, ascending) whose boxes (centre ± `half`) overlap at some frame of
/// `c` (each vessel's centre at every frame): sort-and-sweep along x at each frame, the y and z
/// extents checked for each overlap in x.
#[allow(clippy::needless_range_loop)] // `f` indexes every vessel's centres at that frame
fn sweep_pairs(c: &[Vec<DVec3>], half: &[f64]) -> Vec<(usize, usize)> {
    let n = c.len();
    let frames = c.first().map_or(0, Vec::len);
    let mut found = std::collections::BTreeSet::new();
    let mut order: Vec<usize> = (0..n).collect();
    let mut active: Vec<usize> = Vec::new();
    for f in 0..frames {
        order.sort_by(|&a, &b| (c[a][f].x - half[a]).total_cmp(&(c[b][f].x - half[b])));
        active.clear();
        for &i in &order {
            let (ci, hi) = (c[i][f], half[i]);
            active.retain(|&k| c[k][f].x + half[k] >= ci.x - hi);
            for &k in &active {
                let (ck, hk) = (c[k][f], half[k]);
                if (ci.y - ck.y).abs() <= hi + hk && (ci.z - ck.z).abs() <= hi + hk {
                    found.insert((i.min(k), i.max(k)));
                }
            }
            active.push(i);
        }
    }
    found.into_iter().collect()
}

/// Every vessel's pose at every frame time (0..=frames).
fn poses(session: &Session, frames: u64) -> Vec<Vec<Pose>> {
    let dt = session.dt();
    session.vessels.iter().map(|v| (0..=frames).map(|k| v.track.at(k as f64 * dt)).collect()).collect()
}

impl Plan {
    /// Plan `frames` frames of `session` with its vessel functions chosen by `choice`;
    /// `everything` turns the plan off (every pair, every stream) to measure what it saves.
    pub fn make(session: &Session, frames: u64, choice: &Choice, everything: bool) -> Plan {
        let n = session.vessels.len();
        let ids: Vec<&str> = session.vessels.iter().map(|v| v.id.as_str()).collect();
        let mut left_out = Vec::new();
        // Pairs: closest approach of the spheres over the frames, against their radii plus each
        // one's largest move in a step (a sphere cannot pass another between two frames unseen).
        let poses = poses(session, frames);
        let c: Vec<Vec<DVec3>> = poses.iter().map(|p| p.iter().map(|q| q.center).collect()).collect();
        let moves: Vec<f64> = c.iter().map(|p| p.windows(2).map(|w| w[0].distance(w[1])).fold(0.0, f64::max)).collect();
        let reach = |i: usize, j: usize| {
            session.vessels[i].vessel.radius + session.vessels[j].vessel.radius + moves[i] + moves[j]
        };
        let closest =
            |i: usize, j: usize| c[i].iter().zip(&c[j]).map(|(a, b)| a.distance(*b)).fold(f64::INFINITY, f64::min);
        // Candidates by sort-and-sweep at each frame over boxes of half the reach (a hair wider,
        // so the exact test below decides every pair as testing all pairs would).
        let half: Vec<f64> =
            (0..n).map(|i| (session.vessels[i].vessel.radius + moves[i]) * (1.0 + 1e-9) + 1e-9).collect();
        let candidates: Vec<(usize, usize)> = if everything {
            (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).collect()
        } else {
            sweep_pairs(&c, &half)
        };
        let mut pairs = Vec::new();
        for &(i, j) in &candidates {
            if everything || closest(i, j) <= reach(i, j) {
                pairs.push((i, j));
            }
        }
        let far = n * n.saturating_sub(1) / 2 - pairs.len();
        // The first far pairs, one by one (in pair order), with how close they come.
        let mut listed = 0;
        'list: for i in 0..n {
            for j in i + 1..n {
                if listed == FAR_PAIRS_LISTED.min(far) {
                    break 'list;
                }
                if pairs.binary_search(&(i, j)).is_err() {
                    listed += 1;
                    left_out.push(format!(
                        "interference of {} and {}: their spheres are never within reach ({:.1} cm apart at the closest, reach {:.1} cm)",
                        ids[i],
                        ids[j],
                        closest(i, j),
                        reach(i, j)
                    ));
                }
            }
        }
        if far > FAR_PAIRS_LISTED {
            left_out.push(format!(
                "interference of {} more pairs: their spheres are never within reach",
                far - FAR_PAIRS_LISTED
            ));
        }
        let mut dippable = vec![false; n];
        for &(i, j) in &pairs {
            dippable[i] = true;
            dippable[j] = true;
        }
        // Particles: a faucet that flows during the run, or a vessel that can spill: liquid it
        // holds or could receive from its partners, plus what they could displace, above the
        // least it can hold at any of its tilts.
        let duration = frames as f64 * session.dt();
        let flowing = session.faucets.iter().any(|f| f.rate > 0.0 && f.start < duration && f.stop > f.start);
        let spill = (0..n).filter(|_| !flowing).find(|&j| {
            let partners = || {
                pairs.iter().filter_map(move |&(a, b)| {
                    if a == j {
                        Some(b)
                    } else if b == j {
                        Some(a)
                    } else {
                        None
                    }
                })
            };
            let could_hold = session.vessels[j].volume + partners().map(|k| session.vessels[k].volume).sum::<f64>();
            if could_hold <= 0.0 {
                return false;
            }
            let displaced: f64 = partners().map(|k| session.vessels[k].vessel.outer.volume).sum();
            // The least Vm over the distinct orientations (more than 4096 of them: assume it can).
            let v = &session.vessels[j];
            let mut turns: Vec<glam::DQuat> = poses[j].iter().map(|p| p.rotation).collect();
            turns.dedup();
            if turns.len() > 4096 {
                return true;
            }
            let least = turns.iter().map(|&q| v.vessel.max_volume_at(q)).fold(f64::INFINITY, f64::min);
            could_hold + displaced > least
        });
        let particles = everything || flowing || spill.is_some();
        if !particles {
            left_out.push(
                "particles and their stream: no faucet flows and no vessel can hold more than its least Vm".into(),
            );
        }
        let functions = choice::choose(session, choice, frames)
            .into_iter()
            .enumerate()
            .map(|(j, mut f)| {
                let walls = session.vessels[j].vessel.thickness > 0.0;
                f.outer = walls && (everything || dippable[j]);
                if walls && !f.outer && f.method != Method::Exact {
                    left_out.push(format!("the v⁺ table of {}: it is never near another vessel", ids[j]));
                }
                f
            })
            .collect::<Vec<_>>();
        let tables = functions.iter().any(|f| f.method != Method::Exact);
        let streams = Streams {
            particles,
            uphold: !pairs.is_empty(),
            tables,
            displaced: (0..n).map(|j| everything || dippable[j]).collect(),
            swinging: session.vessels.iter().map(|v| v.surface != crate::swing::SurfaceMode::Level).collect(),
        };
        let alone: Vec<usize> = (0..n).filter(|&j| !streams.displaced[j] && n > 1).collect();
        for &j in alone.iter().take(FAR_PAIRS_LISTED) {
            left_out.push(format!("plots/vessels/{}/displaced: {} is never near another vessel", ids[j], ids[j]));
        }
        if alone.len() > FAR_PAIRS_LISTED {
            left_out.push(format!(
                "plots/vessels/*/displaced of {} more vessels: they are never near another vessel",
                alone.len() - FAR_PAIRS_LISTED
            ));
        }
        if !streams.uphold && n > 1 {
            left_out.push("the uphold solver and its streams: no two vessels come within reach".into());
        }
        if !tables {
            left_out.push("tables and the lut/ streams: every vessel is evaluated exactly".into());
        }
        Plan { functions, pairs, dippable, particles, streams, left_out, everything }
    }

    /// Per vessel pair (row, column), whether it is tested for interference.
    pub fn pair_matrix(&self, n: usize) -> Vec<Vec<bool>> {
        let mut m = vec![vec![false; n]; n];
        for &(i, j) in &self.pairs {
            m[i][j] = true;
            m[j][i] = true;
        }
        m
    }

    /// The plan as lines for a person (the summary, `--plan` and the recording's events).
    pub fn lines(&self, session: &Session) -> Vec<String> {
        let ids: Vec<&str> = session.vessels.iter().map(|v| v.id.as_str()).collect();
        let mut out = Vec::new();
        if self.everything {
            out.push("plan: off (--no-plan): every pair tested, every stream logged".to_string());
        }
        for f in &self.functions {
            let what = if f.method == Method::Exact {
                "exact".to_string()
            } else {
                format!(
                    "{} {}°×{}°×{}r/100 over θ [{:.1}°, {:.1}°], φ from {:.1}° by {:.1}°{}",
                    f.method,
                    f.steps[0],
                    f.steps[1],
                    f.steps[2],
                    f.range[0],
                    f.range[1],
                    f.range[2],
                    f.range[3],
                    if f.outer { ", with a v⁺ table" } else { "" }
                )
            };
            out.push(format!("functions of {}: {what}", f.id));
        }
        let pairs: Vec<String> = self.pairs.iter().map(|&(i, j)| format!("{} × {}", ids[i], ids[j])).collect();
        out.push(format!(
            "interfering pairs: {}",
            if pairs.is_empty() { "none".to_string() } else { pairs.join(", ") }
        ));
        let dippable: Vec<&str> = (0..ids.len()).filter(|&j| self.dippable[j]).map(|j| ids[j]).collect();
        out.push(format!(
            "can be dipped (v⁺ needed): {}",
            if dippable.is_empty() { "none".to_string() } else { dippable.join(", ") }
        ));
        out.push(format!("particles: {}", if self.particles { "yes" } else { "none can exist" }));
        let s = &self.streams;
        let mut streams = vec!["world/vessels", "plots/vessels (volume, height, max_volume)", "plots/liquid", "events"];
        if s.particles {
            streams.push("world/particles, plots/particles");
        }
        if s.displaced.iter().any(|&d| d) {
            streams.push("plots/vessels/*/displaced (the dippable vessels)");
        }
        if s.uphold {
            streams.push("solver/uphold");
        }
        if s.tables {
            streams.push("lut/");
        }
        out.push(format!("streams: {}", streams.join(", ")));
        for l in &self.left_out {
            out.push(format!("left out: {l}"));
        }
        out
    }
}
