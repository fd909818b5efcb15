//! somalab, the application: scenario files → experiments → run directories with records,
//! metrics and the papers' figures; the scenario catalog; `somalab brain run` for recorded data.

pub mod analyses;
pub mod bench;
pub mod brain_cmd;
pub mod catalog;
pub mod figs;
pub mod run;
pub mod rundir;
pub mod scenario;
pub mod som_cmd;
pub mod tasks;
