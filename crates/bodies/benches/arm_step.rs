//! One 10 ms control period (10 physics substeps) of the muscle arm, with and without the
//! pendulum, against the servo-oscillator bank as a cheap reference.

use std::collections::BTreeMap;

use criterion::{criterion_group, criterion_main, Criterion};
use somalab_bodies::build_body;
use somalab_core::Value;

fn arm_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("body_tick_10ms");
    for (kind, object) in [
        ("muscle_arm", "pendulum"),
        ("muscle_arm", "none"),
        ("oscillators", ""),
    ] {
        let mut given = BTreeMap::new();
        if !object.is_empty() {
            given.insert("object".to_string(), Value::Text(object.into()));
        }
        let mut body = build_body(kind, &given, 1).expect("valid body");
        let n = body.motors().len();
        let mut y = vec![0.0; n];
        let mut k = 0usize;
        group.bench_function(
            format!("{kind}{}{object}", if object.is_empty() { "" } else { "/" }),
            |b| {
                b.iter(|| {
                    for (i, v) in y.iter_mut().enumerate() {
                        *v = 0.2 * ((k + 3 * i) as f64 * 0.02).sin();
                    }
                    body.set_motors(&y);
                    body.step(0.01).expect("stable");
                    k += 1;
                })
            },
        );
    }
    group.finish();
}

// criterion's macro generates an undocumented function.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, arm_step);
}
criterion_main!(group::benches);
