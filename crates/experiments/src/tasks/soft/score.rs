//! Scores of a closed-loop trace against its reference (docs/model/reservoir.md §6), and their names in
//! metrics.json.

use somalab_analysis::orbit::{self, Cycle, P2};
use somalab_brains::reservoir::Trajectory;

use super::protocol::Sample;
use somalab_core::Metrics;

/// Closed-loop scores over a window of phase B.
#[derive(Debug, Clone)]
pub struct Score {
    /// Symmetric Chamfer orbit error / R̂.
    pub orbit: f64,
    /// Output → curve side.
    pub orbit_to_curve: f64,
    /// Curve → output side (catches collapse onto a point).
    pub orbit_to_output: f64,
    /// Mean radius of the last two cycles over the target's mean radius.
    pub amplitude_ratio: f64,
    /// Period, steps (angle method; zero crossings of x for targets with no y motion).
    pub period_steps: f64,
    /// Slope of ln r_n per step, over all of phase B.
    pub decay_rate: f64,
    /// Last cycle radius over the first, over all of phase B.
    pub last_first_radius_ratio: f64,
    /// Distance of the last cycle's centre from the target's centre.
    pub centre_offset: f64,
    /// Phase-aligned error and its lag.
    pub phase_error: (f64, usize),
    /// Largest ‖p‖ in the window.
    pub max_radius: f64,
    /// Chattering index of the commanded pressures.
    pub chattering: f64,
    /// Share of phase-B commands the mapping clipped.
    pub saturation: f64,
    /// The limit-cycle criterion of §6.3.
    pub success: bool,
    /// Cycles of phase B.
    pub cycles: Vec<Cycle>,
}

fn cut_axis(traj: &Trajectory) -> usize {
    let curve = traj.dense(0.0, Trajectory::PERIOD, 300);
    let spread = |k: usize| {
        let m = curve.iter().map(|p| p[k]).sum::<f64>() / 300.0;
        curve.iter().map(|p| (p[k] - m).powi(2)).sum::<f64>()
    };
    // y as in §6.4 unless the target hardly moves in y (axial, flat ovals).
    if spread(1) >= 0.25 * spread(0) {
        1
    } else {
        0
    }
}

/// Scores `eval` against a periodic `traj` over τ ∈ [from, end).
pub fn score(eval: &[Sample], traj: &Trajectory, from: usize, collect: usize) -> Score {
    let out: Vec<P2> = eval.iter().map(|s| s.output).collect();
    let window = &out[from.min(out.len())..];
    let curve = traj.dense(0.0, Trajectory::PERIOD, 2000);
    let r_hat = orbit::rms_radius(&curve).max(1e-12);
    let (sym, a, b) = orbit::orbit_error(window, &curve);
    let axis = cut_axis(traj);
    let all = orbit::cycles(&out, axis);
    let recent = orbit::cycles(window, axis);
    let curve_centre = [
        curve.iter().map(|p| p[0]).sum::<f64>() / curve.len() as f64,
        curve.iter().map(|p| p[1]).sum::<f64>() / curve.len() as f64,
    ];
    let target_radius = curve
        .iter()
        .map(|p| (p[0] - curve_centre[0]).hypot(p[1] - curve_centre[1]))
        .sum::<f64>()
        / curve.len() as f64;
    let amplitude_ratio = if recent.len() >= 2 {
        let n = recent.len();
        0.5 * (recent[n - 1].radius + recent[n - 2].radius) / target_radius
    } else {
        // Fewer than two cycles: the mean distance from the centre over the window.
        let c = window
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        let n = window.len().max(1) as f64;
        let c = [c[0] / n, c[1] / n];
        window
            .iter()
            .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
            .sum::<f64>()
            / n
            / target_radius
    };
    let period_steps = if axis == 0 {
        orbit::period_by_crossings(&window.iter().map(|p| p[0]).collect::<Vec<_>>())
    } else {
        orbit::period_by_angle(window)
    };
    let reference: Vec<P2> = (0..window.len() + 75)
        .map(|k| traj.at((collect + from + k) as f64))
        .collect();
    let phase_error = orbit::phase_aligned(window, &reference, 75);
    let max_radius = window.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    let channels: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            eval[from.min(eval.len())..]
                .iter()
                .map(|s| s.command[i])
                .collect()
        })
        .collect();
    let chattering = orbit::chattering(&channels, Trajectory::PERIOD);
    let saturation = eval.iter().filter(|s| s.clipped).count() as f64 / eval.len().max(1) as f64;
    let last_first = match (all.first(), all.last()) {
        (Some(f), Some(l)) if all.len() >= 2 => l.radius / f.radius,
        _ => f64::NAN,
    };
    let centre_offset = all
        .last()
        .map(|c| (c.centre[0] - curve_centre[0]).hypot(c.centre[1] - curve_centre[1]))
        .unwrap_or(f64::NAN);
    let success = sym < 0.15
        && (0.8..=1.25).contains(&amplitude_ratio)
        && ((period_steps - Trajectory::PERIOD) / Trajectory::PERIOD).abs() < 0.1
        && max_radius <= 3.0 * r_hat.max(1.0);
    Score {
        orbit: sym / 1.0,
        orbit_to_curve: a,
        orbit_to_output: b,
        amplitude_ratio,
        period_steps,
        decay_rate: orbit::decay_rate(&all),
        last_first_radius_ratio: last_first,
        centre_offset,
        phase_error,
        max_radius,
        chattering,
        saturation,
        success,
        cycles: all,
    }
}

