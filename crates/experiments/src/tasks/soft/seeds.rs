//! Seed tables (docs/model/reservoir.md §5: "ten seeds"): an experiment rerun on every seed of the
//! task's `seeds` list, its outcome counted against the paper's and its main numbers summarised as
//! median, minimum and maximum. The seeds run in parallel; each is the same computation as a
//! serial run of that seed, so the table does not depend on the number of threads.

use rayon::prelude::*;
use somalab_core::{Cell, Error, Metrics, Sink, Table};

/// One seed's outcome.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Whether this seed shows the outcome the table counts.
    pub success: bool,
    /// One value per column of the table, in its order.
    pub values: Vec<f64>,
}

/// What a seed table counts and which numbers it summarises.
pub struct Spec<'a> {
    /// The outcome counted, for the definition of `seeds.successes`.
    pub counts: &'a str,
    /// (name, unit, definition) of each column.
    pub columns: &'a [(&'a str, &'a str, &'a str)],
}

/// Runs `one` on every seed, writes the `seeds` table (one row per seed) and the `seeds.*`
/// metrics.
pub fn table(
    seeds: &[u64],
    spec: &Spec,
    sink: &mut dyn Sink,
    m: &mut Metrics,
    one: &(dyn Fn(u64) -> Result<Outcome, Error> + Sync),
) -> Result<(), Error> {
    let outcomes: Vec<Outcome> = seeds
        .par_iter()
        .map(|&s| one(s))
        .collect::<Result<_, _>>()?;
    let mut header = vec!["seed".to_string(), "success".to_string()];
    header.extend(spec.columns.iter().map(|(n, _, _)| n.to_string()));
    let mut t = Table::new(header);
    for (seed, o) in seeds.iter().zip(&outcomes) {
        let mut row = vec![
            Cell::Num(*seed as f64),
            Cell::Num(f64::from(u8::from(o.success))),
        ];
        row.extend(o.values.iter().map(|&v| Cell::Num(v)));
        t.push(row)?;
    }
    sink.table("seeds", &t)?;
    m.add("seeds.count", seeds.len() as f64, "1", "seeds run");
    m.add(
        "seeds.successes",
        outcomes.iter().filter(|o| o.success).count() as f64,
        "1",
        &format!("seeds that show {}", spec.counts),
    );
    for (k, (name, unit, what)) in spec.columns.iter().enumerate() {
        let v: Vec<f64> = outcomes.iter().map(|o| o.values[k]).collect();
        let finite = || v.iter().copied().filter(|x| x.is_finite());
        let why = format!("no seed of {} has a value of {name}", outcomes.len());
        for (stat, value) in [
            ("median", super::median(&v)),
            ("min", finite().fold(f64::NAN, f64::min)),
            ("max", finite().fold(f64::NAN, f64::max)),
        ] {
            let key = format!("seeds.{name}_{stat}");
            m.add(&key, value, unit, &format!("{stat} over the seeds: {what}"));
            m.explain(&key, &why);
        }
    }
    Ok(())
}
