//! Counting what went wrong on the link: every anomaly is counted by kind, and the first
//! `cap` notes of each kind are logged as events with their time and detail, so a flood of lost
//! packets cannot swamp `events.csv`. The totals end up as summary events and in `bridge.json`.

use std::collections::BTreeMap;

use somalab_core::experiment::LoggedEvent;

/// Anomaly counts and the events logged for them.
#[derive(Debug, Clone)]
pub struct AnomalyLog {
    counts: BTreeMap<&'static str, u64>,
    listed: BTreeMap<&'static str, u64>,
    cap: u64,
}

impl AnomalyLog {
    /// A log that lists at most `cap` events of each kind.
    pub fn new(cap: u64) -> Self {
        Self {
            counts: BTreeMap::new(),
            listed: BTreeMap::new(),
            cap,
        }
    }

    /// Counts `n` anomalies of `kind` at time `t`, and logs one event while fewer than the cap
    /// of that kind are listed.
    pub fn note(
        &mut self,
        events: &mut Vec<LoggedEvent>,
        t: f64,
        kind: &'static str,
        n: u64,
        detail: impl FnOnce() -> String,
    ) {
        *self.counts.entry(kind).or_insert(0) += n;
        let listed = self.listed.entry(kind).or_insert(0);
        if *listed < self.cap {
            *listed += 1;
            let mut d = detail();
            if *listed == self.cap {
                d.push_str(&format!(
                    " (the last `{kind}` listed; bridge.log_cap = {}: the summary counts the rest)",
                    self.cap
                ));
            }
            events.push(LoggedEvent {
                t,
                what: kind.into(),
                detail: d,
            });
        }
    }

    /// The count of `kind`.
    pub fn count(&self, kind: &str) -> u64 {
        self.counts.get(kind).copied().unwrap_or(0)
    }

    /// All counts by kind.
    pub fn counts(&self) -> &BTreeMap<&'static str, u64> {
        &self.counts
    }

    /// One summary event per kind, at time `t`: `count` with detail `KIND = N`.
    pub fn summarise(&self, events: &mut Vec<LoggedEvent>, t: f64) {
        for (k, n) in &self.counts {
            events.push(LoggedEvent {
                t,
                what: "count".into(),
                detail: format!("{k} = {n}"),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_everything_and_lists_up_to_the_cap() {
        let mut log = AnomalyLog::new(3);
        let mut ev = Vec::new();
        for i in 0..10 {
            log.note(&mut ev, i as f64, "lost", 2, || format!("{i}"));
        }
        assert_eq!(log.count("lost"), 20);
        assert_eq!(ev.len(), 3);
        assert!(ev[2].detail.contains("the last `lost` listed"));
        log.summarise(&mut ev, 10.0);
        assert_eq!(ev.last().unwrap().detail, "lost = 20");
    }
}
