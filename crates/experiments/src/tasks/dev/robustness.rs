//! `dev-robustness`: how much of dev-stages and dev-scales is the seed, and how much the
//! constants (docs/model/developmental.md D12). Both protocols run on every seed of `seeds`
//! (default 1–20), first at the task's constants, then with each constant of `vary`
//! (habituation η, novelty decay λ_ν, attention threshold θ_act, which sets how often the agent
//! explores instead of attending) scaled by each of `factors`. Every configuration reports its
//! spread over the seeds: median, minimum and maximum of
//!
//! - the boundary fraction at trial 100 (paper: ≈ 0.85),
//! - the trial contact sensing is lifted (paper: before 106),
//! - the internal fields at the end,
//! - the two scale switches of dev-scales (paper: 34 and 68),
//!
//! and the number of seeds whose six stages come in the paper's order.

use std::collections::BTreeMap;

use rayon::prelude::*;
use somalab_brains::develop::stages;
use somalab_brains::develop::{params, Encoding};
use somalab_core::{Cell, Error, Metrics, Params, Sink, Table, Value};

use super::experiments::{agent_config, run_trials, summaries};
use crate::config::{Scenario, Section};

/// One seed's numbers.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    boundary_fraction_100: f64,
    contact_lift: f64,
    internal_final: f64,
    in_order: bool,
    first_switch: f64,
    second_switch: f64,
}

const COLUMNS: [(&str, &str, &str); 5] = [
    (
        "boundary_fraction_100",
        "1",
        "boundary fields of the driving map after trial 100 over the possible ones (paper ≈ 0.85)",
    ),
    (
        "contact_lift",
        "trial",
        "trial contact sensing is lifted (paper: before 106)",
    ),
    (
        "internal_final",
        "1",
        "internal fields of the driving map at the end",
    ),
    (
        "first_switch",
        "trial",
        "dev-scales: first switch to a finer map (paper: 34)",
    ),
    (
        "second_switch",
        "trial",
        "dev-scales: second switch (paper: 68)",
    ),
];

impl Outcome {
    fn values(&self) -> [f64; 5] {
        [
            self.boundary_fraction_100,
            self.contact_lift,
            self.internal_final,
            self.first_switch,
            self.second_switch,
        ]
    }
}

/// Both protocols for one seed with the resolved task parameters `p`.
fn one(task: &Section, p: &Params, seed: u64) -> Result<Outcome, Error> {
    let section = Section {
        params: p.clone(),
        ..task.clone()
    };
    let enc = Encoding::from_name(&params::AgentParams::from_params(p)?.encoding)?;
    let (rows, agent, _) = run_trials(&section, agent_config(&section, seed, enc, false)?, true)?;
    let d = agent.driving;
    let n = rows.len();
    let boundary_fraction_100 = if n >= 100 {
        rows[99].rec.boundary[d] as f64 / agent.possible_boundary(d) as f64
    } else {
        f64::NAN
    };
    let contact_lift = rows
        .iter()
        .find(|r| r.rec.contact_lifted)
        .map_or(f64::NAN, |r| f64::from(r.rec.trial));
    let st = stages::classify(&summaries(&rows));
    let in_order = stages::sequence(&st) == [1, 2, 3, 4, 5, 6];
    let (scales, _, _) = run_trials(&section, agent_config(&section, seed, enc, true)?, false)?;
    let switches: Vec<f64> = scales
        .iter()
        .filter(|r| r.rec.scale_switched)
        .map(|r| f64::from(r.rec.trial))
        .collect();
    Ok(Outcome {
        boundary_fraction_100,
        contact_lift,
        internal_final: rows[n - 1].rec.internal[d] as f64,
        in_order,
        first_switch: switches.first().copied().unwrap_or(f64::NAN),
        second_switch: switches.get(1).copied().unwrap_or(f64::NAN),
    })
}

fn tag(v: f64) -> String {
    format!("{v}").replace(['.', '-'], "_")
}

