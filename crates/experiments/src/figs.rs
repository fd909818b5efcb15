//! The scenario's `[[figure]]` entries, drawn from a recording and handed to a sink.

use somalab_analysis::figures::{self, Heat, Series};
use somalab_analysis::{hilbert, lag, spectrum};
use somalab_core::{Error, ParamSpec, Recording, Registry, Sink};

use crate::analyses::select;
use crate::config::{Scenario, Section};
use crate::kinds::{SectionKind, SectionParams};

/// Every figure kind, for the registry of kinds.
pub const KINDS: &[SectionKind] = &[
    SectionKind {
        name: "timeseries",
        about: "stacked time series of channel groups",
        params,
    },
    SectionKind {
        name: "c_heatmap",
        about: "Ĉ as heat maps at chosen times (paper Fig. 6C)",
        params,
    },
    SectionKind {
        name: "eigen_cumulative",
        about: "cumulative |Im λ| of R = Ĉ Mᵀ (Fig. 6B)",
        params,
    },
    SectionKind {
        name: "lyapunov",
        about: "local Lyapunov exponents from Ĉ over time",
        params,
    },
    SectionKind {
        name: "lag",
        about: "force–motor lag over time (Fig. 6A)",
        params,
    },
    SectionKind {
        name: "bob_path",
        about: "the bob and tip seen from above",
        params,
    },
    SectionKind {
        name: "parametric",
        about: "one channel against another",
        params,
    },
    SectionKind {
        name: "delta_c",
        about: "‖ΔĈ‖ per second over time",
        params,
    },
    SectionKind {
        name: "phase",
        about: "Hilbert phase differences with sliding circular medians (Fig. 9)",
        params,
    },
    SectionKind {
        name: "c_row",
        about: "one row of Ĉ over time (Figs. 7G,H, 8B, 10C,D)",
        params,
    },
];

somalab_core::typed_params! {
    /// The time span every figure reads.
    pub struct SpanParams in "figure" {
        from: f64 = num(0.0, 0.0, 1e6, "s"), "start of the plotted time span";
        to: f64 = num(0.0, 0.0, 1e6, "s"), "end of the plotted span (0 = end of run)";
        last: f64 = num(0.0, 0.0, 1e6, "s"), "plot only the last N seconds (0 = use from/to)";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[figure]] kind = "lag"`.
    pub struct LagFigure in "figure" {
        window: f64 = num(2.0, 0.1, 100.0, "s"), "correlation window W";
        max_lag: f64 = num(1.0, 0.01, 50.0, "s"), "lags searched";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[figure]] kind = "c_row"`.
    pub struct CRowFigure in "figure" {
        row: i64 = int(0, 0, 10_000, "1"), "motor row of Ĉ to draw (0-based)";
    }
}

somalab_core::typed_params! {
    /// The own keys of `[[figure]] kind = "phase"`.
    pub struct PhaseFigure in "figure" {
        window: f64 = num(10.0, 0.1, 1e4, "s"), "sliding-median window";
        step: f64 = num(1.0, 0.01, 1e4, "s"), "time between medians";
    }
}

/// The parameters and list keys of `[[figure]] kind = KIND`: the span, then the kind's own.
pub fn params(kind: &str) -> SectionParams {
    let registry = |own: Vec<ParamSpec>| {
        let mut r = Registry::new(format!("figure.{kind}"));
        r.specs = SpanParams::specs();
        r.specs.extend(own);
        r
    };
    match kind {
        "timeseries" => (registry(Vec::new()), &["file", "channels", "title"]),
        "c_heatmap" => (registry(Vec::new()), &["file", "times", "title"]),
        "eigen_cumulative" | "lyapunov" | "delta_c" | "bob_path" => {
            (registry(Vec::new()), &["file", "title"])
        }
        "lag" => (
            registry(LagFigure::specs()),
            &["file", "force", "motor", "title"],
        ),
        "parametric" => (registry(Vec::new()), &["file", "channels", "title"]),
        "c_row" => (registry(CRowFigure::specs()), &["file", "title"]),
        "phase" => (
            registry(PhaseFigure::specs()),
            &["file", "channels", "title"],
        ),
        _ => (registry(Vec::new()), &[]),
    }
}

