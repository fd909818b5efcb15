//! somalab, the command line: clap, the catalog, run directories (a [`dirsink::DirSink`] over
//! the library's experiments), progress and reports. The science lives in the library crates;
//! this crate names no body, brain or task kind.

pub mod bench;
pub mod brain_cmd;
pub mod bridge_cmd;
pub mod csvio;
pub mod dirsink;
pub mod render_cmd;
pub mod run;
pub mod rundir;
pub mod som_cmd;
pub mod sweep;
