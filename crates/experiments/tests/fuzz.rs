//! The fuzz harness of the hardening issue (README, "Reliability"): mutated catalog scenarios
//! and `--set` values through the parser, the closed loop's construction and a short run.
//! Each case must end in a clean input error or a run whose metrics are finite or say why they
//! have no value: never a panic.
//! `cargo test` runs a bounded number of cases; `SOMALAB_FUZZ_CASES=100000 cargo test --release
//! -p somalab-experiments --test fuzz` runs long.

use std::panic::{catch_unwind, AssertUnwindSafe};

use proptest::prelude::*;
use somalab_core::{Error, NullSink, Quiet};
use somalab_experiments::catalog;
use somalab_experiments::scenario::Scenario;

fn cases() -> u32 {
    std::env::var("SOMALAB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

/// Values a hostile user might write anywhere.
fn nasty() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        Just(toml::Value::Integer(0)),
        Just(toml::Value::Integer(-1)),
        Just(toml::Value::Integer(i64::MAX)),
        Just(toml::Value::Integer(i64::MIN)),
        Just(toml::Value::Integer(1 << 40)),
        Just(toml::Value::Float(1e308)),
        Just(toml::Value::Float(-1e308)),
        Just(toml::Value::Float(1e-308)),
        Just(toml::Value::Float(f64::NAN)),
        Just(toml::Value::Float(f64::INFINITY)),
        Just(toml::Value::Float(0.5)),
        Just(toml::Value::Boolean(true)),
        Just(toml::Value::String(String::new())),
        Just(toml::Value::String("../../x".into())),
        Just(toml::Value::String("/tmp/x".into())),
        Just(toml::Value::String("x0".into())),
        Just(toml::Value::Array(vec![])),
        Just(toml::Value::Array(vec![toml::Value::String("nope".into())])),
        Just(toml::Value::Array(vec![
            toml::Value::Float(5.0),
            toml::Value::Float(-1.0)
        ])),
        (-1e3f64..1e3).prop_map(toml::Value::Float),
        (-1000i64..1000).prop_map(toml::Value::Integer),
    ]
}

/// One change to a scenario document: replace a value, remove a key, or add a stray one.
#[derive(Debug, Clone)]
enum Mutation {
    Replace(usize, toml::Value),
    Remove(usize),
    Add(usize, String, toml::Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), nasty()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        1 => any::<usize>().prop_map(Mutation::Remove),
        1 => (any::<usize>(), "[a-z_]{1,12}", nasty()).prop_map(|(i, k, v)| Mutation::Add(i, k, v)),
    ]
}

