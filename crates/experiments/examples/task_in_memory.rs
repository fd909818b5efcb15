//! A catalog experiment run through the library with an in-memory sink: no file is written.
//!
//! Runs the `som-ik-vqtam` task (VQTAM inverse kinematics of a 2R arm) with smaller maps, then
//! prints its metrics and the figures it drew. Run:
//! `cargo run -p somalab-experiments --example task_in_memory`.

use somalab_core::{MemorySink, Quiet};
use somalab_experiments::{catalog, scenario::Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (text, file) = catalog::load("som-ik-vqtam")?;
    let sc = Scenario::parse(&text, &file, &["task.sides=[4, 8]".into()])?;
    let mut sink = MemorySink::default();
    let report = somalab_experiments::run(&sc, &mut sink, &mut Quiet)?;
    let m = report.metrics();
    for name in m.names() {
        if let Some(v) = m.get(&name) {
            println!("{name} = {v:.4}");
        }
    }
    for (name, png) in &sink.figures {
        println!("figure {name}: {} bytes of PNG", png.len());
    }
    let coarse = m.get("vqtam.error_pct_reach.4x4").ok_or("metric missing")?;
    let fine = m.get("vqtam.error_pct_reach.8x8").ok_or("metric missing")?;
    // A lookup table's error falls like 1/√N: four times the nodes, about half the error.
    if fine >= 0.8 * coarse || !fine.is_finite() || sink.figures.is_empty() {
        return Err(format!("a finer map should be clearly better: {coarse} % → {fine} %").into());
    }
    Ok(())
}
