//! `somalab sweep report DIR --metric M`: the metric over the swept keys, from `sweep.csv`.
//! Two keys give a map of seed means with the runs per cell; one key a line of seed means with
//! a ± s.d. band; either way a table of the best points (`best_METRIC.csv`). Runs that did not
//! complete, or have no value for the metric, are left out and the counts say so.

use std::collections::BTreeMap;
use std::path::PathBuf;

use somalab_analysis::sweep_figures::{band, grid_map, GridMap};
use somalab_core::Error;

use super::Plan;
use crate::rundir::write_atomic;

/// What to draw.
pub struct ReportOptions {
    /// The metric's dotted name (a column of sweep.csv).
    pub metric: String,
    /// The key along x (default: the first swept key).
    pub x: Option<String>,
    /// The key along y (default: the second swept key, if any).
    pub y: Option<String>,
    /// Rank the best points by the smallest mean instead of the largest.
    pub smallest: bool,
}

struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn read_table(plan: &Plan) -> Result<Table, Error> {
    let path = plan.dir.join("sweep.csv");
    let bad = |why: String| Error::BadFile {
        file: path.display().to_string(),
        reason: why,
    };
    let mut r = csv::Reader::from_path(&path)
        .map_err(|e| bad(format!("{e}; `somalab sweep collect DIR` writes it")))?;
    let head = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.map(|x| x.iter().map(String::from).collect())
                .map_err(|e| bad(e.to_string()))
        })
        .collect::<Result<_, _>>()?;
    Ok(Table { head, rows })
}

