//! Handling the body by hand: a grabbed part is pulled towards the mouse through a damped
//! spring, F = k (target − p) − c ṗ with c = 2 √(k · 1 kg) (critical for a 1 kg part), sent to
//! the body as a push lasting one control period, so the drag is a list of ordinary push
//! events that a headless run replays exactly.

use somalab_core::Action;

/// The largest force a drag applies, N: enough to lift the arm's forearm and bob, small enough
/// that a wild mouse cannot tear the simulation apart.
pub const MAX_FORCE: f64 = 40.0;

/// A part held by the mouse.
#[derive(Debug, Clone)]
pub struct Drag {
    /// The part's name, as [`somalab_core::Body::push`] takes it.
    pub part: String,
    /// Where the hand pulls it, world frame, m.
    pub target: [f64; 3],
    last: [f64; 3],
}

impl Drag {
    /// Holds `part`, now at `at`, pulling it towards `target`.
    pub fn new(part: &str, at: [f64; 3], target: [f64; 3]) -> Self {
        Self {
            part: part.to_string(),
            target,
            last: at,
        }
    }

    /// The push for one control period `dt` with the part now at `at`, through a spring of
    /// stiffness `k` (N/m); the part's velocity is taken from its last position.
    pub fn push(&mut self, at: [f64; 3], k: f64, dt: f64) -> Action {
        let c = 2.0 * (k * 1.0).sqrt();
        let mut force = [0.0; 3];
        for i in 0..3 {
            let v = (at[i] - self.last[i]) / dt;
            force[i] = k * (self.target[i] - at[i]) - c * v;
        }
        let norm = force.iter().map(|f| f * f).sum::<f64>().sqrt();
        if norm > MAX_FORCE {
            force.iter_mut().for_each(|f| *f *= MAX_FORCE / norm);
        }
        self.last = at;
        Action::Push {
            part: self.part.clone(),
            force,
            duration: dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spring_pulls_towards_the_hand_and_is_capped() {
        let mut d = Drag::new("tip", [0.0; 3], [0.1, 0.0, 0.0]);
        let Action::Push { force, .. } = d.push([0.0; 3], 100.0, 0.01) else {
            unreachable!()
        };
        // At rest 0.1 m away: k Δx = 10 N along +x.
        assert!((force[0] - 10.0).abs() < 1e-12 && force[1] == 0.0 && force[2] == 0.0);
        d.target = [10.0, 0.0, 0.0];
        let Action::Push { force, .. } = d.push([0.0; 3], 100.0, 0.01) else {
            unreachable!()
        };
        assert!((force[0] - MAX_FORCE).abs() < 1e-9);
        // Moving towards the hand at 1 m/s, the damper takes c · 1 m/s = 20 N off.
        let mut d = Drag::new("tip", [0.0; 3], [0.1, 0.0, 0.0]);
        let Action::Push { force, .. } = d.push([0.01, 0.0, 0.0], 100.0, 0.01) else {
            unreachable!()
        };
        assert!((force[0] - (100.0 * 0.09 - 20.0)).abs() < 1e-9, "{force:?}");
    }
}
