//! The scenario's `[[analysis]]` entries: from a recording to named metrics (docs/model/dep.md §8,
//! docs/model/muscle-arm.md §3.7). Every metric carries its value, unit and the definition it implements.

use somalab_analysis::{frequency, hilbert, lag, path, spectrum, stats};
pub use somalab_core::metrics::get_metric;
use somalab_core::{Error, Metrics, ParamSpec, Recording, Registry};

use crate::config::{Scenario, Section};
use crate::kinds::{SectionKind, SectionParams};

pub mod bottle;
pub mod camera;
pub mod handshake;
pub mod schedule;
pub mod stream;
pub mod wheel;
pub mod why;
pub mod wipe;

/// Every analysis kind, for the registry of kinds.
pub const KINDS: &[SectionKind] = &[
    SectionKind {
        name: "pendulum",
        about: "the bob's swing: frequency, amplitude, planarity and the arm's locking to it",
        params,
    },
    SectionKind {
        name: "frequency",
        about: "dominant frequency of the selected channels (Hann-windowed power spectra)",
        params,
    },
    SectionKind {
        name: "lag",
        about: "force–motor time lag in sliding windows (paper Fig. 6A)",
        params,
    },
    SectionKind {
        name: "eigen",
        about: "eigenvalues of R = Ĉ Mᵀ over time: leading |Im λ|, cumulative spectrum (Fig. 6B)",
        params,
    },
    SectionKind {
        name: "activity",
        about: "root-mean-square activity of the selected channels",
        params,
    },
    SectionKind {
        name: "phase",
        about: "phase relations of the selected channels (Hilbert phase)",
        params,
    },
    SectionKind {
        name: "delta_c",
        about: "‖ΔĈ‖ per second: how fast the controller changes",
        params,
    },
    SectionKind {
        name: "slack",
        about: "share of tendon-ticks that are slack",
        params,
    },
    SectionKind {
        name: "window",
        about: "dominant frequency and amplitude in a time window",
        params,
    },
    SectionKind {
        name: "handshake",
        about: "phase locking to a hand and the periods kept after its release",
        params,
    },
    SectionKind {
        name: "wheel",
        about: "the crank wheel's rotation: direction, rate, reversal after a hint",
        params,
    },
    SectionKind {
        name: "bottle",
        about: "principal axis of the tip's shake and the motor pairs' phases",
        params,
    },
    SectionKind {
        name: "wipe",
        about: "the brush in the table's plane: variance ratio and contact share",
        params,
    },
    SectionKind {
        name: "recall",
        about: "phase signatures of stored and recalled patterns",
        params,
    },
    SectionKind {
        name: "camera",
        about: "the vision columns' weight share and reorganisation after camera rolls",
        params,
    },
    SectionKind {
        name: "path_shape",
        about: "shape of a path in a plane of two channels: semi-axes and circularity",
        params,
    },
    SectionKind {
        name: "stream",
        about: "a brain's scalar inspectable: its mean early and late in the run",
        params,
    },
    SectionKind {
        name: "tracking",
        about: "how closely the commands follow a brain's recorded target (normalised RMS error)",
        params,
    },
    SectionKind {
        name: "dummy",
        about: "arm–dummy correlation along the learned and other paths",
        params,
    },
];

