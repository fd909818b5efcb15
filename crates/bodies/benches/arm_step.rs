//! One 10 ms control period (10 physics substeps) of the muscle arm with each of its objects
//! (pendulum, slosh bottles, wheel, brush and table) and with the camera, against the arm alone
//! and the servo-oscillator bank as cheap references.

use std::collections::BTreeMap;

use criterion::{criterion_group, criterion_main, Criterion};
use somalab_bodies::{muscle_arm, oscillators};
use somalab_core::{Body, Value};

fn arm_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("body_tick_10ms");
    for (kind, object) in [
        ("muscle_arm", "pendulum"),
        ("muscle_arm", "none"),
        ("muscle_arm", "bottle_horizontal"),
        ("muscle_arm", "bottle_vertical"),
        ("muscle_arm", "wheel_parallel"),
        ("muscle_arm", "brush"),
        ("muscle_arm", "camera"),
        ("oscillators", ""),
    ] {
        let mut given = BTreeMap::new();
        if object == "camera" {
            given.insert("object".to_string(), Value::Text("none".into()));
            given.insert("camera".to_string(), Value::Bool(true));
        } else if !object.is_empty() {
            given.insert("object".to_string(), Value::Text(object.into()));
        }
        let mut body: Box<dyn Body> = match kind {
            "muscle_arm" => {
                let p = muscle_arm::registry().resolve(&given).expect("valid body");
                Box::new(muscle_arm::MuscleArm::new(&p, 1).expect("valid body"))
            }
            _ => {
                let p = oscillators::registry().resolve(&given).expect("valid body");
                Box::new(oscillators::Oscillators::new(&p, 1).expect("valid body"))
            }
        };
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
