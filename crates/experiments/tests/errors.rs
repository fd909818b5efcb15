//! Errors a front-end can match: what is wrong comes as a variant with its parts, not as text.

use somalab_core::{Error, MemorySink, Quiet};
use somalab_experiments::scenario::Scenario;
use somalab_experiments::Report;

fn scenario(body: &str, brain: &str, extra: &str) -> Scenario {
    let text = format!(
        "[scenario]\nname = \"e\"\n[run]\nduration = 1.0\ncontrol_hz = 10.0\n\
         [body]\nkind = \"{body}\"\n[brain]\nkind = \"{brain}\"\n{extra}"
    );
    Scenario::parse(&text, "e.toml", &[]).unwrap()
}

#[test]
fn an_analysis_without_its_data_names_what_is_missing_and_the_fix() {
    // The readout brain records no Ĉ; the eigen analysis needs it.
    let sc = scenario(
        "oscillators",
        "readout",
        "[[analysis]]\nkind = \"eigen\"\nlast = 0.5\n",
    );
    let report = somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet).unwrap();
    let Report::Loop(lr) = report else {
        panic!("a closed loop")
    };
    match lr.analysis_error {
        Some(Error::Missing {
            needed_by,
            what,
            fix,
        }) => {
            assert_eq!(needed_by, "analysis `eigen`");
            assert!(what.contains("C_hat"), "{what}");
            assert!(fix.contains("[record] matrices"), "{fix}");
        }
        other => panic!("expected Error::Missing, got {other:?}"),
    }
}

#[test]
fn a_brain_that_does_not_fit_the_body_is_a_shape_or_a_bad_value() {
    // DEP cannot have more motors than raw sensors: the key and the bound are named.
    let sc = scenario("oscillators", "dep", "motors = 5\n");
    match somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet) {
        Err(Error::BadValue { key, .. }) => assert_eq!(key, "brain.motors"),
        other => panic!("expected a bad brain.motors, got {other:?}"),
    }
    // The developmental agent drives two joints; the soft arm has three pressures.
    let sc = scenario("soft_arm", "dev_agent", "");
    match somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet) {
        Err(Error::Shape {
            expected, found, ..
        }) => assert_eq!((expected, found), (2, 3)),
        other => panic!("expected a shape mismatch, got {other:?}"),
    }
}

#[test]
fn a_push_on_a_body_without_that_part_is_unsupported_or_named() {
    let sc = scenario(
        "kinematic_arm",
        "dep",
        "[[event]]\nat = 0.5\naction = \"push\"\npart = \"tip\"\nforce = [1.0, 0.0, 0.0]\nduration = 0.1\n",
    );
    match somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet) {
        Err(Error::Unsupported { what, .. }) => assert!(what.contains("tip"), "{what}"),
        other => panic!("expected Error::Unsupported, got {other:?}"),
    }
}
