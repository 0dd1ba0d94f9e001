//! The step's particle pass: every particle in flight moves ballistically, then is caught (Eq. 5)
//! or drained, in one pass over the arrays, in fixed chunks stepped in parallel.

// The pass works on parallel arrays: index loops read best here.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;

use crate::interaction;
use crate::particles::Particles;
use crate::session::Session;

/// Particles per chunk of the parallel particle pass (fixed, so results never depend on threads).
pub const PARALLEL_CHUNK: usize = 32_768;

/// What one chunk of the particle pass found: indices (global) of particles that left, per
/// vessel catches (and of those, wall sweeps), drained count, and the fastest speed² kept.
pub(super) struct ChunkOut {
    pub gone: Vec<usize>,
    pub caught: Vec<u64>,
    pub swept: Vec<u64>,
    pub drained: u64,
    pub speed_sq: f64,
    /// Catches by compound vessels: (vessel, where in its frame), in particle order.
    pub entries: Vec<(usize, DVec3)>,
}

/// The step's particle pass: move ballistically, then catch (Eq. 5) or drain.
pub(super) struct ParticlePass<'a> {
    pub dt: f64,
    pub drop: f64,
    pub dv: f64,
    pub drain: f64,
    pub sweeps: &'a [interaction::Sweep],
    pub order: &'a [usize],
    pub session: &'a Session,
    /// Per vessel, whether it is compound (its catches need where they entered).
    pub compound: &'a [bool],
    /// The broad phase over the sweeps, when there are many.
    pub grid: Option<&'a interaction::broad::Grid>,
}

impl ParticlePass<'_> {
    /// The whole arrays: fixed chunks of them, stepped in parallel (rayon) when there are many;
    /// each particle's arithmetic is the same however they are scheduled, and the chunks'
    /// results come back in chunk order, so a run is bit-identical on any number of threads.
    pub fn all(&self, p: &mut Particles, nv: usize) -> Vec<ChunkOut> {
        if p.len() >= 2 * PARALLEL_CHUNK {
            use rayon::prelude::*;
            let c = PARALLEL_CHUNK;
            (
                p.x.par_chunks_mut(c),
                p.y.par_chunks_mut(c),
                p.z.par_chunks_mut(c),
                p.vy.par_chunks_mut(c),
                p.vx.par_chunks(c),
                p.vz.par_chunks(c),
                p.skip.par_chunks(c),
            )
                .into_par_iter()
                .enumerate()
                .map(|(k, (x, y, z, vy, vx, vz, skip))| self.run(k * c, x, y, z, vy, vx, vz, skip, nv))
                .collect()
        } else {
            vec![self.run(0, &mut p.x, &mut p.y, &mut p.z, &mut p.vy, &p.vx, &p.vz, &p.skip, nv)]
        }
    }

    /// One chunk of the arrays, starting at particle `base`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        base: usize,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
        vy: &mut [f64],
        vx: &[f64],
        vz: &[f64],
        skip: &[u32],
        nv: usize,
    ) -> ChunkOut {
        let (dt, drop, dv) = (self.dt, self.drop, self.dv);
        let mut cands: Vec<u32> = Vec::new();
        let mut out = ChunkOut {
            gone: Vec::new(),
            caught: vec![0; nv],
            swept: vec![0; nv],
            drained: 0,
            speed_sq: 0.0,
            entries: Vec::new(),
        };
        for i in 0..x.len() {
            x[i] += vx[i] * dt;
            y[i] += vy[i] * dt - drop;
            vy[i] -= dv;
            z[i] += vz[i] * dt;
            let (x1, v1) = (DVec3::new(x[i], y[i], z[i]), DVec3::new(vx[i], vy[i], vz[i]));
            // The path's start, recovered from its end (only where a vessel may be near).
            let start = || (x1 - v1 * dt - DVec3::Y * drop, v1 + DVec3::Y * dv);
            let mut started = None;
            let candidates = match self.grid {
                Some(g) => {
                    let (x0, v0) = *started.insert(start());
                    let [lo, hi] = path_box(x0, v0, x1, self.session.gravity);
                    g.query(lo, hi, &mut cands);
                    !cands.is_empty()
                }
                None => !self.sweeps.iter().all(|sw| sw.out_of_reach(x1)),
            };
            if candidates {
                let (x0, v0) = started.unwrap_or_else(start);
                let only = self.grid.map(|_| cands.as_slice());
                let hit = catcher_in(self.sweeps, self.order, self.session, (x0, v0, x1), 0.0, skip[i], only);
                if let Some((j, how, at)) = hit {
                    if self.compound[j] {
                        out.entries.push((j, at));
                    }
                    out.caught[j] += 1;
                    out.swept[j] += (how == interaction::Catch::Inside) as u64;
                    out.gone.push(base + i);
                    continue;
                }
            }
            if y[i] < self.drain {
                out.drained += 1;
                out.gone.push(base + i);
                continue;
            }
            out.speed_sq = out.speed_sq.max(v1.length_squared());
        }
        out
    }
}

