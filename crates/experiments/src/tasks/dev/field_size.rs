//! `dev-field-size`: the trade-off between field size and accuracy (Lee, Meng & Chao 2007, §3.3
//! and §5; docs/model/developmental.md D8). The arm over an empty table is run three times, each
//! time driven from one map only (small, medium or large fields, no scale switching). Large fields cover the
//! workspace in few trials but a replay lands anywhere in a wide field; small fields take many
//! trials to cover it and land close to where the field was felt.
//!
//! - **Trials to saturation**: the first trial by which the driving map holds 95 % of the fields
//!   it holds at the end.
//! - **Reach accuracy**: after the run, every field of the driving map is replayed from rest on
//!   an empty table (the directed action the agent would take for it); its error is the distance
//!   between the hand position stored with the field (the hand when the field was created) and
//!   the position the replay reaches.

use std::collections::BTreeMap;

use somalab_analysis::figures::{self, Segment};
use somalab_brains::develop::{Action, DevAgent, Encoding, Replay};
use somalab_core::{Error, Metrics, Sink};

use super::experiments::{agent_config, arm, run_trials, Row};
use super::trial::execute;
use crate::config::{Scenario, Section};
use somalab_brains::develop::params;

const NAMES: [&str; 3] = ["small", "medium", "large"];

/// Saturation trial, and reach errors of the directed trials, of one run driven by map `d`.
struct SizeRun {
    fields: Vec<(f64, f64)>,
    saturation: usize,
    errors: Vec<f64>,
}

fn analyse(task: &Section, rows: &[Row], agent: &DevAgent, d: usize) -> Result<SizeRun, Error> {
    let total = |r: &Row| (r.rec.boundary[d] + r.rec.internal[d]) as f64;
    let last = rows.last().map_or(0.0, total);
    let saturation = rows
        .iter()
        .position(|r| total(r) >= 0.95 * last)
        .map_or(rows.len(), |t| t + 1);
    // The hand position each field was felt at: the hand at the end of its creating trial.
    let mut stored: BTreeMap<(u32, u32), [f64; 2]> = BTreeMap::new();
    for r in rows {
        if r.rec.created[d] {
            stored.entry(r.rec.winner).or_insert(r.ex.hand);
        }
    }
    // Replay every field on an empty table, contact sensing off, from rest.
    let map = &agent.maps[d];
    let mut errors = Vec::new();
    for (site, f) in &map.sensory {
        let Some(h) = stored.get(site) else { continue };
        let target = match agent.cfg.replay {
            Replay::FieldCentre => map.motor_centre_extent(f.motor_link),
            Replay::StoredValue => f.extent,
        };
        let mut body = arm(task)?;
        let ex = execute(
            &mut body,
            &Action::Directed {
                site: *site,
                kind: f.kind,
                target,
            },
            false,
        );
        errors.push((ex.hand[0] - h[0]).hypot(ex.hand[1] - h[1]));
    }
    Ok(SizeRun {
        fields: rows
            .iter()
            .map(|r| (f64::from(r.rec.trial), total(r)))
            .collect(),
        saturation,
        errors,
    })
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

pub(super) fn run(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let enc = Encoding::from_name(&params::AgentParams::from_params(&task.params)?.encoding)?;
    let mut runs = Vec::new();
    for (d, name) in NAMES.iter().enumerate() {
        let cfg = agent_config(task, sc.seed(), enc, false)?;
        let diameter = cfg.diameters[d];
        let (rows, agent, _) = run_trials(
            task,
            somalab_brains::develop::AgentConfig { driving: d, ..cfg },
            false,
        )?;
        let r = analyse(task, &rows, &agent, d)?;
        let key = |k: &str| format!("size.{name}.{k}");
        m.add(
            &key("diameter"),
            diameter,
            "1",
            "field diameter of the driving map",
        );
        m.add(
            &key("fields_final"),
            r.fields.last().map_or(0.0, |f| f.1),
            "1",
            "fields of the driving map at the end",
        );
        m.add(
            &key("saturation_trial"),
            r.saturation as f64,
            "trial",
            "first trial by which the driving map holds 95 % of its final fields",
        );
        m.add(
            &key("reach_error"),
            mean(&r.errors),
            "unit",
            "mean distance between each field's stored hand position and the hand position its replay reaches",
        );
        m.explain(
            &key("reach_error"),
            "the driving map holds no field created in this run",
        );
        m.add(
            &key("replayed_fields"),
            r.errors.len() as f64,
            "1",
            "fields replayed for the reach error",
        );
        runs.push((name, diameter, r));
    }
    let sat: Vec<f64> = runs.iter().map(|r| r.2.saturation as f64).collect();
    let err: Vec<f64> = runs.iter().map(|r| mean(&r.2.errors)).collect();
    m.add(
        "tradeoff.faster_with_larger_fields",
        f64::from(u8::from(sat[0] > sat[1] && sat[1] > sat[2])),
        "1",
        "1 when saturation comes later for smaller fields: small > medium > large",
    );
    m.add(
        "tradeoff.less_accurate_with_larger_fields",
        f64::from(u8::from(err[0] < err[1] && err[1] < err[2])),
        "1",
        "1 when the reach error grows with the field size: small < medium < large",
    );
    let groups: Vec<(String, Vec<Segment>)> = runs
        .iter()
        .map(|(name, dia, r)| {
            let p = (r.saturation as f64, mean(&r.errors));
            (format!("{name} fields (d = {dia})"), vec![(p, p)])
        })
        .collect();
    crate::out::figure(
        sink,
        "tradeoff.png",
        figures::segment_groups(
            &format!("{} — trials to saturation against reach error", sc.name),
            (
                "trials to saturation (95 % of the final fields)",
                "reach error (units)",
            ),
            &groups,
            false,
        ),
    )?;
    crate::out::figure(
        sink,
        "growth.png",
        figures::lines(
            &format!(
                "{} — fields of the driving map, one map driving at a time",
                sc.name
            ),
            "trial",
            "fields",
            &runs
                .iter()
                .map(|(name, dia, r)| (format!("{name} (d = {dia})"), r.fields.clone()))
                .collect::<Vec<_>>(),
        ),
    )?;
    Ok(())
}
