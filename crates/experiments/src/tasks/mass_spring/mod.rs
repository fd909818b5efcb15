//! Morphological computation with a mass-spring network (Hauser et al. 2011, 2012): the body of
//! `somalab_bodies::mass_spring` as a reservoir with a linear readout of its spring lengths.
//! `mass-spring-filter` emulates nonlinear fading-memory filters (NARMA-2, NARMA-10) from an
//! input force; `mass-spring-limit-cycle` feeds the readout back as the input and so produces a
//! stable limit cycle, which the same body without feedback cannot.

mod cycle;
mod filter;

use somalab_bodies::mass_spring::{MassSpring, MassSpringParams};
use somalab_brains::reservoir::{Readout, ReadoutFit};
use somalab_core::{Body, Error, Metrics, Params, Registry, Sink, Value};

use crate::config::{Scenario, Section};

somalab_core::typed_params! {
    /// The protocol keys both mass-spring tasks share.
    pub struct MassSpringTask in "task" {
        control_period: f64 = num(0.2, 1e-3, 10.0, "s"), "Δ: an input value is held, and the spring lengths read, once per period";
        washout: i64 = int(200, 0, 1_000_000, "steps"), "steps at the start not fitted (the body forgets its start)";
        train: i64 = int(3000, 20, 10_000_000, "steps"), "steps the readout is fitted on";
        test: i64 = int(2000, 20, 10_000_000, "steps"), "steps it is scored on";
        ridge: f64 = num(1e-6, 0.0, 1e6, "1"), "ridge λ of the readout fit (standardised lengths)";
    }
}

/// The keys of a mass-spring task: the network's (as under `[body]`), the protocol's, and the
/// kind's own.
pub fn params(kind: &str) -> (Registry, &'static [&'static str]) {
    let mut r = Registry::new("task");
    r.specs = MassSpringParams::specs()
        .into_iter()
        .filter(|s| s.name != "kind")
        .collect();
    r.specs.extend(MassSpringTask::specs());
    match kind {
        "mass-spring-limit-cycle" => r.specs.extend(cycle::CycleTask::specs()),
        _ => r.specs.extend(filter::FilterTask::specs()),
    }
    (r, &[])
}

/// The network a task table describes, for the run's seed.
fn network(task: &Section, seed: u64) -> Result<MassSpring, Error> {
    let mut values = task.params.values.clone();
    values.insert("kind".into(), Value::Text("mass_spring".into()));
    MassSpring::new(
        &Params {
            section: "task".into(),
            values,
        },
        seed,
    )
}

/// Holds `command` on the body for one period and returns the spring lengths at its end.
fn drive(body: &mut MassSpring, command: &[f64], dt: f64) -> Result<Vec<f64>, Error> {
    body.set_motors(command);
    body.step(dt).map_err(Error::Sim)?;
    let mut x = vec![0.0; body.sensors().len()];
    body.read_sensors(&mut x);
    Ok(x)
}

/// A ridge readout of `rows` onto up to two targets (the second may be a copy).
fn fit(rows: &[Vec<f64>], targets: &[[f64; 2]], ridge: f64) -> Result<Readout, Error> {
    Readout::fit_pinv(
        rows,
        targets,
        &ReadoutFit {
            rcond: None,
            ridge,
            standardise: true,
        },
    )
}

/// √mean(ŷ − y)² / std(y): 0 is perfect, 1 is as good as predicting the mean.
pub fn nrmse(prediction: &[f64], target: &[f64]) -> f64 {
    let n = target.len().max(1) as f64;
    let mean = target.iter().sum::<f64>() / n;
    let var = target.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n;
    let mse = prediction
        .iter()
        .zip(target)
        .map(|(p, y)| (p - y).powi(2))
        .sum::<f64>()
        / n;
    (mse / var).sqrt()
}

/// Runs a `mass-spring-*` task.
pub fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let common = MassSpringTask::from_params(&task.params)?;
    let mut m = Metrics::default();
    let body = network(task, sc.seed())?;
    m.add(
        "network.nodes",
        body.positions().len() as f64,
        "1",
        "point masses",
    );
    m.add(
        "network.fixed",
        body.fixed().iter().filter(|f| **f).count() as f64,
        "1",
        "nodes on the convex hull, fixed",
    );
    m.add(
        "network.springs",
        body.springs().len() as f64,
        "1",
        "springs (Delaunay edges): the readout's inputs",
    );
    m.add(
        "network.input_nodes",
        body.input_nodes().len() as f64,
        "1",
        "free nodes that receive the input force",
    );
    match task.kind.as_str() {
        "mass-spring-limit-cycle" => cycle::run(sc, task, &common, body, sink, &mut m)?,
        _ => filter::run(sc, task, &common, body, sink, &mut m)?,
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::nrmse;

    #[test]
    fn nrmse_is_zero_for_a_perfect_and_one_for_the_mean_prediction() {
        let y = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(nrmse(&y, &y), 0.0);
        assert!((nrmse(&[2.5; 4], &y) - 1.0).abs() < 1e-12);
    }
}
