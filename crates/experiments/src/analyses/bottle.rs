//! The bottle analysis (Der & Martius 2017 §3.5, Fig. 7).

use somalab_analysis::{frequency, hilbert, path, stats};
use somalab_core::{Error, Recording};

use super::Metrics;
use crate::config::Section;

/// Circular mean and standard deviation (degrees) of the Hilbert phase of `a` minus that of
/// `b`, with 2 s trimmed at both ends against the transform's edge effects.
fn phase_pair(w: &Recording, a: &str, b: &str, dt: f64) -> Result<(f64, f64), Error> {
    let (Some(x), Some(y)) = (w.column(a), w.column(b)) else {
        return Err(Error::missing(
            "analysis `bottle`",
            format!("the recorded channels `{a}` and `{b}`"),
            "use the muscle arm with a bottle (body.object = \"bottle_…\")",
        ));
    };
    let centre = |v: &[f64]| {
        let m = stats::mean(v);
        v.iter().map(|x| x - m).collect::<Vec<f64>>()
    };
    let trim = ((2.0 / dt) as usize).min(x.len() / 4);
    let d = hilbert::phase_difference(&centre(&x), &centre(&y), trim);
    let (mean, sd) = stats::circular(&d);
    Ok((mean.to_degrees(), sd.to_degrees()))
}

/// The bottle (Der & Martius 2017 §3.5, Table 1, Fig. 7): the principal axis of the tip's
/// motion against the bottle's axis, and the phase relations of the motor pairs (y1, y3) and
/// (y6, y9) in the paper's 1-based numbering (our `y0`, `y2` and `y5`, `y8`).
pub fn bottle(
    sec: &Section,
    w: &Recording,
    dt: f64,
    last: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let axis = match super::BottleAnalysis::from_params(&sec.params)?
        .bottle_axis
        .as_str()
    {
        "vertical" => [0.0, 0.0, 1.0],
        "across" => [0.0, 1.0, 0.0],
        _ => [1.0, 0.0, 0.0],
    };
    let tip: Vec<Vec<f64>> = ["tip_x", "tip_y", "tip_z"]
        .iter()
        .map(|c| w.column(c).unwrap_or_default())
        .collect();
    if tip.iter().any(|c| c.len() < 2) {
        return Err(Error::missing(
            "analysis `bottle`",
            "the recorded channels tip_x, tip_y and tip_z",
            "use the muscle arm (body.kind = \"muscle_arm\")",
        ));
    }
    let (var, dirs) = path::principal_axes_3d([&tip[0], &tip[1], &tip[2]]);
    m.add(
        "tip.principal_axis_angle_to_bottle_deg",
        path::line_angle_deg(dirs[0], axis),
        "deg",
        &format!("angle between the first principal axis of the tip's path over the last {last} s and the bottle's axis at rest ({axis:?}); 0: shaking along the bottle"),
    );
    let d = dirs[0];
    let sign = if d[0] + d[1] + d[2] < 0.0 { -1.0 } else { 1.0 };
    m.add_list(
        "tip.principal_axis",
        &d.map(|c| sign * c),
        "1",
        "unit direction (world x, y, z) of that first principal axis",
    );
    let total: f64 = var.iter().sum();
    m.add(
        "tip.principal_share",
        var[0] / total,
        "1",
        "share of the tip's positional variance along its first principal axis (1: a line)",
    );
    m.add(
        "tip.rms_amplitude_m",
        total.sqrt(),
        "m",
        "root of the tip's total positional variance",
    );
    let chans = vec![tip[0].clone(), tip[1].clone(), tip[2].clone()];
    let f = frequency::dominant_frequency(&chans, dt, 0.1, 10.0);
    m.add(
        "tip.dominant_frequency_hz",
        f.unwrap_or(f64::NAN),
        "Hz",
        "peak of the summed power spectra of the tip's coordinates",
    );
    m.explain(
        "tip.dominant_frequency_hz",
        &super::why::no_peak(w, 0.1, 10.0),
    );
    for (name, a, b) in [("y1_y3", "y0", "y2"), ("y6_y9", "y5", "y8")] {
        let (mean, sd) = phase_pair(w, a, b, dt)?;
        m.add(
            &format!("motor.phase_{name}_deg"),
            mean,
            "deg",
            &format!("circular mean of the Hilbert phase of {a} minus {b} over the last {last} s (paper's {name}, 1-based)"),
        );
        m.add(
            &format!("motor.phase_{name}_std_deg"),
            sd,
            "deg",
            "circular standard deviation of that phase difference (small: a fixed relation)",
        );
    }
    Ok(())
}
