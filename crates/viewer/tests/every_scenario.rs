//! Every closed-loop scenario of the catalog opens in the live lab, runs, and its session
//! saves as a scenario that reads back and replays to the same record (no window needed).

use somalab_core::Quiet;
use somalab_experiments::{catalog, Scenario};
use somalab_viewer::Lab;

#[test]
fn every_closed_loop_scenario_runs_live_and_its_session_replays() {
    let mut opened = 0;
    for (name, _) in catalog::list() {
        let sc = Scenario::parse(&catalog::load(&name).unwrap().0, &name, &[]).unwrap();
        if sc.task.is_some() {
            assert!(
                Lab::open(&name, &[]).is_err(),
                "{name}: a task has no live view"
            );
            continue;
        }
        let mut lab = Lab::open(&name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        for _ in 0..25 {
            lab.tick();
        }
        assert!(!lab.failed(), "{name}: {:?}", lab.message());
        assert!((lab.time() - 25.0 * sc.dt()).abs() < 1e-9, "{name}");
        let mut scene = somalab_core::Scene::default();
        lab.scene(&mut scene);
        let (replay, outcome) = lab.outcome().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(outcome.ticks, 25);
        // The saved scenario runs headless to the same recording, value for value.
        let mut exp = somalab_experiments::closed_loop::build(&replay).unwrap();
        let again = exp.run(replay.duration(), &mut Quiet).unwrap();
        assert_eq!(again.recording.rows(), outcome.recording.rows(), "{name}");
        for i in 0..again.recording.rows() {
            let (a, b) = (again.recording.row(i), outcome.recording.row(i));
            assert!(
                a.iter()
                    .zip(b.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "{name}: row {i} differs"
            );
        }
        opened += 1;
    }
    assert!(opened >= 20, "only {opened} closed-loop scenarios");
}

#[test]
fn a_refused_interaction_is_named_and_leaves_the_run_untouched() {
    use somalab_core::{Action, Target, Value};
    let mut lab = Lab::open("dep-pendulum", &[]).unwrap();
    lab.tick();
    let refused = [
        Action::Recall {
            name: "nothing".into(),
        },
        Action::Store {
            name: "../outside".into(),
        },
        Action::Set {
            target: Target::Brain,
            key: "kappa".into(),
            value: Value::Num(-1.0),
        },
        Action::Set {
            target: Target::Body,
            key: "stiffness".into(),
            value: Value::Num(1.0),
        },
    ];
    let mut plain = Lab::open("dep-pendulum", &[]).unwrap();
    plain.tick();
    for (a, said) in refused
        .into_iter()
        .zip(["nothing", "outside", "kappa", "stiffness"])
    {
        lab.say("");
        lab.act(a);
        lab.tick();
        plain.tick();
        let m = lab.message().unwrap_or_default().to_string();
        assert!(m.starts_with("refused") && m.contains(said), "{m}");
    }
    assert!(lab.interactions().is_empty());
    let (_, a) = lab.outcome().unwrap();
    let (_, b) = plain.outcome().unwrap();
    let last = a.recording.rows() - 1;
    assert_eq!(a.recording.row(last), b.recording.row(last));
}
