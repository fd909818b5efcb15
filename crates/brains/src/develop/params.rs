//! The agent's parameters, declared once: the `dev-*` tasks and the `dev_agent` brain both add
//! them to their registries and read them back into an [`AgentConfig`].

use somalab_core::{Error, ParamSpec, Params, Registry};

use super::agent::{AgentConfig, Replay};
use super::encoding::{Encoding, ENCODING_NAMES};

/// Adds the agent's keys (docs/model/developmental.md §3.1 defaults) to `r`.
#[rustfmt::skip]
pub fn with_agent_params(r: Registry) -> Registry {
    r.with(ParamSpec::choice("encoding", "joint", ENCODING_NAMES, "proprioceptive encoding of the sensory maps (dev-encodings runs all four)"))
        .with(ParamSpec::choice("driving", "medium", &["small", "medium", "large"], "map that drives the actions (dev-scales starts from large)"))
        .with(ParamSpec::num("sheet", 320.0, 10.0, 100_000.0, "1", "side of the map sheets"))
        .with(ParamSpec::num("small", 10.0, 0.01, 1e6, "1", "field diameter of the small map"))
        .with(ParamSpec::num("medium", 20.0, 0.01, 1e6, "1", "field diameter of the medium map"))
        .with(ParamSpec::num("large", 40.0, 0.01, 1e6, "1", "field diameter of the large map"))
        .with(ParamSpec::num("spacing_ratio", 0.5, 1e-3, 1e6, "1", "lattice spacing in field diameters"))
        .with(ParamSpec::choice("replay", "field_centre", &["field_centre", "stored_value"], "what a directed action aims at"))
        .with(ParamSpec::int("contact_window", 10, 1, 10_000, "trials", "plateau window that lifts contact sensing"))
        .with(ParamSpec::int("scale_window", 5, 1, 10_000, "trials", "plateau window that switches to a finer map (dev-scales)"))
        .with(ParamSpec::num("eta", 0.5, 0.0, 1.0, "1", "habituation η of an attended or revisited field"))
        .with(ParamSpec::num("eta_neighbour", 0.25, 0.0, 1.0, "1", "habituation of the support set"))
        .with(ParamSpec::num("novelty_decay", 0.35, 0.0, 1.0, "1", "novelty decay λ_ν per trial"))
        .with(ParamSpec::num("recovery", 0.9, 0.0, 1.0, "1", "habituation recovery ρ per trial"))
        .with(ParamSpec::num("sigma_touch", 0.6, 0.0, 10.0, "1", "salience σ of a touch"))
        .with(ParamSpec::num("sigma_decay", 0.85, 0.0, 1.0, "1", "salience decay γ_σ per familiar touch"))
        .with(ParamSpec::num("attention_threshold", 0.4, 0.0, 10.0, "1", "excitation θ_act that attracts a directed action"))
}

/// The agent configuration of resolved parameters that include [`with_agent_params`]'s keys.
pub fn agent_config(p: &Params, seed: u64) -> Result<AgentConfig, Error> {
    Ok(AgentConfig {
        encoding: Encoding::from_name(p.text("encoding"))?,
        sheet: p.num("sheet"),
        diameters: [p.num("small"), p.num("medium"), p.num("large")],
        spacing_ratio: p.num("spacing_ratio"),
        driving: match p.text("driving") {
            "small" => 0,
            "large" => 2,
            _ => 1,
        },
        eta: p.num("eta"),
        eta_neighbour: p.num("eta_neighbour"),
        novelty_decay: p.num("novelty_decay"),
        recovery: p.num("recovery"),
        sigma_touch: p.num("sigma_touch"),
        sigma_decay: p.num("sigma_decay"),
        attention_threshold: p.num("attention_threshold"),
        replay: if p.text("replay") == "stored_value" {
            Replay::StoredValue
        } else {
            Replay::FieldCentre
        },
        contact_window: p.int("contact_window") as usize,
        scale_window: p.int("scale_window") as usize,
        seed,
        ..Default::default()
    })
}
