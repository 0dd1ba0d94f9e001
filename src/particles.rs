//! Liquid in free fall: particles as structure of arrays, moved ballistically and exactly.

use glam::DVec3;

/// Marks a particle that may be caught by any vessel.
pub const NO_SKIP: u32 = u32::MAX;

/// Airborne particles (world frame, cm and cm/s), one entry per particle in a stable order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Positions, cm.
    pub x: Vec<f64>,
    /// Positions, cm.
    pub y: Vec<f64>,
    /// Positions, cm.
    pub z: Vec<f64>,
    /// Velocities, cm/s.
    pub vx: Vec<f64>,
    /// Velocities, cm/s.
    pub vy: Vec<f64>,
    /// Velocities, cm/s.
    pub vz: Vec<f64>,
    /// Where each came from: faucet k is `k`, vessel j is `faucets + j`.
    pub source: Vec<u32>,
    /// The vessel this particle spilled from, which cannot catch it until it has left that
    /// vessel's enclosing sphere (`NO_SKIP` for none).
    pub skip: Vec<u32>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Add one particle.
    pub fn push(&mut self, pos: DVec3, vel: DVec3, source: u32, skip: u32) {
        self.x.push(pos.x);
        self.y.push(pos.y);
        self.z.push(pos.z);
        self.vx.push(vel.x);
        self.vy.push(vel.y);
        self.vz.push(vel.z);
        self.source.push(source);
        self.skip.push(skip);
    }

    /// Position of particle `i`, cm.
    pub fn position(&self, i: usize) -> DVec3 {
        DVec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// Velocity of particle `i`, cm/s.
    pub fn velocity(&self, i: usize) -> DVec3 {
        DVec3::new(self.vx[i], self.vy[i], self.vz[i])
    }

    /// Move every particle by `dt` s under gravity `g` (cm/s², along −y): exact for constant
    /// acceleration (`x += v·dt + ½g·dt²`, `v += g·dt`), so there is no time-step error.
    pub fn step(&mut self, dt: f64, g: f64) {
        ballistic(&mut self.x, &mut self.y, &mut self.z, &self.vx, &mut self.vy, &self.vz, dt, g);
    }

    /// Remove the particles at `indices` (increasing), keeping the others in order.
    pub fn remove(&mut self, indices: &[usize]) {
        if indices.is_empty() {
            return;
        }
        fn compact<T: Copy>(v: &mut Vec<T>, gone: &[usize]) {
            let (mut w, mut g) = (gone[0], 0);
            for r in gone[0]..v.len() {
                if g < gone.len() && gone[g] == r {
                    g += 1;
                } else {
                    v[w] = v[r];
                    w += 1;
                }
            }
            v.truncate(w);
        }
        compact(&mut self.x, indices);
        compact(&mut self.y, indices);
        compact(&mut self.z, indices);
        compact(&mut self.vx, indices);
        compact(&mut self.vy, indices);
        compact(&mut self.vz, indices);
        compact(&mut self.source, indices);
        compact(&mut self.skip, indices);
    }

    /// Remove the particles at `indices` (increasing) by moving the last particles into their
    /// places: O(removed) instead of O(all), so a step that catches a few of 10⁶ particles does
    /// not move the rest. The order changes, deterministically.
    pub fn swap_remove(&mut self, indices: &[usize]) {
        fn column<T: Copy>(v: &mut Vec<T>, gone: &[usize]) {
            for &i in gone.iter().rev() {
                v.swap_remove(i);
            }
        }
        column(&mut self.x, indices);
        column(&mut self.y, indices);
        column(&mut self.z, indices);
        column(&mut self.vx, indices);
        column(&mut self.vy, indices);
        column(&mut self.vz, indices);
        column(&mut self.source, indices);
        column(&mut self.skip, indices);
    }

    /// Become a copy of `other`, reusing this one's allocations (a plain copy of every column).
    pub fn copy_from(&mut self, other: &Particles) {
        self.x.clone_from(&other.x);
        self.y.clone_from(&other.y);
        self.z.clone_from(&other.z);
        self.vx.clone_from(&other.vx);
        self.vy.clone_from(&other.vy);
        self.vz.clone_from(&other.vz);
        self.source.clone_from(&other.source);
        self.skip.clone_from(&other.skip);
    }
}

