//! The behaviour-stage classifier of docs/model/developmental.md §6 (D4), over a per-trial summary and a
//! sliding window of 10 trials:
//! S1 ≥ 50 % reflex or body-field moves; S2 ≥ 50 % spontaneous moves stopped at a limit;
//! S3 a push while contact sensing is off; S4 contact-stopped trials; S5 ≥ 3 consecutive
//! directed contacts with the same object (other trials in between ignored); S6 directed contacts alternating between ≥ 2 objects,
//! none attended in more than 60 % of the window's directed contacts.

/// What the classifier needs of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialSummary {
    /// The reflex, or a directed move to a body field.
    pub body_move: bool,
    /// A spontaneous move stopped at a joint limit.
    pub spontaneous_limit: bool,
    /// An object was pushed while contact sensing was off.
    pub blind_push: bool,
    /// Stopped by contact.
    pub contact_stop: bool,
    /// A directed move that ended in contact with this object.
    pub directed_contact: Option<usize>,
}

/// Window length, trials.
pub const WINDOW: usize = 10;

/// The stages (1–6) present at each trial: `out[t]` lists the stages whose rule holds over the
/// window ending at trial t.
pub fn classify(trials: &[TrialSummary]) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(trials.len());
    for t in 0..trials.len() {
        let w = &trials[t.saturating_sub(WINDOW - 1)..=t];
        let n = w.len() as f64;
        let mut s = Vec::new();
        if w.iter().filter(|x| x.body_move).count() as f64 >= 0.5 * n {
            s.push(1);
        }
        if w.iter().filter(|x| x.spontaneous_limit).count() as f64 >= 0.5 * n {
            s.push(2);
        }
        if trials[t].blind_push {
            s.push(3);
        }
        if trials[t].contact_stop {
            s.push(4);
        }
        // Runs over the window's directed contacts, trials without one in between ignored.
        let mut run = 0;
        let mut best_run = 0;
        let mut prev = None;
        for o in w.iter().filter_map(|x| x.directed_contact) {
            run = if prev == Some(o) { run + 1 } else { 1 };
            prev = Some(o);
            best_run = best_run.max(run);
        }
        if best_run >= 3 {
            s.push(5);
        }
        let contacts: Vec<usize> = w.iter().filter_map(|x| x.directed_contact).collect();
        if contacts.len() >= 3 {
            let mut counts = std::collections::BTreeMap::new();
            for c in &contacts {
                *counts.entry(*c).or_insert(0usize) += 1;
            }
            let top = counts.values().copied().max().unwrap_or(0) as f64;
            let switches = contacts.windows(2).filter(|p| p[0] != p[1]).count();
            if counts.len() >= 2 && top <= 0.6 * contacts.len() as f64 && switches >= 2 {
                s.push(6);
            }
        }
        out.push(s);
    }
    out
}

/// Stage numbers in the order of their first appearance.
pub fn sequence(stages: &[Vec<u8>]) -> Vec<u8> {
    let mut seen = Vec::new();
    for s in stages {
        for &k in s {
            if !seen.contains(&k) {
                seen.push(k);
            }
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(kind: u8, obj: Option<usize>) -> TrialSummary {
        TrialSummary {
            body_move: kind == 1,
            spontaneous_limit: kind == 2,
            blind_push: kind == 3,
            contact_stop: kind >= 4,
            directed_contact: if kind >= 5 { obj } else { None },
        }
    }

    #[test]
    fn a_scripted_development_is_classified_in_order() {
        let mut log = Vec::new();
        log.extend((0..6).map(|_| trial(1, None)));
        log.extend((0..10).map(|_| trial(2, None)));
        log.push(trial(3, None));
        log.extend((0..3).map(|_| trial(4, None)));
        log.extend((0..4).map(|_| trial(5, Some(0))));
        log.extend((0..10).map(|k| trial(5, Some(k % 3))));
        let s = classify(&log);
        assert_eq!(sequence(&s), vec![1, 2, 3, 4, 5, 6]);
        // Attention fixed on one object is stage 5, not 6.
        let fixed: Vec<TrialSummary> = (0..10).map(|_| trial(5, Some(1))).collect();
        assert!(!classify(&fixed).iter().any(|v| v.contains(&6)));
    }
}
