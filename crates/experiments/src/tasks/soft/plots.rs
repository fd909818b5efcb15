//! The figures of the soft-arm experiments: [E18]'s three-panel plot and the tip path.

use somalab_analysis::figures::{self, Trace};
use somalab_core::Error;

use super::protocol::Sample;

fn trace(name: &str, pts: Vec<(f64, f64)>, dashed: bool) -> Trace {
    Trace {
        name: name.into(),
        points: pts,
        dashed,
    }
}

/// x, y over time (output solid, target dashed), M₁..M₃ over time, and output vs target in
/// the plane; time is τ of the phase shown.
pub fn three_panel(title: &str, samples: &[Sample]) -> Result<Vec<u8>, Error> {
    let series = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        samples
            .iter()
            .enumerate()
            .map(|(t, s)| (t as f64, f(s)))
            .collect()
    };
    let outputs = vec![
        trace("x", series(&|s| s.output[0]), false),
        trace("y", series(&|s| s.output[1]), false),
        trace("x target", series(&|s| s.target[0]), true),
        trace("y target", series(&|s| s.target[1]), true),
    ];
    let pressures = (0..3)
        .map(|i| trace(&format!("M{}", i + 1), series(&|s| s.command[i]), false))
        .collect::<Vec<_>>();
    let plane = vec![
        trace(
            "output",
            samples.iter().map(|s| (s.output[0], s.output[1])).collect(),
            false,
        ),
        trace(
            "target",
            samples.iter().map(|s| (s.target[0], s.target[1])).collect(),
            true,
        ),
    ];
    figures::three_panel(title, "step", &outputs, &pressures, &plane).map_err(|e| Error::Figure {
        name: title.into(),
        message: e.to_string(),
    })
}

/// The tip's horizontal path (ground truth), mm.
pub fn tip_path(title: &str, samples: &[Sample]) -> Result<Vec<u8>, Error> {
    figures::path2d(
        title,
        "tip x (mm)",
        "tip y (mm)",
        &[(
            "tip".into(),
            samples
                .iter()
                .map(|s| (1e3 * s.tip[0], 1e3 * s.tip[1]))
                .collect(),
        )],
    )
    .map_err(|e| Error::Figure {
        name: title.into(),
        message: e.to_string(),
    })
}
