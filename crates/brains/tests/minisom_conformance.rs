//! MiniSom conformance (docs/model/som.md §6.1): given MiniSom 2.3.6's training matrix, start codebook and
//! sample order, the online map reproduces MiniSom's final codebook to 1e-12 on rectangular and
//! hexagonal lattices with the default (asymptotic) and the linear schedules, and the quality
//! metrics match MiniSom's to 1e-9. Fixtures: `scripts/make-minisom-fixtures.sh`.

use somalab_brains::som::lattice::Adjacency;
use somalab_brains::som::{metrics, Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/minisom");

/// A fixture: its header and its numbers, row after row.
fn csv(name: &str) -> (Vec<String>, Vec<f64>) {
    let mut r = csv::Reader::from_path(format!("{DIR}/{name}")).unwrap();
    let cols = r
        .headers()
        .unwrap()
        .iter()
        .map(|c| c.trim().to_string())
        .collect();
    let data = r
        .records()
        .flat_map(|row| {
            row.unwrap()
                .iter()
                .map(|v| v.trim().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    (cols, data)
}

fn run_case(topology: &str, decay: &str) {
    let (cols, data) = csv("tr.csv");
    let d = cols.len();
    let order: Vec<usize> = std::fs::read_to_string(format!("{DIR}/order.txt"))
        .unwrap()
        .lines()
        .map(|l| l.trim().parse().unwrap())
        .collect();
    let topo = if topology == "hexagonal" {
        Topology::Hexagonal
    } else {
        Topology::Rectangular
    };
    let (eta_schedule, sigma_schedule) = if decay == "lin" {
        (Schedule::LinearToZero, Schedule::LinearToOne)
    } else {
        (Schedule::Asymptotic, Schedule::Asymptotic)
    };
    let cfg = SomConfig {
        lattice: Lattice::new(6, 5, topo, false).unwrap(),
        dim: d,
        learning_rate: 0.5,
        sigma: 2.0,
        neighborhood: Neighborhood::Gaussian,
        eta_schedule,
        sigma_schedule,
    };
    let mut som = Som::new(cfg).unwrap();
    let case = format!("{topology}-{decay}");
    som.set_weights(&csv(&format!("init-{case}.csv")).1)
        .unwrap();
    som.train(&data, &order).unwrap();
    let expected = csv(&format!("final-{case}.csv")).1;
    let worst = som
        .weights()
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12, "{case}: max |W − W_minisom| = {worst:e}");

    let table = std::fs::read_to_string(format!("{DIR}/expected.csv")).unwrap();
    let row: Vec<f64> = table
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{case},")))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let qe = metrics::quantization_error(&som, &data);
    assert!((qe - row[0]).abs() < 1e-9, "{case}: QE {qe} vs {}", row[0]);
    let te = metrics::topographic_error(&som, &data, som.config().lattice.default_adjacency());
    assert!((te - row[1]).abs() < 1e-9, "{case}: TE {te} vs {}", row[1]);
    let msqe = metrics::mean_squared_quantization_error(&som, &data);
    assert!(
        (msqe - row[4]).abs() < 1e-9,
        "{case}: MSQE {msqe} vs {}",
        row[4]
    );
    if topo == Topology::Rectangular {
        let te4 = metrics::topographic_error(&som, &data, Adjacency::Four);
        assert!(
            (te4 - row[2]).abs() < 1e-9,
            "{case}: TE_4 {te4} vs {}",
            row[2]
        );
    }
}

#[test]
fn rectangular_asymptotic() {
    run_case("rectangular", "asym");
}

#[test]
fn rectangular_linear() {
    run_case("rectangular", "lin");
}

#[test]
fn hexagonal_asymptotic() {
    run_case("hexagonal", "asym");
}

#[test]
fn hexagonal_linear() {
    run_case("hexagonal", "lin");
}
