//! `sweep.csv`: one row per finished run, in point order: its id, point, seed, swept values,
//! `complete`, wall time and every scalar metric any run wrote (empty where a run has none).
//! Built from the run directories alone, so a local sweep and a Slurm array collect alike.

use std::collections::BTreeSet;
use std::path::Path;

use serde_json::Value as Json;
use somalab_core::Error;
use somalab_experiments::sweep::Point;

use super::exec::finished;
use super::Plan;
use crate::rundir::write_atomic;

/// Where a sweep stands.
pub struct SweepStatus {
    /// Runs in the sweep.
    pub total: usize,
    /// Runs with a run directory.
    pub finished: usize,
    /// Of those, runs whose manifest says `complete: false`.
    pub incomplete: usize,
    /// Runs being written now (a partial directory whose process is alive).
    pub in_flight: usize,
}

fn read_json(path: &Path) -> Result<Json, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::BadFile {
        file: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Every scalar metric of a `metrics.json` tree, by dotted name (None: no value).
fn scalars(v: &Json, prefix: &str, out: &mut Vec<(String, Option<f64>)>) {
    if let Some(o) = v.as_object() {
        if let (Some(val), true) = (o.get("value"), o.contains_key("unit")) {
            if !val.is_array() {
                out.push((prefix.to_string(), val.as_f64()));
            }
            return;
        }
        for (k, child) in o {
            let name = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            scalars(child, &name, out);
        }
    }
}

struct Row {
    point: Point,
    complete: bool,
    wall_s: f64,
    metrics: Vec<(String, Option<f64>)>,
}

fn read_row(plan: &Plan, p: &Point) -> Result<Row, Error> {
    let dir = plan.run_dir(p);
    let manifest = read_json(&dir.join("manifest.json"))?;
    let mut metrics = Vec::new();
    if let Ok(m) = read_json(&dir.join("metrics.json")) {
        scalars(&m, "", &mut metrics);
    }
    Ok(Row {
        point: p.clone(),
        complete: manifest["complete"].as_bool().unwrap_or(false),
        wall_s: manifest["timings"]["wall_s"].as_f64().unwrap_or(f64::NAN),
        metrics,
    })
}

/// Writes `DIR/sweep.csv` from the finished runs; returns how many rows it has.
pub fn collect(plan: &Plan) -> Result<usize, Error> {
    let rows: Vec<Row> = plan
        .points
        .iter()
        .filter(|p| finished(plan, p))
        .map(|p| read_row(plan, p))
        .collect::<Result<_, _>>()?;
    let names: BTreeSet<&str> = rows
        .iter()
        .flat_map(|r| r.metrics.iter().map(|m| m.0.as_str()))
        .collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::Other(format!("sweep.csv: {e}"));
    let mut head = vec!["id".to_string(), "point".into(), "seed".into()];
    head.extend(plan.keys.iter().cloned());
    head.extend(["complete".into(), "wall_s".into()]);
    head.extend(names.iter().map(|n| n.to_string()));
    w.write_record(&head).map_err(csv_err)?;
    let num = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map(|x| format!("{x}"))
            .unwrap_or_default()
    };
    for r in &rows {
        let mut line = vec![
            r.point.id(),
            r.point.index.to_string(),
            r.point.seed.to_string(),
        ];
        line.extend(r.point.values.iter().map(|(_, v)| v.clone()));
        line.push(r.complete.to_string());
        line.push(num(Some(r.wall_s)));
        for n in &names {
            line.push(num(r.metrics.iter().find(|m| m.0 == *n).and_then(|m| m.1)));
        }
        w.write_record(&line).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Other(format!("sweep.csv: {e}")))?;
    write_atomic(&plan.dir.join("sweep.csv"), &bytes)?;
    Ok(rows.len())
}

/// Counts finished, incomplete and in-flight runs.
pub fn status(plan: &Plan) -> Result<SweepStatus, Error> {
    let mut s = SweepStatus {
        total: plan.points.len(),
        finished: 0,
        incomplete: 0,
        in_flight: 0,
    };
    for p in &plan.points {
        if finished(plan, p) {
            s.finished += 1;
            let m = read_json(&plan.run_dir(p).join("manifest.json"))?;
            if !m["complete"].as_bool().unwrap_or(false) {
                s.incomplete += 1;
            }
        }
    }
    s.in_flight = crate::rundir::partials_in(&plan.dir.join("runs"), None)
        .iter()
        .filter(|p| match p.liveness() {
            crate::rundir::Liveness::Alive => true,
            // Written on another node: in flight while the sweep's job is queued or running.
            crate::rundir::Liveness::Unknown => super::exec::slurm_job_active(&plan.dir),
            crate::rundir::Liveness::Dead => false,
        })
        .count();
    Ok(s)
}

/// `points.csv` back into points.
pub fn read_points(path: &Path) -> Result<Vec<Point>, Error> {
    let bad = |why: String| Error::BadFile {
        file: path.display().to_string(),
        reason: why,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let head: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    if head.len() < 3 || head[..3] != ["id", "point", "seed"] {
        return Err(bad("its header is not id,point,seed,…".into()));
    }
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let field = |i: usize| rec.get(i).unwrap_or_default();
        out.push(Point {
            index: field(1)
                .parse()
                .map_err(|_| bad(format!("point `{}`", field(1))))?,
            seed: field(2)
                .parse()
                .map_err(|_| bad(format!("seed `{}`", field(2))))?,
            values: head[3..]
                .iter()
                .enumerate()
                .map(|(j, k)| (k.clone(), field(3 + j).to_string()))
                .collect(),
        });
    }
    Ok(out)
}