/// The vessel (index, other than `skip`) that catches a particle on its path this step, how, and
/// where in its frame:
/// `path` is (where and how fast it started, where it ends), `from` the fraction of the step at
/// which it started (0 for one in flight since the step began, later for one emitted during it).
pub(super) fn catcher(
    sweeps: &[interaction::Sweep],
    order: &[usize],
    s: &Session,
    path: (DVec3, DVec3, DVec3),
    from: f64,
    skip: u32,
    grid: Option<&interaction::broad::Grid>,
) -> Option<(usize, interaction::Catch, DVec3)> {
    match grid {
        Some(g) => {
            let [lo, hi] = path_box(path.0, path.1, path.2, s.gravity);
            let mut cands = Vec::new();
            g.query(lo, hi, &mut cands);
            catcher_in(sweeps, order, s, path, from, skip, Some(&cands))
        }
        None => catcher_in(sweeps, order, s, path, from, skip, None),
    }
}

/// [`catcher`] over the sweeps `only` lists (indices into `sweeps`, ascending: catch order), or
/// every sweep.
fn catcher_in(
    sweeps: &[interaction::Sweep],
    order: &[usize],
    s: &Session,
    path: (DVec3, DVec3, DVec3),
    from: f64,
    skip: u32,
    only: Option<&[u32]>,
) -> Option<(usize, interaction::Catch, DVec3)> {
    let (x0, v0, x1) = path;
    let test = |k: usize| {
        let j = order[k];
        if j as u32 == skip {
            return None;
        }
        sweeps[k].catches(&s.vessels[j].vessel, x0, v0, x1, from, s.dt(), s.gravity).map(|(c, at)| (j, c, at))
    };
    match only {
        Some(ks) => ks.iter().find_map(|&k| test(k as usize)),
        None => (0..order.len()).find_map(test),
    }
}

/// The box of a ballistic path from `x0` (velocity `v0`) to `x1` under gravity `g` along −y: its
/// ends, and its apex when it rises first.
pub(super) fn path_box(x0: DVec3, v0: DVec3, x1: DVec3, g: f64) -> [DVec3; 2] {
    let (lo, mut hi) = (x0.min(x1), x0.max(x1));
    if v0.y > 0.0 && g > 0.0 {
        hi.y = hi.y.max(x0.y + v0.y * v0.y / (2.0 * g));
    }
    // A hair wider: the narrow test's own arithmetic may place a path point an ulp outside.
    let pad = DVec3::splat(1e-9 * (1.0 + x0.abs().max(x1.abs()).max_element()));
    [lo - pad, hi + pad]
}

/// State after `tau` s of free flight from `p` with velocity `v` under gravity `g` (−y).
pub(super) fn advance(p: DVec3, v: DVec3, tau: f64, g: f64) -> (DVec3, DVec3) {
    (p + v * tau - DVec3::Y * (0.5 * g * tau * tau), v - DVec3::Y * (g * tau))
}