pub(super) fn run(
    _sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let seeds: Vec<u64> = match task.numbers.get("seeds") {
        Some(list) => crate::tasks::soft::seed_list(list)?,
        None => (1..=20).collect(),
    };
    let vary: Vec<String> = task.lists.get("vary").cloned().unwrap_or_else(|| {
        ["eta", "novelty_decay", "attention_threshold"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    });
    let factors = task
        .numbers
        .get("factors")
        .cloned()
        .unwrap_or_else(|| vec![0.5, 1.5]);
    let (registry, _) = super::params("dev-robustness");
    let given: BTreeMap<String, Value> = task.params.values.clone();
    let mut configs: Vec<(String, Params)> = vec![("base".into(), task.params.clone())];
    for key in &vary {
        let base = match given.get(key) {
            Some(Value::Num(v)) => *v,
            _ => {
                return Err(Error::BadValue {
                    key: "task.vary".into(),
                    value: format!("\"{key}\""),
                    expected: "numeric agent keys, e.g. eta, novelty_decay, attention_threshold, recovery, sigma_decay".into(),
                })
            }
        };
        for &f in &factors {
            let mut g = given.clone();
            g.insert(key.clone(), Value::Num(base * f));
            // The registry checks the scaled value against the key's bounds.
            let p = registry.resolve(&g).map_err(|e| Error::BadValue {
                key: "task.factors".into(),
                value: f.to_string(),
                expected: format!("a factor that keeps task.{key} = {base} × {f} in range: {e}"),
            })?;
            configs.push((format!("{key}_x{}", tag(f)), p));
        }
    }
    let jobs: Vec<(usize, u64)> = (0..configs.len())
        .flat_map(|c| seeds.iter().map(move |&s| (c, s)))
        .collect();
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|&(c, s)| one(task, &configs[c].1, s))
        .collect::<Result<_, _>>()?;
    let mut header = vec![
        "config".to_string(),
        "seed".to_string(),
        "stages_in_order".to_string(),
    ];
    header.extend(COLUMNS.iter().map(|c| c.0.to_string()));
    let mut table = Table::new(header);
    for (&(c, s), o) in jobs.iter().zip(&outcomes) {
        let mut row = vec![
            Cell::Text(configs[c].0.clone()),
            Cell::Num(s as f64),
            Cell::Num(f64::from(u8::from(o.in_order))),
        ];
        row.extend(o.values().iter().map(|&v| Cell::Num(v)));
        table.push(row)?;
    }
    sink.table("robustness", &table)?;
    let names: Vec<String> = configs.iter().map(|c| c.0.clone()).collect();
    let column = |c: usize, f: &dyn Fn(&Outcome) -> f64| -> Vec<f64> {
        jobs.iter()
            .zip(&outcomes)
            .filter(|(j, _)| j.0 == c)
            .map(|(_, o)| f(o))
            .collect()
    };
    let mut panels: Vec<somalab_analysis::spread_figure::Spread> = COLUMNS
        .iter()
        .enumerate()
        .map(|(k, (col, unit, _))| {
            let label = if *unit == "1" {
                col.to_string()
            } else {
                format!("{col} [{unit}]")
            };
            (
                label,
                (0..configs.len())
                    .map(|c| column(c, &|o| o.values()[k]))
                    .collect(),
            )
        })
        .collect();
    panels.push((
        "stages in order (1 = yes)".into(),
        (0..configs.len())
            .map(|c| column(c, &|o| f64::from(u8::from(o.in_order))))
            .collect(),
    ));
    crate::out::figure(
        sink,
        "spreads",
        somalab_analysis::spread_figure::spreads(
            &format!(
                "dev-stages and dev-scales over {} seeds, per constant set (bar: median)",
                seeds.len()
            ),
            &names,
            &panels,
        ),
    )?;
    m.add(
        "seeds.count",
        seeds.len() as f64,
        "1",
        "seeds per configuration",
    );
    for (c, (name, _)) in configs.iter().enumerate() {
        let of: Vec<&Outcome> = jobs
            .iter()
            .zip(&outcomes)
            .filter(|(j, _)| j.0 == c)
            .map(|(_, o)| o)
            .collect();
        m.add(
            &format!("{name}.stages_in_order"),
            of.iter().filter(|o| o.in_order).count() as f64,
            "1",
            "seeds whose six stages first appear in the paper's order",
        );
        m.add(
            &format!("{name}.contact_lift_before_106"),
            of.iter().filter(|o| o.contact_lift < 106.0).count() as f64,
            "1",
            "seeds whose contact sensing is lifted before trial 106 (the paper's)",
        );
        m.add(
            &format!("{name}.d1_in_range"),
            of.iter()
                .filter(|o| (0.70..=0.90).contains(&o.boundary_fraction_100))
                .count() as f64,
            "1",
            "seeds whose boundary fraction at trial 100 lies in D1's accepted [0.70, 0.90]",
        );
        m.add(
            &format!("{name}.d9_in_range"),
            of.iter()
                .filter(|o| {
                    (20.0..=60.0).contains(&o.first_switch)
                        && (45.0..=110.0).contains(&o.second_switch)
                })
                .count() as f64,
            "1",
            "seeds whose scale switches lie in D9's accepted [20, 60] and [45, 110]",
        );
        for (k, (col, unit, what)) in COLUMNS.iter().enumerate() {
            let v: Vec<f64> = of.iter().map(|o| o.values()[k]).collect();
            let lo = v
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::min);
            let hi = v
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max);
            let med = crate::tasks::soft::median(&v);
            for (stat, value) in [("median", med), ("min", lo), ("max", hi)] {
                let key = format!("{name}.{col}_{stat}");
                m.add(&key, value, unit, &format!("{stat} over the seeds: {what}"));
                m.explain(
                    &key,
                    "no seed reached it within the run's trials (task.trials)",
                );
            }
        }
    }
    Ok(())
}