/// Move the particles of these columns by `dt` s under gravity `g` (cm/s², along −y), exactly
/// for constant acceleration; one column at a time, so the compiler vectorises each.
#[allow(clippy::too_many_arguments)]
pub fn ballistic(x: &mut [f64], y: &mut [f64], z: &mut [f64], vx: &[f64], vy: &mut [f64], vz: &[f64], dt: f64, g: f64) {
    let drop = 0.5 * g * dt * dt;
    let dv = g * dt;
    for (x, v) in x.iter_mut().zip(vx) {
        *x += v * dt;
    }
    for (y, v) in y.iter_mut().zip(vy.iter_mut()) {
        *y += *v * dt - drop;
        *v -= dv;
    }
    for (z, v) in z.iter_mut().zip(vz) {
        *z += v * dt;
    }
}

/// Whole particles to emit for `volume` cc at N per cc, carrying the fraction in `carry` (particles).
pub fn whole_particles(volume: f64, n: f64, carry: &mut f64) -> u64 {
    let exact = volume * n + *carry;
    // The 1e-9 absorbs the rounding of counts that are whole numbers (10 particles must not come
    // out as 9 and a carry of 0.999…, which would make the count depend on the units).
    let whole = (exact + 1e-9).floor().max(0.0);
    *carry = exact - whole;
    whole as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ballistic_step_is_exact_whatever_the_step() {
        let (g, t) = (980.665, 1.0);
        let mut a = Particles::default();
        a.push(DVec3::new(1.0, 100.0, -2.0), DVec3::new(3.0, 20.0, 5.0), 0, NO_SKIP);
        let mut b = a.clone();
        a.step(t, g);
        for _ in 0..60 {
            b.step(t / 60.0, g);
        }
        let exact_y = 100.0 + 20.0 * t - 0.5 * g * t * t;
        assert!((a.y[0] - exact_y).abs() < 1e-9 && (b.y[0] - exact_y).abs() < 1e-9);
        assert!((a.x[0] - 4.0).abs() < 1e-12 && (b.z[0] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn remove_keeps_the_rest_in_order() {
        let mut p = Particles::default();
        for k in 0..6 {
            p.push(DVec3::splat(k as f64), DVec3::ZERO, k, NO_SKIP);
        }
        p.remove(&[0, 2, 3]);
        assert_eq!(p.source, vec![1, 4, 5]);
        assert_eq!(p.x, vec![1.0, 4.0, 5.0]);
        p.remove(&[2]);
        assert_eq!(p.source, vec![1, 4]);
    }

    #[test]
    fn swap_remove_moves_the_last_into_the_gaps() {
        let mut q = Particles::default();
        for k in 0..5 {
            q.push(DVec3::splat(k as f64), DVec3::ZERO, k, NO_SKIP);
        }
        q.swap_remove(&[0, 2, 4]);
        // 4 is removed from the end, then 3 moves into 2, then 1 into 0.
        assert_eq!(q.source, vec![3, 1]);
        assert_eq!(q.x, vec![3.0, 1.0]);
    }

    #[test]
    fn carried_fractions_add_up() {
        let mut carry = 0.0;
        let total: u64 = (0..240).map(|_| whole_particles(1.0 / 24.0, 10.0, &mut carry)).sum();
        // 10 s × 1 cc/s × 10 particles/cc: nothing is lost to rounding.
        assert!((total as f64 + carry - 100.0).abs() < 1e-9, "{total} + {carry}");
        assert!(total >= 99);
    }
}
