//! Hardening, class 1 of issue 18 ("panics on values that check accepts"): every closed-loop
//! catalog scenario, cut far shorter than its analyses expect, either reports or fails with an
//! error; it never panics or aborts on an analysis window the run does not fill.

use somalab_core::{MemorySink, Quiet};
use somalab_experiments::{catalog, scenario::Scenario};

#[test]
fn analyses_of_runs_shorter_than_their_windows_never_panic() {
    let mut runs = 0;
    for (name, _) in catalog::list() {
        let (text, file) = catalog::load(&name).unwrap();
        for duration in ["0.05", "2"] {
            let sets = vec![format!("run.duration={duration}")];
            let Ok(sc) = Scenario::parse(&text, &file, &sets) else {
                continue; // a task scenario takes no [run] duration
            };
            if sc.task.is_some() {
                continue;
            }
            // Ok or Err are both answers; a panic fails the test.
            let _ = somalab_experiments::run(&sc, &mut MemorySink::default(), &mut Quiet);
            runs += 1;
        }
    }
    assert!(runs >= 40, "only {runs} short runs");
}
