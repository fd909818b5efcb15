//! One function per experiment of reservoir.md §5 and §7.

use std::path::Path;

use somalab_brains::reservoir::Readout;
use somalab_core::Error;

use super::protocol::{self, Sample, Setup};
use super::{plots, score, setup};
use crate::analyses::Metrics;
use crate::scenario::{Scenario, Section};

/// Figures written so far, relative to the run directory.
struct Out<'a> {
    figs: &'a Path,
    files: Vec<String>,
    title: String,
}

impl Out<'_> {
    fn three_panel(&mut self, file: &str, what: &str, samples: &[Sample]) -> Result<(), Error> {
        plots::three_panel(
            &self.figs.join(format!("{file}.png")),
            &format!("{} — {what}", self.title),
            samples,
        )?;
        self.files.push(format!("figures/{file}.png"));
        Ok(())
    }

    fn tip(&mut self, file: &str, what: &str, samples: &[Sample]) -> Result<(), Error> {
        plots::tip_path(
            &self.figs.join(format!("{file}.png")),
            &format!("{} — {what}", self.title),
            samples,
        )?;
        self.files.push(format!("figures/{file}.png"));
        Ok(())
    }
}

fn no_perturbation(_: usize, _: &mut somalab_bodies::soft_arm::SoftArm) -> Result<(), Error> {
    Ok(())
}

/// Writes the trace of both phases as CSV next to the figures.
fn write_trace(figs: &Path, train: &[Sample], eval: &[Sample]) -> Result<String, Error> {
    let mut text = String::from(
        "phase,step,target_x,target_y,output_x,output_y,m1,m2,m3,p1,p2,p3,tip_x,tip_y,clipped",
    );
    let nf = train.first().map_or(0, |s| s.features.len());
    for k in 0..nf {
        text.push_str(&format!(",f{k}"));
    }
    text.push('\n');
    for (phase, rows) in [("teacher", train), ("closed", eval)] {
        for (t, s) in rows.iter().enumerate() {
            text.push_str(&format!(
                "{phase},{t},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                s.target[0],
                s.target[1],
                s.output[0],
                s.output[1],
                s.command[0],
                s.command[1],
                s.command[2],
                s.pressure[0],
                s.pressure[1],
                s.pressure[2],
                s.tip[0],
                s.tip[1],
                u8::from(s.clipped)
            ));
            for v in &s.features {
                text.push_str(&format!(",{v}"));
            }
            text.push('\n');
        }
    }
    let dir = figs.parent().unwrap_or(figs);
    crate::rundir::write_atomic(&dir.join("trace.csv"), text.as_bytes())?;
    Ok("trace.csv".into())
}

fn diagnostics(m: &mut Metrics, r: &Readout) {
    if let Some(d) = &r.diagnostics {
        m.add("readout.rank", d.rank as f64, "1", "singular values kept of the design matrix");
        m.add("readout.columns", (r.n_inputs() + 1) as f64, "1", "columns of the design matrix (features + bias)");
        m.add("readout.rows", d.rows as f64, "1", "rows of the design matrix (k − l)");
        m.add("readout.rcond", d.rcond, "1", "relative cut of the singular values");
        m.add("readout.ridge", d.ridge, "1", "ridge λ");
        m.add(
            "readout.condition",
            d.singular_values[0] / d.singular_values[d.rank.max(1) - 1],
            "1",
            "σ_max / smallest kept σ",
        );
        m.add("readout.weight_norm_x", d.weight_norms[0], "1", "‖w_x‖₂ (standardised inputs)");
        m.add("readout.weight_norm_y", d.weight_norms[1], "1", "‖w_y‖₂ (standardised inputs)");
    }
    if r.n_inputs() == 48 {
        for (g, name) in ["stretch", "pressure", "acc", "gyro"].iter().enumerate() {
            let mut big: f64 = 0.0;
            for j in 0..48 {
                if j % 12 / 3 == g {
                    big = big.max(r.weights[(j + 1, 0)].abs()).max(r.weights[(j + 1, 1)].abs());
                }
            }
            m.add(&format!("readout.max_weight_{name}"), big, "1", "largest |weight| in this sensor group");
        }
    }
}

fn offline(m: &mut Metrics, s: &Setup, train: &[Sample]) {
    m.add(
        "offline.nrmse_2d",
        score::offline_nrmse(train, s.washout),
        "1",
        "√mean‖p − p̂‖² / R̂ on the fitted teacher-forced rows (§6.1)",
    );
    let rows = &train[s.washout..];
    let out: Vec<[f64; 2]> = rows.iter().map(|r| r.output).collect();
    let tgt: Vec<[f64; 2]> = rows.iter().map(|r| r.target).collect();
    for (k, a) in ["x", "y"].iter().enumerate() {
        m.add(
            &format!("offline.nrmse_{a}"),
            somalab_analysis::orbit::nrmse_axis(&out, &tgt, k),
            "1",
            "NRMSE of one axis (plain RMSE where the target has no spread)",
        );
    }
}

/// The headline run of a scenario: the protocol, its scores, the trace and figures.
fn headline(
    sc: &Scenario,
    task: &Section,
    s: &Setup,
    out: &mut Out,
    m: &mut Metrics,
) -> Result<(Vec<Sample>, Readout, Vec<Sample>, score::Score), Error> {
    let (train, readout, eval) = protocol::standard(s, sc.seed(), &mut no_perturbation)?;
    let from = task.params.int("window_from") as usize;
    let sc_ = score::score(&eval, &s.trajectory, from, s.collect);
    offline(m, s, &train);
    score::add(m, "closed_loop", &sc_);
    diagnostics(m, &readout);
    out.files.push(write_trace(out.figs, &train, &eval)?);
    out.three_panel("offline", "teacher forcing, offline readout (phase A)", &train[s.washout..])?;
    out.three_panel("closed_loop", "closed loop (phase B)", &eval)?;
    out.tip("tip_path", "tip path in closed loop", &eval)?;
    Ok((train, readout, eval, sc_))
}

/// Runs the experiment of `task.kind`.
pub fn run(sc: &Scenario, task: &Section, figs: &Path) -> Result<(Metrics, Vec<String>), Error> {
    let mut s = setup(task)?;
    let mut m = Metrics::default();
    let mut out = Out {
        figs,
        files: Vec::new(),
        title: sc.name.clone(),
    };
    match task.kind.as_str() {
        "soft-circle" => {
            headline(sc, task, &s, &mut out, &mut m)?;
        }
        other => {
            let _ = &mut s;
            return Err(Error::Other(format!("unknown soft-arm task `{other}`")));
        }
    }
    Ok((m, out.files))
}
