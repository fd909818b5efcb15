//! From a recording to the numbers and figures of the papers (docs/model/dep.md §8): eigen-spectra of the
//! controller's response matrix, local Lyapunov exponents, ‖ΔC‖ per second, Hilbert phase,
//! force–motor time lag, dominant frequency, and the shape of a planar path.

pub mod figures;
pub mod frequency;
pub mod hilbert;
pub mod lag;
pub mod orbit;
pub mod path;
pub mod render;
pub mod spectrum;
pub mod spread_figure;
pub mod stats;
pub mod sweep_figures;