fn column(t: &Table, name: &str, flag: &str, what: &str) -> Result<usize, Error> {
    t.head
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| Error::BadValue {
            key: flag.into(),
            value: format!("\"{name}\""),
            expected: format!("{what} of this sweep: {}", {
                let mut v: Vec<&str> = t.head.iter().map(String::as_str).collect();
                v.retain(|h| !["id", "point", "seed", "complete", "wall_s"].contains(h));
                v.join(", ")
            }),
        })
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Draws the report; returns the files written (relative to the sweep directory).
pub fn report(plan: &Plan, o: &ReportOptions) -> Result<Vec<PathBuf>, Error> {
    let t = read_table(plan)?;
    let mi = column(&t, &o.metric, "--metric", "a metric")?;
    let keys = &plan.keys;
    let x = match &o.x {
        Some(k) => k.clone(),
        None => keys.first().cloned().ok_or_else(|| Error::BadValue {
            key: "--x".into(),
            value: "none".into(),
            expected: "a swept key; this sweep sweeps seeds only".into(),
        })?,
    };
    let y = o.y.clone().or_else(|| {
        if o.x.is_none() {
            keys.get(1).cloned()
        } else {
            None
        }
    });
    let xi = column(&t, &x, "--x", "a swept key")?;
    let yi = y
        .as_ref()
        .map(|k| column(&t, k, "--y", "a swept key"))
        .transpose()?;
    let ci = column(&t, "complete", "--metric", "a column")?;
    // Seed (and other keys') values per cell, in swept order.
    let order = |k: &str| -> Vec<String> {
        let mut seen = Vec::new();
        for p in &plan.points {
            if let Some((_, v)) = p.values.iter().find(|(kk, _)| kk == k) {
                if !seen.contains(v) {
                    seen.push(v.clone());
                }
            }
        }
        seen
    };
    let xs = order(&x);
    let ys = y
        .as_deref()
        .map(order)
        .unwrap_or_else(|| vec![String::new()]);
    let mut cells: BTreeMap<(usize, usize), Vec<f64>> = BTreeMap::new();
    let mut left_out = 0usize;
    for r in &t.rows {
        let v: Option<f64> = r[mi].parse().ok().filter(|v: &f64| v.is_finite());
        let cx = xs.iter().position(|s| *s == r[xi]);
        let cy = match yi {
            Some(i) => ys.iter().position(|s| *s == r[i]),
            None => Some(0),
        };
        match (v, r[ci] == "true", cx, cy) {
            (Some(v), true, Some(cx), Some(cy)) => cells.entry((cx, cy)).or_default().push(v),
            _ => left_out += 1,
        }
    }
    std::fs::create_dir_all(plan.dir.join("figures")).map_err(|e| Error::io(&plan.dir, e))?;
    let mut written = Vec::new();
    let fig = |name: String, png: Vec<u8>, written: &mut Vec<PathBuf>| -> Result<(), Error> {
        let rel = PathBuf::from("figures").join(format!("{name}.png"));
        write_atomic(&plan.dir.join(&rel), &png)?;
        written.push(rel);
        Ok(())
    };
    let stat = |cx: usize, cy: usize| {
        let v = cells.get(&(cx, cy)).cloned().unwrap_or_default();
        let (m, s) = mean_sd(&v);
        (m, s, v.len())
    };
    let title = if left_out > 0 {
        format!(
            "{} ({left_out} runs left out: incomplete or no value)",
            o.metric
        )
    } else {
        o.metric.clone()
    };
    if let (Some(yk), Some(_)) = (&y, yi) {
        let mut values = Vec::new();
        let mut counts = Vec::new();
        for cy in 0..ys.len() {
            for cx in 0..xs.len() {
                let (m, _, n) = stat(cx, cy);
                values.push(m);
                counts.push(n);
            }
        }
        let png = grid_map(&GridMap {
            title: &title,
            x: (&x, &xs),
            y: (yk, &ys),
            values: &values,
            counts: &counts,
        })?;
        fig(
            format!(
                "map_{}__{}_{}",
                file_safe(&o.metric),
                file_safe(&x),
                file_safe(yk)
            ),
            png,
            &mut written,
        )?;
    } else {
        let pts: Vec<(f64, f64, f64, usize)> = (0..xs.len())
            .filter_map(|cx| {
                let xv: f64 = xs[cx].parse().ok()?;
                let (m, s, n) = stat(cx, 0);
                Some((xv, m, s, n))
            })
            .collect();
        if pts.is_empty() {
            return Err(Error::BadValue {
                key: "--x".into(),
                value: format!("\"{x}\""),
                expected: "a key with numeric values for a line (give --y too for a map)".into(),
            });
        }
        fig(
            format!("line_{}__{}", file_safe(&o.metric), file_safe(&x)),
            band(&title, &x, &o.metric, &pts)?,
            &mut written,
        )?;
    }
    // The best points, by their seed mean.
    let mut best: Vec<(usize, usize, f64, f64, usize)> = cells
        .keys()
        .map(|&(cx, cy)| {
            let (m, s, n) = stat(cx, cy);
            (cx, cy, m, s, n)
        })
        .filter(|b| b.2.is_finite())
        .collect();
    best.sort_by(|a, b| {
        let o2 = a.2.total_cmp(&b.2);
        if o.smallest {
            o2
        } else {
            o2.reverse()
        }
    });
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::Other(format!("best.csv: {e}"));
    let mut head = vec![x.clone()];
    head.extend(y.clone());
    head.extend([
        format!("{}_mean", o.metric),
        format!("{}_sd", o.metric),
        "runs".into(),
    ]);
    w.write_record(&head).map_err(csv_err)?;
    for b in &best {
        let mut row = vec![xs[b.0].clone()];
        if y.is_some() {
            row.push(ys[b.1].clone());
        }
        row.extend([format!("{}", b.2), format!("{}", b.3), b.4.to_string()]);
        w.write_record(&row).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Other(format!("best.csv: {e}")))?;
    let best_file = PathBuf::from(format!("best_{}.csv", file_safe(&o.metric)));
    write_atomic(&plan.dir.join(&best_file), &bytes)?;
    written.push(best_file);
    println!(
        "best points by {} ({} seed mean):",
        o.metric,
        if o.smallest { "smallest" } else { "largest" }
    );
    for b in best.iter().take(10) {
        let at = match &y {
            Some(yk) => format!("{x}={} {yk}={}", xs[b.0], ys[b.1]),
            None => format!("{x}={}", xs[b.0]),
        };
        println!("  {at}: {:.4} ± {:.4} ({} runs)", b.2, b.3, b.4);
    }
    Ok(written)
}