fn span(sec: &Section, rec: &Recording) -> Result<(f64, f64), Error> {
    let end = rec.end_time();
    let p = SpanParams::from_params(&sec.params)?;
    if p.last > 0.0 {
        return Ok(((end - p.last).max(0.0), end));
    }
    Ok((p.from, if p.to > 0.0 { p.to.min(end) } else { end }))
}

fn series(rec: &Recording, name: &str, t: &[f64]) -> Option<Series> {
    let c = rec.column(name)?;
    Some((name.to_string(), t.iter().copied().zip(c).collect()))
}

fn title(sec: &Section, default: &str, sc: &Scenario) -> String {
    let t = sec.word("title", default);
    format!("{} — {t}", sc.name)
}

/// Draws every figure of the scenario and hands each to `sink`.
pub fn draw(sc: &Scenario, rec: &Recording, sink: &mut dyn Sink) -> Result<(), Error> {
    let dt = sc.dt() * sc.record.decimate as f64;
    for (i, sec) in sc.figures.iter().enumerate() {
        let file = sec.word("file", &format!("{:02}_{}", i, sec.kind));
        let (t0, t1) = span(sec, rec)?;
        let w = rec.span(t0, t1);
        let t = w.column("t").unwrap_or_default();
        let res = match sec.kind.as_str() {
            "timeseries" => {
                let groups = sec
                    .lists
                    .get("channels")
                    .cloned()
                    .unwrap_or_else(|| vec!["x".into(), "y".into()]);
                let panels: Vec<(String, Vec<Series>)> = groups
                    .iter()
                    .map(|g| {
                        let names = if w.column(g).is_some() {
                            vec![g.clone()]
                        } else {
                            w.indexed_columns(g)
                        };
                        (
                            g.clone(),
                            names.iter().filter_map(|n| series(&w, n, &t)).collect(),
                        )
                    })
                    .collect();
                figures::stacked(&title(sec, "sensors and motors", sc), "t [s]", &panels)
            }
            "c_row" => {
                let c = rec.matrix("C_hat").ok_or_else(|| {
                    Error::missing(
                        "figure `c_row`",
                        "the recorded C_hat",
                        "add \"C_hat\" to [record] matrices",
                    )
                })?;
                let row = CRowFigure::from_params(&sec.params)?.row.max(0) as usize;
                if row >= c.rows {
                    return Err(Error::BadValue {
                        key: "figure.c_row.row".into(),
                        value: row.to_string(),
                        expected: format!("a motor row from 0 to {}", c.rows - 1),
                    });
                }
                let picks: Vec<usize> = (0..c.len())
                    .filter(|&k| c.times[k] >= t0 && c.times[k] <= t1)
                    .collect();
                let series: Vec<Series> = (0..c.cols)
                    .map(|j| {
                        (
                            format!("sensor input {j}"),
                            picks
                                .iter()
                                .map(|&k| (c.times[k], c.at(k)[row * c.cols + j]))
                                .collect(),
                        )
                    })
                    .collect();
                figures::lines(
                    &title(
                        sec,
                        &format!("row {row} of Ĉ: every sensor's coupling to motor {row}"),
                        sc,
                    ),
                    "t [s]",
                    &format!("Ĉ[{row}, j]"),
                    &series,
                )
            }
            "c_heatmap" => {
                let c = rec.matrix("C_hat").ok_or_else(|| {
                    Error::missing(
                        "figure `c_heatmap`",
                        "the recorded C_hat",
                        "add \"C_hat\" to [record] matrices",
                    )
                })?;
                let times = sec
                    .numbers
                    .get("times")
                    .cloned()
                    .unwrap_or_else(|| vec![rec.end_time()]);
                let picks: Vec<usize> = times
                    .iter()
                    .filter_map(|tt| {
                        (0..c.len()).min_by(|&a, &b| {
                            (c.times[a] - tt).abs().total_cmp(&(c.times[b] - tt).abs())
                        })
                    })
                    .collect();
                let snapshots: Vec<_> = picks.iter().map(|&k| c.at(k)).collect();
                let heats: Vec<Heat> = picks
                    .iter()
                    .zip(&snapshots)
                    .map(|(&k, data)| Heat {
                        label: format!("t = {:.1} s", c.times[k]),
                        rows: c.rows,
                        cols: c.cols,
                        data,
                        axes: ("sensor", "motor"),
                    })
                    .collect();
                figures::heatmaps(
                    &title(sec, "Ĉ (rows: motors, columns: sensors)", sc),
                    &heats,
                )
            }
            "eigen_cumulative" | "lyapunov" => {
                let c = w.matrix("C_hat").ok_or_else(|| {
                    Error::missing(
                        format!("figure `{}`", sec.kind),
                        "the recorded C_hat",
                        "add \"C_hat\" to [record] matrices",
                    )
                })?;
                let m = rec.constant("M").ok_or_else(|| {
                    Error::missing(
                        format!("figure `{}`", sec.kind),
                        "the recorded M",
                        "add \"M\" to [record] constants",
                    )
                })?;
                let (spectra, _) = spectrum::spectrum_over_time(c, m);
                let cumulative = sec.kind == "eigen_cumulative";
                let means = spectrum::window_means(&spectra, 1.0, |ev| {
                    if cumulative {
                        spectrum::cumulative(&spectrum::abs_imag_sorted(ev))
                    } else {
                        spectrum::lyapunov(ev)
                    }
                });
                let n = means.first().map_or(0, |m| m.1.len());
                let s: Vec<Series> = (0..n)
                    .map(|k| {
                        let label = if cumulative {
                            format!("S_{}", k + 1)
                        } else {
                            format!("Λ_{}", k + 1)
                        };
                        (label, means.iter().map(|(tt, v)| (*tt, v[k])).collect())
                    })
                    .collect();
                if cumulative {
                    figures::lines(
                        &title(sec, "cumulative |Im λ| of R = Ĉ Mᵀ, 1 s means", sc),
                        "t [s]",
                        "Σ_{k≤m} |Im λ_k|",
                        &s,
                    )
                } else {
                    figures::lines(
                        &title(sec, "local Lyapunov exponents ln|λ| of R, 1 s means", sc),
                        "t [s]",
                        "ln|λ| per tick",
                        &s,
                    )
                }
            }
            "delta_c" => {
                let c = w.matrix("C_hat").ok_or_else(|| {
                    Error::missing(
                        "figure `delta_c`",
                        "the recorded C_hat",
                        "add \"C_hat\" to [record] matrices",
                    )
                })?;
                let d = spectrum::delta_c(c, 1.0);
                figures::lines(
                    &title(sec, "‖ΔĈ‖ per second", sc),
                    "t [s]",
                    "‖Ĉ(t) − Ĉ(t−1 s)‖_F",
                    &[("ΔĈ".into(), d)],
                )
            }
            "lag" => {
                let fp = sec.word("force", "f");
                let yp = sec.word("motor", "y");
                let (fs, ys) = (w.indexed_columns(&fp), w.indexed_columns(&yp));
                let step = (0.5 / dt).max(1.0) as usize;
                let l = lag::force_motor_lag_streamed(
                    w.rows(),
                    |from, to| (w.columns_in(&fs, from, to), w.columns_in(&ys, from, to)),
                    dt,
                    LagFigure::from_params(&sec.params)?.window,
                    LagFigure::from_params(&sec.params)?.max_lag,
                    step,
                );
                let t_off = t.first().copied().unwrap_or(0.0);
                let pts = l.iter().map(|(tt, lag, _)| (tt + t_off, *lag)).collect();
                figures::lines(
                    &title(sec, "time lag of spring force behind −motor command", sc),
                    "t [s]",
                    "lag [s]",
                    &[("lag".into(), pts)],
                )
            }
            "bob_path" => {
                let need = |c: &str| {
                    w.column(c).ok_or_else(|| {
                        Error::missing(
                            "figure `bob_path`",
                            format!("the recorded channel `{c}`"),
                            "use the muscle arm with a pendulum (body.object = \"pendulum\")",
                        )
                    })
                };
                let (bx, by, tx, ty) = (
                    need("bob_x")?,
                    need("bob_y")?,
                    need("tip_x")?,
                    need("tip_y")?,
                );
                let bob: Vec<(f64, f64)> = bx
                    .iter()
                    .zip(&by)
                    .map(|(x, y)| (x * 100.0, y * 100.0))
                    .collect();
                let tip: Vec<(f64, f64)> = tx
                    .iter()
                    .zip(&ty)
                    .map(|(x, y)| (x * 100.0, y * 100.0))
                    .collect();
                figures::path2d(
                    &title(sec, "bob and tip seen from above", sc),
                    "x (forward) [cm]",
                    "y (left) [cm]",
                    &[("bob".into(), bob), ("tip".into(), tip)],
                )
            }
            "parametric" => {
                let ch = select(&w, sec, "y");
                if ch.len() < 2 {
                    return Err(Error::BadValue {
                        key: "figure.parametric.channels".into(),
                        value: format!("{} channel(s)", ch.len()),
                        expected: "two channels, e.g. channels = [\"tip_x\", \"tip_y\"]".into(),
                    });
                }
                let pts = ch[0]
                    .1
                    .iter()
                    .copied()
                    .zip(ch[1].1.iter().copied())
                    .collect();
                figures::path2d(
                    &title(sec, "parametric plot", sc),
                    &ch[0].0,
                    &ch[1].0,
                    &[(format!("{} vs {}", ch[1].0, ch[0].0), pts)],
                )
            }
            "phase" => {
                let ch = select(&w, sec, "x");
                if ch.len() < 2 || ch.len() % 2 != 0 {
                    return Err(Error::BadValue {
                        key: "figure.phase.channels".into(),
                        value: format!("{} channel(s)", ch.len()),
                        expected: "channels in pairs, e.g. [\"x0\", \"x2\", \"x5\", \"x8\"]".into(),
                    });
                }
                let t0 = t.first().copied().unwrap_or(0.0);
                let own = PhaseFigure::from_params(&sec.params)?;
                let pairs: Vec<Series> = ch
                    .chunks(2)
                    .map(|p| {
                        let s = hilbert::sliding_phase_difference(
                            &p[0].1, &p[1].1, t0, dt, own.window, own.step,
                        );
                        // Phases near ±180° are drawn on [0°, 360°) so that they do not
                        // jump across the plot.
                        let angles: Vec<f64> = s.iter().map(|p| p.1).collect();
                        let (mean, _) = somalab_analysis::stats::circular(&angles);
                        let shift = mean.abs() > std::f64::consts::FRAC_PI_2;
                        (
                            format!("{} − {}", p[0].0, p[1].0),
                            s.into_iter()
                                .map(|(t, d)| {
                                    let deg = d.to_degrees();
                                    (t, if shift && deg < 0.0 { deg + 360.0 } else { deg })
                                })
                                .collect(),
                        )
                    })
                    .collect();
                figures::lines(
                    &title(sec, "Hilbert phase differences, sliding medians", sc),
                    "t [s]",
                    "phase difference [deg]",
                    &pairs,
                )
            }
            other => return Err(Error::Other(format!("unknown figure kind `{other}`"))),
        };
        crate::out::figure(sink, &file, res)?;
    }
    Ok(())
}
