//! One trial on the arm (docs/model/developmental.md §1.3): the agent's action runs from rest until a
//! driven joint reaches its stop, the fingertip senses an object (contact sensing on), a replay
//! reaches its extent, or 5 s pass; then the arm returns to rest (pushing tall objects on the
//! way) and the integrators reset.

use somalab_bodies::dev_arm::DevArm;
use somalab_brains::develop::{Action, Outcome, StopReason};

/// What the application records of a trial beyond the agent's own record.
#[derive(Debug, Clone, PartialEq)]
pub struct Executed {
    /// The outcome the agent observes.
    pub outcome: Outcome,
    /// Hand position at the end of the outward action.
    pub hand: [f64; 2],
    /// The object that stopped the hand, if any.
    pub touched: Option<usize>,
    /// An object was pushed while contact sensing was off.
    pub blind_push: bool,
    /// Objects pushed during the trial (each once, in the order first pushed).
    pub pushed: Vec<usize>,
    /// Objects that left the table during the trial.
    pub removed: Vec<usize>,
}

const TIMEOUT_S: f64 = 5.0;

/// Runs `action` with contact sensing `sensing`, then returns to rest.
pub fn execute(arm: &mut DevArm, action: &Action, sensing: bool) -> Executed {
    let m = action.drive();
    let target = action.target();
    let speed = arm.cfg.speed;
    let norm = m[0].hypot(m[1]);
    let dir = if norm > 0.0 {
        [m[0] / norm, m[1] / norm]
    } else {
        [0.0, 0.0]
    };
    let goal = target.map(|t| t[0] * dir[0] + t[1] * dir[1]);
    let mut stop = StopReason::Timeout;
    let mut touched = None;
    let mut blind_push = false;
    let mut removed = Vec::new();
    let mut pushed: Vec<usize> = Vec::new();
    let steps = (TIMEOUT_S / arm.cfg.dt).round() as usize;
    if norm == 0.0 {
        stop = StopReason::Target;
    } else {
        for _ in 0..steps {
            let ev = arm.step(m, sensing);
            blind_push |= ev.pushed.is_some() && !sensing;
            pushed.extend(ev.pushed.filter(|id| !pushed.contains(id)));
            removed.extend(ev.removed);
            if let Some(id) = ev.touched {
                stop = StopReason::Contact;
                touched = Some(id);
                break;
            }
            if (0..2).any(|k| m[k] > 0.0 && arm.q[k] >= arm.cfg.limit) {
                stop = StopReason::Limit;
                break;
            }
            if let Some(g) = goal {
                let d = [arm.q[0] / speed, arm.q[1] / speed];
                // Progress along the straight motor path; a per-axis tolerance would stop one
                // step early, before a contact that should happen (docs/model/developmental.md §1.3).
                if d[0] * dir[0] + d[1] * dir[1] >= g {
                    stop = StopReason::Target;
                    break;
                }
            }
        }
    }
    let under = if sensing { arm.under_probe() } else { None };
    let outcome = Outcome {
        q: arm.q,
        touch: stop == StopReason::Contact || under.is_some(),
        stop,
        extent: [arm.q[0] / speed, arm.q[1] / speed],
    };
    let hand = arm.hand();
    let touched = touched.or(under);
    // Return to rest: sensing plays no part on the way back, tall objects are pushed.
    for _ in 0..steps {
        if arm.at_rest() {
            break;
        }
        let ev = arm.step([-1.0, -1.0], false);
        blind_push |= ev.pushed.is_some() && !sensing;
        pushed.extend(ev.pushed.filter(|id| !pushed.contains(id)));
        removed.extend(ev.removed);
    }
    Executed {
        outcome,
        hand,
        touched,
        blind_push,
        pushed,
        removed,
    }
}
