//! The agent's parameters, declared once: the `dev-*` tasks and the `dev_agent` brain both add
//! them to their registries and read them back into an [`AgentConfig`].

use somalab_core::{Error, Params, Registry};

use super::agent::{AgentConfig, Replay};
use super::encoding::{Encoding, ENCODING_NAMES};

somalab_core::typed_params! {
    /// The agent's keys (docs/model/developmental.md §3.1 defaults).
    pub struct AgentParams in "task" {
        encoding: String = choice("joint", ENCODING_NAMES), "proprioceptive encoding of the sensory maps (dev-encodings runs all four)";
        driving: String = choice("medium", &["small", "medium", "large"]), "map that drives the actions (dev-scales starts from large)";
        sheet: f64 = num(320.0, 10.0, 100_000.0, "1"), "side of the map sheets";
        small: f64 = num(10.0, 0.01, 1e6, "1"), "field diameter of the small map";
        medium: f64 = num(20.0, 0.01, 1e6, "1"), "field diameter of the medium map";
        large: f64 = num(40.0, 0.01, 1e6, "1"), "field diameter of the large map";
        spacing_ratio: f64 = num(0.5, 1e-3, 1e6, "1"), "lattice spacing in field diameters";
        replay: String = choice("field_centre", &["field_centre", "stored_value"]), "what a directed action aims at";
        contact_window: i64 = int(10, 1, 10_000, "trials"), "plateau window that lifts contact sensing";
        scale_window: i64 = int(5, 1, 10_000, "trials"), "plateau window that switches to a finer map (dev-scales)";
        eta: f64 = num(0.5, 0.0, 1.0, "1"), "habituation η of an attended or revisited field";
        eta_neighbour: f64 = num(0.25, 0.0, 1.0, "1"), "habituation of the support set";
        novelty_decay: f64 = num(0.35, 0.0, 1.0, "1"), "novelty decay λ_ν per trial";
        recovery: f64 = num(0.9, 0.0, 1.0, "1"), "habituation recovery ρ per trial";
        sigma_touch: f64 = num(0.6, 0.0, 10.0, "1"), "salience σ of a touch";
        sigma_decay: f64 = num(0.85, 0.0, 1.0, "1"), "salience decay γ_σ per familiar touch";
        attention_threshold: f64 = num(0.4, 0.0, 10.0, "1"), "excitation θ_act that attracts a directed action";
    }
}

/// Adds the agent's keys to `r`.
pub fn with_agent_params(mut r: Registry) -> Registry {
    r.specs.extend(AgentParams::specs());
    r
}

/// The agent configuration of resolved parameters that include [`with_agent_params`]'s keys.
pub fn agent_config(p: &Params, seed: u64) -> Result<AgentConfig, Error> {
    let p = &AgentParams::from_params(p)?;
    Ok(AgentConfig {
        encoding: Encoding::from_name(p.encoding.as_str())?,
        sheet: p.sheet,
        diameters: [p.small, p.medium, p.large],
        spacing_ratio: p.spacing_ratio,
        driving: match p.driving.as_str() {
            "small" => 0,
            "large" => 2,
            _ => 1,
        },
        eta: p.eta,
        eta_neighbour: p.eta_neighbour,
        novelty_decay: p.novelty_decay,
        recovery: p.recovery,
        sigma_touch: p.sigma_touch,
        sigma_decay: p.sigma_decay,
        attention_threshold: p.attention_threshold,
        replay: if p.replay.as_str() == "stored_value" {
            Replay::StoredValue
        } else {
            Replay::FieldCentre
        },
        contact_window: p.contact_window as usize,
        scale_window: p.scale_window as usize,
        seed,
        ..Default::default()
    })
}