somalab_core::typed_params! {
    /// The window every analysis reads.
    pub struct LastParams in "analysis" {
        last: f64 = num(30.0, 0.1, 1e6, "s"), "analyse the last N seconds";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "frequency"`.
    pub struct FrequencyAnalysis in "analysis" {
        f_min: f64 = num(0.1, 0.0, 1e3, "Hz"), "lowest frequency searched";
        f_max: f64 = num(10.0, 0.0, 1e3, "Hz"), "highest frequency searched";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "lag"`.
    pub struct LagAnalysis in "analysis" {
        window: f64 = num(2.0, 0.1, 100.0, "s"), "correlation window W";
        max_lag: f64 = num(1.0, 0.01, 50.0, "s"), "lags searched: ±max_lag";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "wheel"`.
    pub struct WheelAnalysis in "analysis" {
        from: f64 = num(20.0, 0.0, 1e9, "s"), "start of the rotation window";
        hint_at: f64 = num(-1.0, -1.0, 1e9, "s"), "start of the torque hint (−1: none)";
        hint_duration: f64 = num(0.0, 0.0, 1e9, "s"), "length of the torque hint";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "handshake"`.
    pub struct HandshakeAnalysis in "analysis" {
        from: f64 = num(10.0, 0.0, 1e9, "s"), "start of the driven window";
        release: f64 = num(60.0, 0.0, 1e9, "s"), "time the hand lets go";
        frequency: f64 = num(0.0, 0.0, 100.0, "Hz"), "the hand's frequency the arm's phase is compared with; 0 (the default) takes the body's hand_frequency";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "dummy"`.
    pub struct DummyAnalysis in "analysis" {
        settle: f64 = num(5.0, 0.0, 1e4, "s"), "time left out after each dummy starts";
        max_lag: f64 = num(0.25, 0.0, 10.0, "s"), "largest lag searched between arm and dummy";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "camera"`.
    pub struct CameraAnalysis in "analysis" {
        from: f64 = num(30.0, 0.0, 1e9, "s"), "start of the window for the vision weight share";
        settle: f64 = num(10.0, 1.0, 1e4, "s"), "how long ‖ΔC‖ must stay low for a mode to count as consistent";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "recall"`.
    pub struct RecallAnalysis in "analysis" {
        window: f64 = num(10.0, 1.0, 1e4, "s"), "length of the window a pattern's signature is taken over";
        tolerance_deg: f64 = num(20.0, 0.1, 180.0, "deg"), "largest phase difference within one pattern";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "bottle"`.
    pub struct BottleAnalysis in "analysis" {
        bottle_axis: String = choice("forearm", &["forearm", "across", "vertical"]), "the bottle's axis at rest: along the forearm (world x), across it (world y) or upright";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[analysis]] kind = "window"`.
    pub struct WindowAnalysis in "analysis" {
        from: f64 = num(0.0, 0.0, 1e9, "s"), "start of the window";
        to: f64 = num(1e9, 0.0, 1e9, "s"), "end of the window (clipped to the run)";
        f_min: f64 = num(0.1, 0.0, 1e3, "Hz"), "lowest frequency searched";
        f_max: f64 = num(10.0, 0.0, 1e3, "Hz"), "highest frequency searched";
    }
}

/// The parameters and list keys of `[[analysis]] kind = KIND`: `last`, then the kind's own.
pub fn params(kind: &str) -> SectionParams {
    let registry = |own: Vec<ParamSpec>| {
        let mut r = Registry::new(format!("analysis.{kind}"));
        r.specs = LastParams::specs();
        r.specs.extend(own);
        r
    };
    match kind {
        "pendulum" => (registry(Vec::new()), &[]),
        "path_shape" => (registry(Vec::new()), &["name", "channels"]),
        "stream" => (registry(Vec::new()), &["name", "stream"]),
        "tracking" => (registry(Vec::new()), &["name", "stream", "channels"]),
        "frequency" => (registry(FrequencyAnalysis::specs()), &["name", "channels"]),
        "lag" => (registry(LagAnalysis::specs()), &["force", "motor"]),
        "eigen" => (registry(Vec::new()), &[]),
        "activity" => (registry(Vec::new()), &["channels"]),
        "phase" => (registry(Vec::new()), &["channels"]),
        "delta_c" => (registry(Vec::new()), &[]),
        "slack" => (registry(Vec::new()), &[]),
        "wheel" => (registry(WheelAnalysis::specs()), &[]),
        "handshake" => (registry(HandshakeAnalysis::specs()), &["channels"]),
        "wipe" => (registry(Vec::new()), &[]),
        "dummy" => (registry(DummyAnalysis::specs()), &[]),
        "camera" => (registry(CameraAnalysis::specs()), &[]),
        "recall" => (registry(RecallAnalysis::specs()), &["channels"]),
        "bottle" => (registry(BottleAnalysis::specs()), &[]),
        "window" => (registry(WindowAnalysis::specs()), &["name", "channels"]),
        _ => (registry(Vec::new()), &[]),
    }
}

fn need(rec: &Recording, name: &str, analysis: &str) -> Result<Vec<f64>, Error> {
    rec.column(name).ok_or_else(|| {
        Error::missing(
            format!("analysis `{analysis}`"),
            format!("the recorded channel `{name}`"),
            "this body does not record it; choose another body kind or another analysis",
        )
    })
}

/// When the next event after `events[i]` happens (a later time, not a tie), or `end`.
pub fn next_event_time(events: &[somalab_core::Event], i: usize, end: f64) -> f64 {
    let at = events[i].at;
    events
        .iter()
        .skip(i + 1)
        .map(|n| n.at)
        .find(|t| *t > at + 1e-9)
        .unwrap_or(end)
        .min(end)
}

/// Column selection: names given in `channels` (exact, or a prefix followed by digits).
pub fn select(rec: &Recording, sec: &Section, default_prefix: &str) -> Vec<(String, Vec<f64>)> {
    let wanted = sec
        .lists
        .get("channels")
        .cloned()
        .unwrap_or_else(|| vec![default_prefix.to_string()]);
    let mut out = Vec::new();
    for w in wanted {
        if let Some(c) = rec.column(&w) {
            out.push((w, c));
        } else {
            for name in rec.indexed_columns(&w) {
                if let Some(c) = rec.column(&name) {
                    out.push((name, c));
                }
            }
        }
    }
    out
}

/// Runs every analysis of the scenario on the recording.
pub fn analyse(sc: &Scenario, rec: &Recording) -> Result<Metrics, Error> {
    let mut m = Metrics::default();
    let dt = sc.dt() * sc.record.decimate as f64;
    let end = rec.end_time();
    m.add(
        "run.simulated_s",
        end + sc.dt(),
        "s",
        "simulated time covered by the recording",
    );
    for sec in &sc.analyses {
        let last = LastParams::from_params(&sec.params)?.last;
        let w = rec.span(end - last + 1e-9, end);
        match sec.kind.as_str() {
            "pendulum" => pendulum(sc, &w, dt, last, &mut m)?,
            "path_shape" => path_shape(&w, sec, last, &mut m)?,
            "stream" => stream::means(rec, sec, last, &mut m)?,
            "tracking" => stream::tracking(&w, sec, last, &mut m)?,
            "frequency" => {
                let name = sec.word("name", "arm");
                let chans: Vec<Vec<f64>> = select(&w, sec, "x").into_iter().map(|c| c.1).collect();
                let band = FrequencyAnalysis::from_params(&sec.params)?;
                let f = frequency::dominant_frequency(&chans, dt, band.f_min, band.f_max);
                let metric = format!("{name}.dominant_frequency_hz");
                m.add(
                    &metric,
                    f.unwrap_or(f64::NAN),
                    "Hz",
                    &format!("peak of the summed Hann-windowed power spectra of the selected channels over the last {last} s (docs/model/dep.md §8.6)"),
                );
                m.explain(&metric, &why::no_peak(&w, band.f_min, band.f_max));
            }
            "lag" => {
                let fp = sec.word("force", "f");
                let yp = sec.word("motor", "y");
                let (fs, ys) = (w.indexed_values(&fp), w.indexed_values(&yp));
                if fs.is_empty() || fs.len() != ys.len() {
                    return Err(Error::Shape {
                        what: format!(
                            "analysis `lag`: `{yp}N` channels against {} `{fp}N` channels",
                            fs.len()
                        ),
                        expected: fs.len().max(1),
                        found: ys.len(),
                    });
                }
                let lp = LagAnalysis::from_params(&sec.params)?;
                let series =
                    lag::force_motor_lag(&fs, &ys, dt, lp.window, lp.max_lag, (1.0 / dt) as usize);
                let lags: Vec<f64> = series.iter().map(|s| s.1).collect();
                let rhos: Vec<f64> = series.iter().map(|s| s.2).collect();
                let def = "lag(t) = Δt·argmax_ℓ mean_i corr(f_i[window], −y_i[window − ℓ]) over 2 s windows, once per second (docs/model/dep.md §8.5)";
                m.add(
                    "lag.force_motor_std_s",
                    stats::std(&lags),
                    "s",
                    &format!("standard deviation of lag(t) over the last {last} s; {def}"),
                );
                m.add("lag.force_motor_median_s", stats::median(&lags), "s", def);
                m.add(
                    "lag.peak_correlation",
                    stats::mean(&rhos),
                    "1",
                    "mean of the peak correlation max_ℓ ρ(ℓ)",
                );
                let why = why::no_lag(&w, lp.window, lp.max_lag);
                for k in [
                    "force_motor_std_s",
                    "force_motor_median_s",
                    "peak_correlation",
                ] {
                    m.explain(&format!("lag.{k}"), &why);
                }
            }
            "eigen" => eigen(sc, &w, sec, &mut m)?,
            "handshake" => handshake::handshake(sc, sec, rec, dt, end, &mut m)?,
            "wheel" => wheel::wheel(sec, rec, end, &mut m)?,
            "bottle" => bottle::bottle(sec, &w, dt, last, &mut m)?,
            "wipe" => wipe::wipe(&w, last, &mut m)?,
            "recall" => wipe::recall(sec, &sc.events, rec, end, &mut m)?,
            "camera" => camera::camera(sec, &sc.events, rec, end, &mut m)?,
            "dummy" => camera::dummy(sec, &sc.events, rec, dt, end, &mut m)?,
            "window" => {
                let name = sec.word("name", "window");
                let (from, to) = (
                    WindowAnalysis::from_params(&sec.params)?.from,
                    WindowAnalysis::from_params(&sec.params)?.to.min(end),
                );
                if to <= from {
                    return Err(Error::BadValue {
                        key: "analysis.window.from".into(),
                        value: format!("{from} s to {to} s"),
                        expected: format!("a window inside the run (0 to {end:.2} s)"),
                    });
                }
                let ww = rec.window(from, to);
                let chans: Vec<Vec<f64>> = select(&ww, sec, "x").into_iter().map(|c| c.1).collect();
                let sd =
                    chans.iter().map(|c| stats::std(c)).sum::<f64>() / chans.len().max(1) as f64;
                m.add(
                    &format!("{name}.std"),
                    sd,
                    "channel unit",
                    &format!("mean over the selected channels of their standard deviation over {from}–{to} s"),
                );
                let band = WindowAnalysis::from_params(&sec.params)?;
                let f = frequency::dominant_frequency(&chans, dt, band.f_min, band.f_max);
                let metric = format!("{name}.dominant_frequency_hz");
                m.add(
                    &metric,
                    f.unwrap_or(f64::NAN),
                    "Hz",
                    &format!("peak of the summed Hann-windowed power spectra of the selected channels over {from}–{to} s"),
                );
                m.explain(&metric, &why::no_peak(&ww, band.f_min, band.f_max));
            }
            "activity" => {
                let ys: Vec<f64> = select(&w, sec, "y").into_iter().flat_map(|c| c.1).collect();
                m.add(
                    "activity.rms",
                    stats::rms(&ys),
                    "1",
                    &format!("root mean square of the selected channels over the last {last} s"),
                );
                // Bodies whose sensors are not named x0, x1 … (the soft arm) have no such mean.
                let xs: Vec<Vec<f64>> = w.indexed_values("x");
                if !xs.is_empty() {
                    let motion = xs.iter().map(|x| stats::std(x)).sum::<f64>() / xs.len() as f64;
                    m.add(
                        "activity.sensor_std",
                        motion,
                        "1",
                        "mean over the x0, x1 … sensor channels of their standard deviation",
                    );
                }
            }
            "phase" => {
                let ch = select(&w, sec, "x");
                if ch.len() < 2 {
                    return Err(Error::BadValue {
                        key: "analysis.phase.channels".into(),
                        value: format!("{} channel(s)", ch.len()),
                        expected: "two channels, e.g. channels = [\"x0\", \"x1\"]".into(),
                    });
                }
                let trim = (2.0 / dt) as usize;
                let d = hilbert::phase_difference(&ch[0].1, &ch[1].1, trim);
                let (mean, sd) = stats::circular(&d);
                let short = format!(
                    "the Hilbert phase leaves out 2 s at each end of the window; it holds {:.2} s: \
                     run longer or raise `last`",
                    why::span(&w)
                );
                let def = format!(
                    "Hilbert phase of {} minus that of {} (docs/model/dep.md §8.4)",
                    ch[0].0, ch[1].0
                );
                m.add(
                    "phase.difference_deg",
                    mean.to_degrees(),
                    "deg",
                    &format!("circular mean of the {def}"),
                );
                m.add(
                    "phase.circular_std_deg",
                    sd.to_degrees(),
                    "deg",
                    &format!("circular standard deviation of the {def}"),
                );
                m.explain("phase.difference_deg", &short);
                m.explain("phase.circular_std_deg", &short);
            }
            "delta_c" => {
                let c = w.matrix("C_hat").ok_or_else(|| {
                    Error::missing(
                        "analysis `delta_c`",
                        "the recorded C_hat",
                        "add \"C_hat\" to [record] matrices",
                    )
                })?;
                let d: Vec<f64> = spectrum::delta_c(c, 1.0).into_iter().map(|x| x.1).collect();
                m.add(
                    "delta_c.mean_per_s",
                    stats::mean(&d),
                    "1",
                    "mean of ‖Ĉ(t) − Ĉ(t − 1 s)‖_F (docs/model/dep.md §8.3)",
                );
                m.add(
                    "delta_c.max_per_s",
                    d.iter().cloned().fold(f64::NAN, f64::max),
                    "1",
                    "largest ‖Ĉ(t) − Ĉ(t − 1 s)‖_F",
                );
                let why = why::no_delta_c(c.len(), why::span(&w));
                m.explain("delta_c.mean_per_s", &why);
                m.explain("delta_c.max_per_s", &why);
            }
            "slack" => {
                let s = need(&w, "slack", "slack")?;
                let n = w.indexed_values("tension").len().max(1) as f64;
                m.add(
                    "slack.share",
                    stats::mean(&s) / n,
                    "1",
                    "share of tendon-ticks with zero tension (docs/model/muscle-arm.md §3.7)",
                );
                let shoulder_risk =
                    s.iter().filter(|&&v| v >= 3.0).count() as f64 / s.len().max(1) as f64;
                m.add(
                    "slack.three_or_more_share",
                    shoulder_risk,
                    "1",
                    "share of ticks with at least 3 tendons slack at once",
                );
            }
            other => return Err(Error::Other(format!("unknown analysis kind `{other}`"))),
        }
        if let Some(why) = why::empty_window(&w, &format!("the last {last} s (`last`)")) {
            for (name, _) in m.undefined() {
                m.explain(&name, &why);
            }
        }
    }
    Ok(m)
}

/// The principal semi-axes √(2λ) of the path of two channels (λ the eigenvalues of their
/// covariance), and their ratio: 1 for a circle, 0 for a line.
fn path_shape(w: &Recording, sec: &Section, last: f64, m: &mut Metrics) -> Result<(), Error> {
    let name = sec.word("name", "path");
    let chans = sec.lists.get("channels").cloned().unwrap_or_default();
    if chans.len() != 2 {
        return Err(Error::BadValue {
            key: "analysis.path_shape.channels".into(),
            value: format!("{chans:?}"),
            expected: "two channel names, e.g. [\"tip_x\", \"tip_y\"]".into(),
        });
    }
    let a = need(w, &chans[0], "path_shape")?;
    let b = need(w, &chans[1], "path_shape")?;
    let (major, minor) = path::principal_axes(&a, &b);
    let plane = format!("({}, {})", chans[0], chans[1]);
    m.add(
        &format!("{name}.major"),
        major,
        "",
        &format!("major semi-axis √(2λ_max) of the path in {plane} over the last {last} s, in the channels' unit"),
    );
    m.add(
        &format!("{name}.minor"),
        minor,
        "",
        &format!("minor semi-axis √(2λ_min) of the path in {plane}"),
    );
    m.add(
        &format!("{name}.circularity"),
        if major > 0.0 { minor / major } else { 0.0 },
        "1",
        "minor/major semi-axis (1 = circle, 0 = line)",
    );
    Ok(())
}

fn pendulum(
    sc: &Scenario,
    w: &Recording,
    dt: f64,
    last: f64,
    m: &mut Metrics,
) -> Result<(), Error> {
    let get = |c| need(w, c, "pendulum");
    let (bx, by, bz) = (get("bob_x")?, get("bob_y")?, get("bob_z")?);
    let (tx, ty, tz) = (get("tip_x")?, get("tip_y")?, get("tip_z")?);
    let n = bx.len();
    let mut ax = Vec::with_capacity(n);
    let mut ay = Vec::with_capacity(n);
    for k in 0..n {
        let (rx, ry, rz) = (bx[k] - tx[k], by[k] - ty[k], bz[k] - tz[k]);
        let down = (-rz).max(1e-9);
        ax.push(rx.atan2(down).to_degrees());
        ay.push(ry.atan2(down).to_degrees());
    }
    let (major, minor) = path::principal_axes(&ax, &ay);
    m.add(
        "pendulum.swing_amplitude_deg",
        major,
        "deg",
        &format!("major semi-axis √(2λ_max) of the string angle's path (fore–aft, sideways) over the last {last} s"),
    );
    m.add(
        "pendulum.circularity",
        if major > 0.0 { minor / major } else { 0.0 },
        "1",
        "minor/major semi-axis of the bob's path relative to the tip, seen from above (1 = circle, 0 = line)",
    );
    let arm = somalab_bodies::muscle_arm::params::MuscleArmParams::from_params(&sc.body_resolved)
        .map_err(|_| {
        Error::missing(
            "analysis `pendulum`",
            "a muscle arm",
            "set body.kind = \"muscle_arm\" and body.object = \"pendulum\"",
        )
    })?;
    let (l, g) = (arm.pendulum_length, arm.gravity);
    m.add(
        "pendulum.natural_frequency_hz",
        (g / l).sqrt() / std::f64::consts::TAU,
        "Hz",
        "√(g/L)/2π of the string length L (fixed pivot, small angles)",
    );
    let f = frequency::dominant_frequency(&[ax.clone(), ay.clone()], dt, 0.1, 10.0);
    m.add(
        "pendulum.frequency_hz",
        f.unwrap_or(f64::NAN),
        "Hz",
        "dominant frequency of the string angle",
    );
    m.explain("pendulum.frequency_hz", &why::no_peak(w, 0.1, 10.0));
    let orbit = f.and_then(|f| path::orbit_axis_ratio(&ax, &ay, (1.0 / (f * dt)).round() as usize));
    m.add(
        "pendulum.orbit_circularity",
        orbit.unwrap_or(f64::NAN),
        "1",
        "median over consecutive one-period windows (1/pendulum.frequency_hz) of the minor/major semi-axis of the bob's path in the window: the shape of one orbit (1 = circle, 0 = line), which a precessing ellipse keeps low while its path over many periods fills out (pendulum.circularity)",
    );
    let no_orbit = match f {
        None => why::no_peak(w, 0.1, 10.0),
        Some(f) => format!(
            "the window holds less than one period of the string angle (1/{f:.3} Hz): run longer"
        ),
    };
    m.explain("pendulum.orbit_circularity", &no_orbit);
    let d = hilbert::phase_difference(&ax, &ay, (2.0 / dt) as usize);
    if !d.is_empty() {
        let (mean, _) = stats::circular(&d);
        m.add(
            "pendulum.xy_phase_deg",
            mean.to_degrees(),
            "deg",
            "Hilbert phase of the fore–aft angle minus the sideways angle",
        );
    }
    Ok(())
}

fn eigen(_sc: &Scenario, w: &Recording, sec: &Section, m: &mut Metrics) -> Result<(), Error> {
    let c = w.matrix("C_hat").ok_or_else(|| {
        Error::missing(
            "analysis `eigen`",
            "the recorded C_hat",
            "add \"C_hat\" to [record] matrices",
        )
    })?;
    let mm = w.constant("M").ok_or_else(|| {
        Error::missing(
            "analysis `eigen`",
            "the recorded M",
            "add \"M\" to [record] constants",
        )
    })?;
    if c.is_empty() {
        return Err(Error::missing(
            "analysis `eigen`",
            "a Ĉ snapshot in the analysed window",
            "lower record.matrix_every or raise the analysis's `last`",
        ));
    }
    let (spectra, unconverged) = spectrum::spectrum_over_time(c, mm);
    let shares: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| spectrum::dominant_pair_share(ev))
        .collect();
    let top: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| ev[0].0.hypot(ev[0].1))
        .collect();
    let args: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| ev[0].1.abs().atan2(ev[0].0).to_degrees())
        .collect();
    let second: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| ev.get(2).map_or(0.0, |e| e.0.hypot(e.1)))
        .collect();
    let complex: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| f64::from(u8::from(spectrum::leading_is_complex(ev))))
        .collect();
    let dominance: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| {
            let total: f64 = ev.iter().map(|e| e.0.hypot(e.1)).sum();
            let lead = if spectrum::leading_is_complex(ev) {
                2.0
            } else {
                1.0
            } * ev[0].0.hypot(ev[0].1);
            if total > 0.0 {
                lead / total
            } else {
                0.0
            }
        })
        .collect();
    let lyap: Vec<f64> = spectra
        .iter()
        .map(|(_, ev)| spectrum::lyapunov(ev)[0])
        .collect();
    let last = LastParams::from_params(&sec.params)?.last;
    m.add(
        "eigen.dominant_pair_share",
        stats::mean(&shares),
        "1",
        &format!("S_2/S_n: share of Σ|Im λ| of R = Ĉ Mᵀ held by the largest complex pair, mean over the last {last} s (docs/model/dep.md §8.1)"),
    );
    m.add(
        "eigen.leading_complex_share",
        stats::mean(&complex),
        "1",
        "share of Ĉ snapshots whose largest eigenvalue of R is complex (a rotating mode); 0 for a standing mode",
    );
    m.add(
        "eigen.leading_share",
        stats::mean(&dominance),
        "1",
        "Σ|λ| share of the leading eigenvalue of R (both members if it is a complex pair): one dominant mode → near 1",
    );
    m.add(
        "eigen.max_modulus",
        stats::mean(&top),
        "1",
        "mean |λ_1| of R = Ĉ Mᵀ",
    );
    m.add(
        "eigen.max_arg_deg",
        stats::mean(&args),
        "deg",
        "mean |arg λ_1| of R = Ĉ Mᵀ",
    );
    m.add(
        "eigen.third_modulus",
        stats::mean(&second),
        "1",
        "mean |λ_3| of R (the largest outside the leading pair)",
    );
    m.add(
        "eigen.max_lyapunov",
        stats::mean(&lyap),
        "1/tick",
        "mean of the largest local Lyapunov exponent ln|λ_1| (docs/model/dep.md §8.2)",
    );
    m.add(
        "eigen.unconverged_snapshots",
        unconverged as f64,
        "1",
        "Ĉ snapshots left out because R was not finite or its Schur decomposition did not converge within its iteration cap",
    );
    if spectra.is_empty() {
        let why = format!(
            "none of the {unconverged} Ĉ snapshots gave a spectrum: R was not finite or its \
             Schur decomposition did not converge within {} QR sweeps",
            spectrum::schur_iterations(c.rows)
        );
        for name in [
            "dominant_pair_share",
            "leading_complex_share",
            "leading_share",
            "max_modulus",
            "max_arg_deg",
            "third_modulus",
            "max_lyapunov",
        ] {
            m.explain(&format!("eigen.{name}"), &why);
        }
    }
    Ok(())
}