/// Offline NRMSE_2D over the fitted rows (phase A after the washout).
pub fn offline_nrmse(train: &[Sample], washout: usize) -> f64 {
    let rows = &train[washout..];
    let out: Vec<P2> = rows.iter().map(|s| s.output).collect();
    let target: Vec<P2> = rows.iter().map(|s| s.target).collect();
    orbit::nrmse_2d(&out, &target)
}

/// Writes a score under `prefix` (`closed_loop` for the headline run).
pub fn add(m: &mut Metrics, prefix: &str, s: &Score) {
    let k = |name: &str| format!("{prefix}.{name}");
    m.add(
        &k("orbit_error"),
        s.orbit,
        "1",
        "symmetric Chamfer distance between output and target curve over τ ∈ [150, 500), / R̂ (§6.3)",
    );
    m.add(
        &k("orbit_error_to_curve"),
        s.orbit_to_curve,
        "1",
        "output → target-curve side of the orbit error",
    );
    m.add(
        &k("orbit_error_to_output"),
        s.orbit_to_output,
        "1",
        "target-curve → output side (large when the output collapses to a point)",
    );
    m.add(
        &k("amplitude_ratio"),
        s.amplitude_ratio,
        "1",
        "mean radius of the last two cycles over the target's mean radius (§6.4)",
    );
    m.add(
        &k("period_steps"),
        s.period_steps,
        "steps",
        "period from the mean angular speed (x zero crossings for axial targets; §6.5)",
    );
    m.add(
        &k("decay_rate"),
        s.decay_rate,
        "1/step",
        "slope of ln(cycle radius) against time over the whole closed loop (§6.4)",
    );
    m.add(
        &k("last_first_radius_ratio"),
        s.last_first_radius_ratio,
        "1",
        "radius of the last cycle over the first",
    );
    m.add(
        &k("centre_offset"),
        s.centre_offset,
        "1",
        "distance of the last cycle's centre from the target's centre",
    );
    explain_cycles(m, prefix);
    m.add(
        &k("phase_aligned_error"),
        s.phase_error.0,
        "1",
        "NRMSE_2D after the best shift of the reference by 0–74 steps (§6.2)",
    );
    m.add(
        &k("phase_lag_steps"),
        s.phase_error.1 as f64,
        "steps",
        "the shift of the phase-aligned error",
    );
    m.add(
        &k("max_radius"),
        s.max_radius,
        "1",
        "largest ‖p‖ over the window",
    );
    m.add(
        &k("chattering_index"),
        s.chattering,
        "1",
        "sign changes of ΔMᵢ per target period, mean over the 3 muscles (smooth: 2; §6.5)",
    );
    m.add(
        &k("saturation_fraction"),
        s.saturation,
        "1",
        "share of closed-loop commands the mapping clipped (§6.8)",
    );
    m.add(
        &k("cycles"),
        s.cycles.len() as f64,
        "1",
        "complete cycles in the closed loop",
    );
    m.add(
        &k("success"),
        f64::from(u8::from(s.success)),
        "1",
        "1 when orbit error < 0.15, amplitude ratio in [0.8, 1.25], period within 10 % of 75 steps and ‖p‖ ≤ 3 (§6.3)",
    );
}

/// Why a closed loop's cycle metrics under `prefix` have no value: its output went round fewer
/// than two whole cycles (it settled to a point, or stopped turning), so there is no cycle
/// radius to compare, no decay to fit and no period.
pub fn explain_cycles(m: &mut Metrics, prefix: &str) {
    let why = "the closed-loop output went round fewer than two whole cycles (it settled to a \
               point or stopped turning): no cycles to measure";
    for name in [
        "amplitude_ratio",
        "period_steps",
        "decay_rate",
        "last_first_radius_ratio",
        "centre_offset",
    ] {
        m.explain(&format!("{prefix}.{name}"), why);
    }
}
