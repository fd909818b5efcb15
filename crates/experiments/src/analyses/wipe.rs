//! Wiping and its repertoire of stored controllers (Der & Martius 2017 §3.7, Fig. 9).

use somalab_analysis::{hilbert, stats};
use somalab_core::{Action, Error, Event, Recording};

use super::{next_event_time, Metrics};
use crate::config::Section;

/// Wiping (Der & Martius 2017 §3.7, Fig. 9): how much of the brush's motion lies in the
/// table's plane, and how much of the time it touches the table.
pub fn wipe(w: &Recording, last: f64, m: &mut Metrics) -> Result<(), Error> {
    let cols: Vec<Vec<f64>> = ["brush_x", "brush_y", "brush_z", "normal_force"]
        .iter()
        .map(|c| w.column(c).unwrap_or_default())
        .collect();
    if cols.iter().any(|c| c.len() < 2) {
        return Err(Error::missing(
            "analysis `wipe`",
            "a body with a brush",
            "set body.object = \"brush\"",
        ));
    }
    let var = |c: &[f64]| stats::std(c).powi(2);
    let (vx, vy, vz) = (var(&cols[0]), var(&cols[1]), var(&cols[2]));
    m.add(
        "tip.in_plane_variance_ratio",
        (vx + vy) / vz.max(1e-18),
        "1",
        &format!("(var x + var y) / var z of the brush head over the last {last} s: the table's plane against its normal"),
    );
    m.add(
        "tip.in_plane_rms_m",
        (vx + vy).sqrt(),
        "m",
        "root of the brush head's in-plane positional variance",
    );
    m.add(
        "tip.normal_rms_m",
        vz.sqrt(),
        "m",
        "standard deviation of the brush head's height",
    );
    let n = &cols[3];
    m.add(
        "contact.share",
        n.iter().filter(|f| **f > 0.0).count() as f64 / n.len() as f64,
        "1",
        "share of ticks with the bristles on the table",
    );
    m.add(
        "contact.mean_normal_force_n",
        stats::mean(n),
        "N",
        "mean normal force of the table on the brush",
    );
    Ok(())
}

/// Phase signature of a window: the circular mean Hilbert phase difference of each channel
/// pair, rad.
fn signature(rec: &Recording, pairs: &[(String, String)], from: f64, to: f64) -> Vec<f64> {
    let w = rec.window(from, to);
    pairs
        .iter()
        .map(|(a, b)| match (w.column(a), w.column(b)) {
            (Some(x), Some(y)) if x.len() > 16 => {
                let trim = x.len() / 8;
                stats::circular(&hilbert::phase_difference(&x, &y, trim)).0
            }
            _ => f64::NAN,
        })
        .collect()
}

/// The largest difference between two signatures, degrees.
fn distance_deg(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| stats::wrap(x - y).abs().to_degrees())
        .fold(0.0, f64::max)
}

/// A repertoire of stored controllers (Der & Martius 2017 §3.7, Fig. 9B): each `store` event
/// takes the phase signature of the `window` seconds before it; each `recall` the signature of
/// the last `window` seconds before the next event (or the end). Recalled patterns that differ
/// by more than `tolerance_deg` in some pair count as distinct; a recall's transient is the
/// time until the sliding signature stays within the tolerance of its final one.
pub fn recall(
    sec: &Section,
    events: &[Event],
    rec: &Recording,
    end: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let names = sec.lists.get("channels").cloned().unwrap_or_default();
    if names.len() < 2 || names.len() % 2 != 0 {
        return Err(Error::BadValue {
            key: "analysis.recall.channels".into(),
            value: format!("{names:?}"),
            expected: "channel pairs, e.g. [\"x0\", \"x4\", \"x2\", \"x6\"]".into(),
        });
    }
    let pairs: Vec<(String, String)> = names
        .chunks(2)
        .map(|p| (p[0].clone(), p[1].clone()))
        .collect();
    let window = super::RecallAnalysis::from_params(&sec.params)?.window;
    let tol = super::RecallAnalysis::from_params(&sec.params)?.tolerance_deg;
    let mut stored = std::collections::BTreeMap::new();
    let mut recalls = Vec::new();
    // Only what the run reached: an event scheduled after its end never happened.
    for (i, e) in events.iter().enumerate().filter(|(_, e)| e.at < end) {
        let next = next_event_time(events, i, end);
        match &e.action {
            Action::Store { name } => {
                stored.insert(
                    name.clone(),
                    signature(rec, &pairs, (e.at - window).max(0.0), e.at),
                );
            }
            Action::Recall { name } => recalls.push((name.clone(), e.at, next)),
            _ => {}
        }
    }
    if recalls.is_empty() {
        return Err(Error::missing(
            "analysis `recall`",
            "`recall` events",
            "add [[event]] entries with action = \"recall\"",
        ));
    }
    let mut clusters: Vec<Vec<f64>> = Vec::new();
    let mut transients = Vec::new();
    let mut matches = 0usize;
    let mut store_gap: Vec<f64> = Vec::new();
    for (name, at, next) in &recalls {
        let fin = signature(rec, &pairs, (next - window).max(*at), *next);
        if let Some(s) = stored.get(name) {
            let d = distance_deg(s, &fin);
            store_gap.push(d);
            if d <= tol {
                matches += 1;
            }
        }
        if !clusters.iter().any(|c| distance_deg(c, &fin) <= tol) {
            clusters.push(fin.clone());
        }
        // Sliding 2 s signatures (about two cycles) every 0.25 s: the transient ends where
        // they settle for good.
        let mut settled = *next - *at;
        let mut t = *next - 2.0;
        while t >= *at {
            if distance_deg(&signature(rec, &pairs, t, t + 2.0), &fin) > tol {
                break;
            }
            // The window's centre: the switch is dated to within a second.
            settled = t + 1.0 - at;
            t -= 0.25;
        }
        transients.push(settled);
    }
    let mut stored_clusters: Vec<Vec<f64>> = Vec::new();
    for s in stored.values() {
        if !stored_clusters.iter().any(|c| distance_deg(c, s) <= tol) {
            stored_clusters.push(s.clone());
        }
    }
    for (name, sig) in &stored {
        m.add_list(
            &format!("recall.stored_signature_deg.{name}"),
            &sig.iter().map(|x| x.to_degrees()).collect::<Vec<f64>>(),
            "deg",
            "phase difference of each channel pair over the window before the store",
        );
        m.explain(
            &format!("recall.stored_signature_deg.{name}"),
            &format!("fewer than 17 recorded rows in the {window} s (analysis.recall.window) before the store, for some pair"),
        );
    }
    m.add(
        "recall.distinct_patterns",
        clusters.len() as f64,
        "1",
        &format!("recalled patterns whose phase signatures (pairs {names:?}) differ by more than {tol}° in some pair"),
    );
    m.add(
        "recall.distinct_stored",
        stored_clusters.len() as f64,
        "1",
        "the same count over the stored patterns",
    );
    m.add_list(
        "recall.transient_s",
        &transients,
        "s",
        "per recall: time from the recall to the centre of the first 2 s sliding window from which on the signature stays within the tolerance of the recall's final pattern (resolution 1 s)",
    );
    m.add_list(
        "recall.distance_to_stored_deg",
        &store_gap,
        "deg",
        "per recall: largest phase difference between the recalled pattern and the pattern at its store",
    );
    m.add(
        "recall.matching_stored",
        matches as f64,
        "1",
        "recalls whose pattern matches the one at their store (within the tolerance)",
    );
    Ok(())
}
