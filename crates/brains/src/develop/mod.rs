//! Developmental learning after Lee, Meng & Chao 2007 ("Developmental learning for autonomous
//! robots", RAS 55; our reading in docs/model/developmental.md): proprioceptive [`encoding`]s of a planar
//! 2-link arm, linked sensory/motor [`field_map`]s at three scales, novelty-driven attention
//! with habituation ([`agent`]), the [`plateau`] detector that lifts constraints, and the
//! behaviour-[`stages`] classifier. The agent sees joint angles, a touch flag and its own motor
//! extents; the arm and the table are the application's business.

pub mod agent;
pub mod brain;
pub mod encoding;
pub mod field_map;
pub mod params;
pub mod plateau;
pub mod stages;

pub use agent::{Action, AgentConfig, DevAgent, Outcome, Replay, StopReason, TrialRecord};
pub use brain::DevAgentBrain;
pub use encoding::{ArmGeometry, Calibration, Encoding};
pub use field_map::{Field, FieldKind, FieldMap};
pub use plateau::Plateau;
