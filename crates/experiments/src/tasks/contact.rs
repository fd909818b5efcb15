//! `som-contact` (Cervera et al. 1996, review §7.2, row #19; docs/model/som.md §2.11): a 2-D SOM on the
//! 6-D wrist wrench of peg-in-hole contacts. Nodes take the majority label of the training
//! samples they win (empty nodes: the nearest labelled node on the lattice); a sample's state is
//! its winner's label. A sample farther from its winner than the 99th percentile of the
//! training quantization distances is an unknown state.

use somalab_analysis::figures;
use somalab_bodies::peg_contact::{ContactModel, STATES};
use somalab_brains::som::{Lattice, Som, Topology};
use somalab_core::{Error, Rng, Sink};

use crate::config::{Scenario, Section};
use somalab_core::Metrics;

fn distance(som: &Som, x: &[f64]) -> (usize, f64) {
    let c = som.winner(x);
    (
        c,
        som.node(c)
            .iter()
            .zip(x)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt(),
    )
}

pub(super) fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let tp = super::SomContactTask::from_params(&task.params)?;
    let model = ContactModel::default();
    let mut rng = Rng::new(sc.seed());
    let per_state = tp.samples_per_state as usize;
    let k = STATES.len();
    let draw = |n: usize, rng: &mut Rng| -> (Vec<f64>, Vec<usize>) {
        let mut x = Vec::new();
        let mut y = Vec::new();
        for s in 0..k {
            for _ in 0..n {
                x.extend(model.wrench(s, rng));
                y.push(s);
            }
        }
        (x, y)
    };
    let (train, train_y) = draw(per_state, &mut rng);
    let (test, test_y) = draw(per_state / 2, &mut rng);
    let unknown: Vec<f64> = (0..per_state / 2)
        .flat_map(|_| model.wrench(k, &mut rng))
        .collect();
    // Forces in units of 10 N, torques in units of 10 N × 0.05 m (a characteristic length), so
    // that forces and torques are commensurate. A per-component z-score would blow the
    // noise-only components (F_y, T_x, T_z of this planar model) up to unit variance.
    let scale = |x: &[f64]| -> Vec<f64> {
        x.chunks(6)
            .flat_map(|r| {
                [
                    r[0] / 10.0,
                    r[1] / 10.0,
                    r[2] / 10.0,
                    r[3] / 0.5,
                    r[4] / 0.5,
                    r[5] / 0.5,
                ]
            })
            .collect()
    };
    let (train, test, unknown) = (scale(&train), scale(&test), scale(&unknown));
    let side = tp.side as usize;
    let lattice = Lattice::new(side, side, Topology::Rectangular, false)?;
    let mut som = super::square_map(side, 6, 0.5)?;
    som.init_random_samples(&train, &mut rng);
    let steps = tp.steps as usize;
    let n = train_y.len();
    let order: Vec<usize> = (0..steps)
        .map(|_| ((rng.uniform() * n as f64) as usize).min(n - 1))
        .collect();
    som.train(&train, &order)?;
    // Majority labels, then the nearest labelled node for empty ones.
    let mut votes = vec![vec![0usize; k]; lattice.len()];
    let mut train_dist = Vec::with_capacity(n);
    for (x, &y) in train.chunks(6).zip(&train_y) {
        let (c, d) = distance(&som, x);
        votes[c][y] += 1;
        train_dist.push(d);
    }
    let own: Vec<Option<usize>> = votes
        .iter()
        .map(|v| {
            v.iter()
                .enumerate()
                .max_by_key(|(_, c)| **c)
                .filter(|(_, c)| **c > 0)
                .map(|(s, _)| s)
        })
        .collect();
    let labels: Vec<usize> = (0..lattice.len())
        .map(|i| {
            own[i].unwrap_or_else(|| {
                (0..lattice.len())
                    .filter(|&j| own[j].is_some())
                    .min_by(|&a, &b| lattice.distance(i, a).total_cmp(&lattice.distance(i, b)))
                    .and_then(|j| own[j])
                    .unwrap_or(0)
            })
        })
        .collect();
    train_dist.sort_by(f64::total_cmp);
    let threshold = train_dist[((0.99 * n as f64) as usize).min(n - 1)];
    let mut correct = 0;
    let mut false_alarms = 0;
    let mut confusion = vec![0.0; k * k];
    for (x, &y) in test.chunks(6).zip(&test_y) {
        let (c, d) = distance(&som, x);
        correct += usize::from(labels[c] == y);
        false_alarms += usize::from(d > threshold);
        confusion[y * k + labels[c]] += 1.0;
    }
    let detected = unknown
        .chunks(6)
        .filter(|x| distance(&som, x).1 > threshold)
        .count();
    let accuracy = correct as f64 / test_y.len() as f64;
    let detection = detected as f64 / (unknown.len() / 6) as f64;
    let false_alarm = false_alarms as f64 / test_y.len() as f64;
    let mut m = Metrics::default();
    m.add(
        "contact.accuracy",
        accuracy,
        "1",
        "share of held-out samples whose winner's label is their contact state",
    );
    m.add(
        "contact.unknown_detection_rate",
        detection,
        "1",
        "share of unknown-state samples beyond the 99th percentile of training distances",
    );
    m.add(
        "contact.false_alarm_rate",
        false_alarm,
        "1",
        "share of known held-out samples flagged unknown",
    );
    m.add(
        "contact.unknown_detected",
        f64::from(u8::from(detection >= 0.5)),
        "1",
        "1 when most unknown-state samples are flagged",
    );
    for s in 0..k {
        let row: f64 = confusion[s * k..(s + 1) * k].iter().sum();
        confusion[s * k..(s + 1) * k]
            .iter_mut()
            .for_each(|v| *v /= row.max(1.0));
    }
    let file1 = "confusion";
    crate::out::figure(
        sink,
        format!("{file1}.png"),
        figures::heatmaps(
            &format!("{} — confusion between contact states", sc.name),
            &[figures::Heat {
                label: format!("accuracy {:.3}", accuracy),
                rows: k,
                cols: k,
                data: &confusion,
                axes: ("map label", "true state"),
            }],
        ),
    )?;
    let label_map: Vec<f64> = labels
        .iter()
        .map(|&l| l as f64 - (k as f64 - 1.0) / 2.0)
        .collect();
    let file2 = "label_map";
    crate::out::figure(
        sink,
        format!("{file2}.png"),
        figures::heatmaps(
            &format!("{} — contact state of each node", sc.name),
            &[figures::Heat {
                label: format!("{side}×{side} map"),
                rows: side,
                cols: side,
                data: &label_map,
                axes: ("column", "row"),
            }],
        ),
    )?;
    Ok(m)
}
