//! The scenario catalog: one TOML file per paper experiment, compiled into the binary so that
//! `somalab run NAME` works from anywhere. A path to a `.toml` file works too.

use somalab_core::suggest::nearest;
use somalab_core::Error;

use crate::scenario::Scenario;

/// A catalog entry: `scenarios/NAME.toml`, compiled in.
macro_rules! entry {
    ($name:literal) => {
        (
            $name,
            include_str!(concat!("../../../scenarios/", $name, ".toml")),
        )
    };
}

/// `(name, file text)` of every catalog scenario.
pub const CATALOG: &[(&str, &str)] = &[
    entry!("dep-pendulum"),
    entry!("dep-pendulum-planar"),
    entry!("dep-rest"),
    entry!("dep-oscillators"),
    entry!("dep-delay-oscillators"),
    entry!("dep-pendulum-released"),
    entry!("dep-handshake"),
    entry!("dep-handshake-frozen"),
    entry!("dep-handshake-protocol"),
    entry!("dep-wheel-frontal"),
    entry!("dep-wheel-parallel"),
    entry!("dep-bottle-horizontal"),
    entry!("dep-bottle-vertical"),
    entry!("dep-wipe"),
    entry!("dep-wipe-recall"),
    entry!("dep-camera-rotate"),
    entry!("dep-dummy-fist"),
    entry!("dep-soft-arm"),
    entry!("dep-dev-arm"),
    entry!("readout-soft-arm"),
    entry!("dev-agent-arm"),
    entry!("llm-reach-arm"),
    entry!("som-ik-psom"),
    entry!("som-ik-vqtam"),
    entry!("som-path"),
    entry!("som-servo-repeat"),
    entry!("som-adapt"),
    entry!("som-redundant"),
    entry!("som-dynamics"),
    entry!("som-contact"),
    entry!("som-servo-llm"),
    entry!("soft-circle"),
    entry!("soft-clamp"),
    entry!("soft-weight-after"),
    entry!("soft-weight-both"),
    entry!("soft-weight-removed"),
    entry!("soft-axial"),
    entry!("soft-oval"),
    entry!("soft-spiral"),
    entry!("soft-tip-path"),
    entry!("soft-inverse-model"),
    entry!("soft-ablation"),
    entry!("soft-trio"),
    entry!("soft-return-map"),
    entry!("soft-online"),
    entry!("mass-spring-filter"),
    entry!("mass-spring-limit-cycle"),
    entry!("dev-stages"),
    entry!("dev-scales"),
    entry!("dev-encodings"),
    entry!("dev-tall-objects"),
    entry!("dev-field-size"),
    entry!("dev-robustness"),
    entry!("dev-spindle"),
];

/// Text and display name of a catalog entry or a scenario file.
pub fn load(name_or_path: &str) -> Result<(String, String), Error> {
    if let Some((_, text)) = CATALOG.iter().find(|(n, _)| *n == name_or_path) {
        return Ok((text.to_string(), format!("{name_or_path}.toml")));
    }
    let p = std::path::Path::new(name_or_path);
    if p.extension().is_some_and(|e| e == "toml") || p.exists() {
        let text = somalab_core::limits::read_text(p, somalab_core::limits::FILE_BYTES)?;
        return Ok((text, name_or_path.to_string()));
    }
    Err(Error::BadValue {
        key: "scenario".into(),
        value: format!("\"{name_or_path}\""),
        expected: match nearest(name_or_path, CATALOG.iter().map(|c| c.0)) {
            Some(s) => format!(
                "a catalog name (did you mean `{s}`? `somalab list` shows all) or a .toml file"
            ),
            None => "a catalog name (`somalab list` shows all) or a path to a .toml file".into(),
        },
    })
}

/// `(name, description)` of every catalog entry.
pub fn list() -> Vec<(String, String)> {
    CATALOG
        .iter()
        .map(|(n, t)| {
            let d = Scenario::parse(t, n, &[])
                .map(|s| s.description)
                .unwrap_or_else(|e| format!("(broken: {e})"));
            (n.to_string(), d)
        })
        .collect()
}