/// The leaf tables of a document (tables and tables inside arrays of tables).
fn tables(doc: &mut toml::Table) -> Vec<&mut toml::Table> {
    let mut out = Vec::new();
    for (_, v) in doc.iter_mut() {
        match v {
            toml::Value::Table(t) => out.push(t),
            toml::Value::Array(a) => {
                for item in a.iter_mut() {
                    if let toml::Value::Table(t) = item {
                        out.push(t);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

fn apply(doc: &mut toml::Table, m: &Mutation) {
    let mut ts = tables(doc);
    if ts.is_empty() {
        return;
    }
    let n = ts.len();
    match m {
        Mutation::Replace(i, v) => {
            let t = &mut ts[i % n];
            let keys: Vec<String> = t.keys().cloned().collect();
            if !keys.is_empty() {
                t.insert(keys[(i / n) % keys.len()].clone(), v.clone());
            }
        }
        Mutation::Remove(i) => {
            let t = &mut ts[i % n];
            let keys: Vec<String> = t.keys().cloned().collect();
            if !keys.is_empty() {
                t.remove(&keys[(i / n) % keys.len()]);
            }
        }
        Mutation::Add(i, k, v) => {
            ts[i % n].insert(k.clone(), v.clone());
        }
    }
}

/// Parses, builds and (closed loops only, at most 0.3 s) runs `text`; returns the error, if
/// any. A panic fails the case.
fn exercise(text: &str, file: &str, sets: &[String]) -> Result<(), Error> {
    let sc = Scenario::parse(text, file, sets)?;
    if sc.task.is_some() {
        return Ok(());
    }
    let mut short = sets.to_vec();
    short.push(format!("run.duration={}", sc.duration().min(0.3)));
    let sc = Scenario::parse(text, file, &short)?;
    let report = somalab_experiments::run(&sc, &mut NullSink, &mut Quiet)?;
    if let somalab_experiments::Report::Loop(r) = &report {
        // A complete run's metric is a finite number, or has none and says why (class 3).
        if r.failure.is_none() && r.analysis_error.is_none() {
            for (name, why) in r.metrics.undefined() {
                assert!(
                    why.is_some(),
                    "{file} with {sets:?}: metric {name} has no value and no reason, with the run complete"
                );
            }
        }
    }
    Ok(())
}

fn check_case(text: &str, file: &str, sets: &[String]) -> Result<(), TestCaseError> {
    let result = catch_unwind(AssertUnwindSafe(|| exercise(text, file, sets)));
    match result {
        Err(_) => Err(TestCaseError::fail(format!(
            "panic on {file} with {sets:?}:\n{text}"
        ))),
        Ok(Err(e))
            if !e.is_input_error() && !matches!(e, Error::Sim(_) | Error::Numerical { .. }) =>
        {
            Err(TestCaseError::fail(format!(
                "{file} with {sets:?}: not an input error: {e:?}\n{text}"
            )))
        }
        Ok(_) => Ok(()),
    }
}

fn catalog_texts() -> Vec<(String, String, String)> {
    catalog::list()
        .into_iter()
        .map(|(name, _)| {
            let (text, file) = catalog::load(&name).unwrap();
            (name, text, file)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Class 1 and 4 of the hardening issue: a mutated catalog scenario is a clean error or a
    /// correct short run.
    #[test]
    fn mutated_catalog_scenarios_are_clean_errors_or_correct_runs(
        pick in any::<usize>(),
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let all = catalog_texts();
        let (_, text, file) = &all[pick % all.len()];
        let mut doc: toml::Table = text.parse().unwrap();
        for m in &mutations {
            apply(&mut doc, m);
        }
        let mutated = toml::to_string(&doc).unwrap_or_default();
        check_case(&mutated, file, &[])?;
    }

    /// `--set` values on any catalog scenario.
    #[test]
    fn set_values_are_clean_errors_or_correct_runs(
        pick in any::<usize>(),
        key in any::<usize>(),
        value in prop_oneof![
            Just("0".to_string()), Just("-1".to_string()), Just("1e308".to_string()),
            Just("nan".to_string()), Just("inf".to_string()), Just("\"\"".to_string()),
            Just("[1, 2]".to_string()), Just("true".to_string()), Just("x".to_string()),
            (-1e4f64..1e4).prop_map(|v| v.to_string()),
        ],
    ) {
        let all = catalog_texts();
        let (_, text, file) = &all[pick % all.len()];
        let doc: toml::Table = text.parse().unwrap();
        let mut keys = Vec::new();
        for section in ["run", "body", "brain", "record", "task", "bridge"] {
            if let Some(toml::Value::Table(t)) = doc.get(section) {
                keys.extend(t.keys().map(|k| format!("{section}.{k}")));
            }
        }
        keys.push("brain.no_such_key".into());
        let k = &keys[key % keys.len()];
        check_case(text, file, &[format!("{k}={value}")])?;
    }
}

/// A DEP brain on two oscillators, and its snapshot as JSON after a few seconds of learning.
fn dep_and_snapshot() -> (Box<dyn somalab_core::Brain>, String) {
    let (text, file) = catalog::load("dep-oscillators").unwrap();
    let sc = Scenario::parse(&text, &file, &["run.duration=3".into()]).unwrap();
    let mut exp = somalab_experiments::closed_loop::build(&sc).unwrap();
    exp.run(sc.duration(), &mut Quiet).unwrap();
    let json = exp.brain().snapshot().to_json();
    let context = somalab_experiments::kinds::BrainContext {
        n_sensors: 2,
        n_motors: Some(2),
        dt: sc.dt(),
        seed: 1,
    };
    let brain = somalab_experiments::kinds::brain("dep")
        .unwrap()
        .build(&sc.brain, &context)
        .unwrap();
    (brain, json)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// A damaged snapshot is refused or restored, never a panic; a restored brain acts finitely.
    #[test]
    fn damaged_snapshots_are_refused_or_restored(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6),
    ) {
        let (mut brain, json) = dep_and_snapshot();
        let mut bytes = json.into_bytes();
        for (at, b) in edits {
            let i = at % bytes.len();
            bytes[i] = b" 0123456789.-+eE,:[]{}\"nulltrue"[b as usize % 31];
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let s = somalab_core::Snapshot::from_json(&text, "fuzz.json")?;
            brain.restore(&s)?;
            let mut y = [0.0; 2];
            brain.step(&[0.1, -0.1], &mut y);
            Ok::<_, Error>(y)
        }));
        match outcome {
            Err(_) => return Err(TestCaseError::fail(format!("panic on snapshot {text}"))),
            Ok(Ok(y)) => prop_assert!(y.iter().all(|v| v.is_finite()), "{y:?} from {text}"),
            Ok(Err(e)) => prop_assert!(e.is_input_error(), "{e:?}"),
        }
    }
}

/// Numbers as a user might type them into a sweep spec.
fn spec_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-0".to_string()),
        Just("1e-300".to_string()),
        Just("1e300".to_string()),
        Just("5e-324".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("".to_string()),
        Just("1e-14".to_string()),
        Just("0.1".to_string()),
        (-1e6f64..1e6).prop_map(|v| v.to_string()),
        (-20i32..20).prop_map(|e| format!("1e{e}")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Sweep specs (`--grid`, `--range`, `--seeds`): a clean input error, or an axis within its
    /// bound whose values are told apart and read back as numbers; never a panic.
    #[test]
    fn sweep_specs_are_clean_errors_or_bounded_distinct_axes(
        parts in proptest::collection::vec(spec_number(), 1..4),
        sep in prop_oneof![Just(":"), Just(","), Just("..")],
        seeds in "[0-9]{0,22}(\\.\\.|,)?[0-9]{0,22}",
    ) {
        use somalab_experiments::sweep;
        let spec = parts.join(sep);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            (
                sweep::parse_axis(&format!("brain.kappa={spec}")),
                sweep::parse_range(&format!("brain.kappa={spec}")),
                sweep::parse_seeds(&seeds),
            )
        }));
        let Ok((axis, range, seeds)) = outcome else {
            return Err(TestCaseError::fail(format!("panic on {spec:?} / {seeds:?}")));
        };
        match axis {
            Ok(a) => {
                prop_assert!(!a.values.is_empty() && a.values.len() <= sweep::MAX_AXIS_VALUES);
                if sep == ":" && parts.len() == 3 {
                    let mut seen = std::collections::BTreeSet::new();
                    for v in &a.values {
                        prop_assert!(v.parse::<f64>().is_ok_and(f64::is_finite), "{v} from {spec}");
                        prop_assert!(seen.insert(v.clone()), "{v} twice from {spec}: {:?}", a.values);
                    }
                }
            }
            Err(e) => prop_assert!(e.is_input_error(), "{e:?}"),
        }
        if let Ok(r) = range {
            prop_assert!(r.lo.is_finite() && r.hi.is_finite() && r.lo < r.hi, "{r:?}");
        }
        match seeds {
            Ok(s) => prop_assert!(s.len() <= sweep::MAX_AXIS_VALUES),
            Err(e) => prop_assert!(e.is_input_error()),
        }
    }

    /// The analyses' numerics on any R: the spectrum of a matrix with entries from 1e-300 to
    /// 1e300, NaN and infinity among them, ends at once, finite or without value.
    #[test]
    fn the_spectrum_of_any_matrix_ends_finite_or_without_value(
        n in 1usize..12,
        entries in proptest::collection::vec(prop_oneof![
            4 => -1.0f64..1.0,
            1 => Just(0.0),
            1 => Just(1e-300),
            1 => Just(1e300),
            1 => Just(-1e300),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => -1e-12f64..1e-12,
        ], 144),
    ) {
        let r = &entries[..n * n];
        let started = std::time::Instant::now();
        if let Some(ev) = somalab_analysis::spectrum::eigenvalues(r, n) {
            prop_assert_eq!(ev.len(), n);
            prop_assert!(ev.iter().all(|e| e.0.is_finite() && e.1.is_finite()), "{ev:?}");
        }
        prop_assert!(started.elapsed().as_secs() < 5, "{:?}", started.elapsed());
    }
}
