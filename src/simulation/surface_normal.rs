//! The stage of a step that moves a swinging or quasi-static surface ([`crate::swing`]).

use glam::DVec3;

use super::{Event, World};
use crate::swing::{self, SurfaceMode};
use crate::tables::View;

impl World<'_> {
    /// Vessel `j`'s surface normal at the end of the step: the acceleration of C from its pose
    /// stream, g_eff = g − a, and the normal it drives (at once, or swinging); in free fall the
    /// last normal is kept and an event says so. `view` is its functions at the last step (the
    /// free surface's area and depth for the sloshing frequency).
    pub(super) fn swing_surface(&mut self, j: usize, view: &View, t1: f64, events: &mut Vec<Event>) {
        let s = self.session;
        let sv = &s.vessels[j];
        let skip: Vec<usize> = self.kept[j].glitches.iter().map(|g| g.0).collect();
        let t0 = self.time(); // the step runs over (t0, t1]
        for &(k, off) in &self.kept[j].glitches {
            let t = sv.track.times[k];
            if t > t0 && t <= t1 || (k == 0 && t <= t0 && self.frame == 0) {
                events.push(Event::PoseGlitch { vessel: j, time: t, jump_cm: off });
            }
        }
        let a = swing::acceleration_without(&sv.track, t1, s.dt(), sv.smoothing_s, &skip);
        let st = &mut self.vessels[j];
        st.acceleration = a.to_array();
        let Some(target) = swing::target(a, s.gravity) else {
            if !self.kept[j].free_fall {
                events.push(Event::FreeFall { vessel: j });
            }
            self.kept[j].free_fall = true;
            self.kept[j].normal_rate = DVec3::ZERO;
            return;
        };
        self.kept[j].free_fall = false;
        let normal = DVec3::from(st.normal);
        let next = match sv.surface {
            SurfaceMode::Level => return,
            SurfaceMode::QuasiStatic => target,
            SurfaceMode::Swinging { frequency_hz, damping } => {
                let omega = match frequency_hz {
                    Some(f) => Some(std::f64::consts::TAU * f),
                    None if st.volume > 0.0 => {
                        let depth = st.height - view.exact().bottom();
                        swing::sloshing_omega(view.area(st.height), depth, s.gravity)
                    }
                    None => None,
                };
                match omega {
                    Some(w) => {
                        let (n, rate) = swing::swing(normal, self.kept[j].normal_rate, target, w, damping, s.dt());
                        self.kept[j].normal_rate = rate;
                        n
                    }
                    // No free surface to swing: it follows g_eff.
                    None => {
                        self.kept[j].normal_rate = DVec3::ZERO;
                        target
                    }
                }
            }
        };
        self.vessels[j].normal = next.to_array();
    }
}
