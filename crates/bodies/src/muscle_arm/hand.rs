//! The hand (docs/model/muscle-arm.md §4.5): a point moving as A sin(2π f t) along an axis, pulling the
//! tip through a spring–damper; stiffness 0 releases it, amplitude 0 holds the tip still.

use crate::backend::V3;
use crate::backend::{LinkId, Physics};

/// A hand holding the tip through a spring-damper to a point that moves periodically.
#[derive(Debug, Clone, Copy)]
pub struct Hand {
    /// Spring rate k_h, N/m (0: no hand).
    pub stiffness: f64,
    /// Damping c_h, N·s/m.
    pub damping: f64,
    /// Amplitude of the hand's motion, m.
    pub amplitude: f64,
    /// Frequency of the hand's motion, Hz.
    pub frequency: f64,
    /// World axis of the motion (0: x, 1: y, 2: z).
    pub axis: usize,
    /// Where the tip was when the hand took it.
    pub origin: Option<[f64; 3]>,
}

impl Hand {
    /// Where the hand's point is at time `t`: its motion about where it took the tip, or
    /// `None` while it holds nothing (stiffness 0) or has not yet taken the tip.
    pub fn point(&self, t: f64) -> Option<[f64; 3]> {
        if self.stiffness <= 0.0 {
            return None;
        }
        let mut at = self.origin?;
        at[self.axis] += self.amplitude * (std::f64::consts::TAU * self.frequency * t).sin();
        Some(at)
    }

    /// The hand's spring–damper force on the tip (`tip_local` on link `fore`) at time `t`,
    /// added for the next physics step; the hand's motion is centred where it took the tip.
    pub fn apply(&mut self, physics: &mut dyn Physics, fore: LinkId, tip_local: V3, t: f64) {
        let tip = physics.point_world(fore, tip_local);
        let v = physics.point_velocity(fore, tip_local);
        let origin = *self.origin.get_or_insert(tip);
        let w = std::f64::consts::TAU * self.frequency;
        let mut target = origin;
        let mut vt = [0.0; 3];
        target[self.axis] += self.amplitude * (w * t).sin();
        vt[self.axis] = self.amplitude * w * (w * t).cos();
        let f = [0, 1, 2]
            .map(|k| self.stiffness * (target[k] - tip[k]) + self.damping * (vt[k] - v[k]));
        physics.add_force(fore, tip, f);
    }
}
