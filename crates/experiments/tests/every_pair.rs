//! Every brain kind on every body kind, by configuration alone: each pair either runs (commands
//! finite and within [−1, 1], the body's state finite) or is refused before the run with an
//! error that names what does not fit. No pair panics.

use std::collections::BTreeMap;

use somalab_core::{Error, MemorySink, Quiet, Value};
use somalab_experiments::kinds;
use somalab_experiments::scenario::Scenario;
use somalab_experiments::Report;

/// What a body kind needs besides its defaults: the MJCF body a model file (the example's).
fn given(body: &str) -> BTreeMap<String, Value> {
    let mut p = BTreeMap::new();
    if body == "mjcf" {
        p.insert("model".into(), Value::Text(example_model()));
    }
    p
}

fn example_model() -> String {
    format!(
        "{}/../../examples/mjcf/two-link.xml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// Pairs refused by design, from the body's channel counts, and the words the error must hold;
/// a body this build lacks (MuJoCo's, without the `mujoco` feature) is refused with its set-up.
fn refusal(body: &str, brain: &str) -> Option<&'static str> {
    let b = match kinds::body(body).unwrap().build(&given(body), 1) {
        Ok(b) => b,
        Err(Error::Unsupported { .. }) => return Some("scripts/setup-mujoco.sh"),
        Err(e) => panic!("{body}: {e}"),
    };
    let (sensors, motors) = (b.sensors().len(), b.motors().len());
    match brain {
        // The agent reads two joint angles (and a touch) and drives two joints.
        "dev_agent" if !(2..=3).contains(&sensors) || motors != 2 => Some("developmental agent"),
        _ => None,
    }
}

#[test]
fn every_brain_drives_every_body_or_says_why_not() {
    let mut ran = 0;
    for body_kind in kinds::BODIES {
        for brain_kind in kinds::BRAINS {
            let pair = format!("{} × {}", brain_kind.name, body_kind.name);
            let model = if body_kind.name == "mjcf" {
                format!("model = \"{}\"\n", example_model())
            } else {
                String::new()
            };
            let text = format!(
                "[scenario]\nname = \"pair\"\n[run]\nduration = 10.0\ncontrol_hz = 10.0\n\
                 [body]\nkind = \"{}\"\n{model}[brain]\nkind = \"{}\"\n",
                body_kind.name, brain_kind.name
            );
            let sc =
                Scenario::parse(&text, "pair.toml", &[]).unwrap_or_else(|e| panic!("{pair}: {e}"));
            let mut sink = MemorySink::default();
            let report = match somalab_experiments::run(&sc, &mut sink, &mut Quiet) {
                Ok(r) => r,
                Err(e) => {
                    let want = refusal(body_kind.name, brain_kind.name)
                        .unwrap_or_else(|| panic!("{pair} refused: {e}"));
                    assert!(
                        matches!(
                            e,
                            Error::Shape { .. }
                                | Error::BadValue { .. }
                                | Error::Unsupported { .. }
                        ),
                        "{pair}: {e:?}"
                    );
                    assert!(e.to_string().contains(want), "{pair}: {e}");
                    continue;
                }
            };
            assert!(
                refusal(body_kind.name, brain_kind.name).is_none(),
                "{pair} should have been refused"
            );
            let Report::Loop(lr) = report else {
                panic!("{pair} is a closed loop")
            };
            assert!(lr.failure.is_none(), "{pair}: {:?}", lr.failure);
            let rec = &sink.outcome.as_ref().unwrap().recording;
            assert_eq!(
                rec.rows(),
                100,
                "{pair}: 10 s at 10 Hz (the soft arm's control rate)"
            );
            for y in rec.indexed_columns("y") {
                let v = rec.column(&y).unwrap();
                assert!(
                    v.iter().all(|c| c.is_finite() && c.abs() <= 1.0),
                    "{pair}: command {y} leaves [−1, 1]"
                );
            }
            ran += 1;
        }
    }
    assert!(ran >= kinds::BODIES.len() * 3, "only {ran} pairs ran");
}
