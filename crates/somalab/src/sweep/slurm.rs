//! A sweep as a Slurm job array: `DIR/slurm/sweep.sbatch` runs chunk `$SLURM_ARRAY_TASK_ID`
//! of the points through `somalab sweep chunk`, and Slurm does the scheduling. Chunks keep the
//! array within Slurm's default `MaxArraySize` (1001: indices 0–1000), whatever the sweep's size.
//! The runs land in the shared `DIR/runs/`; `sweep status` and `sweep collect` read them there.

use std::path::{Path, PathBuf};
use std::process::Command;

use somalab_core::Error;

use super::exec::finished;
use super::Plan;
use crate::rundir::write_atomic;

/// The most array tasks a sweep asks for (Slurm's default MaxArraySize is 1001).
pub const MAX_ARRAY_TASKS: usize = 1000;

/// What the job array asks of Slurm.
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (Slurm's format, e.g. 2:00:00).
    pub time: Option<String>,
    /// `--mem` (e.g. 2G).
    pub mem: Option<String>,
    /// Array tasks running at once (`%K`).
    pub parallelism: Option<usize>,
    /// Write the script only, do not submit it.
    pub dry_run: bool,
}

/// The number of array tasks for `points` runs: one per run up to [`MAX_ARRAY_TASKS`].
pub fn chunks(points: usize) -> usize {
    points.clamp(1, MAX_ARRAY_TASKS)
}

/// The points of chunk `i` of `n`: contiguous, sizes differing by at most one.
pub fn chunk_range(points: usize, i: usize, n: usize) -> std::ops::Range<usize> {
    let (base, extra) = (points / n, points % n);
    let start = i * base + i.min(extra);
    start..start + base + usize::from(i < extra)
}

fn safe_word(flag: &str, v: &str) -> Result<String, Error> {
    if v.is_empty()
        || !v
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_:.,".contains(c))
    {
        return Err(Error::BadValue {
            key: flag.into(),
            value: format!("\"{v}\""),
            expected: "letters, digits and - _ : . , only (as Slurm writes it, e.g. 2:00:00 or 4G)"
                .into(),
        });
    }
    Ok(v.to_string())
}

/// Checks the options before anything is written.
pub fn check(o: &SlurmOptions) -> Result<(), Error> {
    for (flag, v) in [
        ("--partition", &o.partition),
        ("--time", &o.time),
        ("--mem", &o.mem),
    ] {
        if let Some(v) = v {
            safe_word(flag, v)?;
        }
    }
    if o.parallelism == Some(0) {
        return Err(Error::BadValue {
            key: "--array-parallelism".into(),
            value: "0".into(),
            expected: "at least 1".into(),
        });
    }
    Ok(())
}

/// Refuses, before the sweep directory is written, a directory the job array cannot use: one
/// whose absolute path holds whitespace (`#SBATCH` lines cannot quote it).
pub fn check_paths(dir: &Path) -> Result<(), Error> {
    let abs = std::path::absolute(dir).map_err(|e| Error::io(dir, e))?;
    let resolved = std::fs::canonicalize(&abs).unwrap_or(abs);
    if resolved.to_string_lossy().contains(char::is_whitespace) {
        return Err(Error::BadValue {
            key: "--out".into(),
            value: resolved.display().to_string(),
            expected: "a path without spaces (#SBATCH lines cannot quote them); nothing was \
                       written"
                .into(),
        });
    }
    Ok(())
}

fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// The sbatch script of `plan`'s job array.
pub fn script(plan: &Plan, o: &SlurmOptions, exe: &Path, dir: &Path) -> Result<String, Error> {
    let n = chunks(plan.points.len());
    let mut s = String::from("#!/bin/bash\n# Written by `somalab sweep --slurm`: one array task per chunk of the sweep's points.\n");
    let name: String = plan
        .source
        .1
        .trim_end_matches(".toml")
        .rsplit('/')
        .next()
        .unwrap_or("sweep")
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_')
        .collect();
    s.push_str(&format!("#SBATCH --job-name=somalab-{name}\n"));
    let array = match o.parallelism {
        Some(k) if k >= 1 => format!("0-{}%{k}", n - 1),
        Some(_) => {
            return Err(Error::BadValue {
                key: "--array-parallelism".into(),
                value: "0".into(),
                expected: "at least 1".into(),
            })
        }
        None => format!("0-{}", n - 1),
    };
    s.push_str(&format!("#SBATCH --array={array}\n"));
    s.push_str("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n");
    s.push_str(&format!(
        "#SBATCH --output={}/slurm/task-%A_%a.out\n",
        dir.display()
    ));
    if let Some(p) = &o.partition {
        s.push_str(&format!(
            "#SBATCH --partition={}\n",
            safe_word("--partition", p)?
        ));
    }
    if let Some(t) = &o.time {
        s.push_str(&format!("#SBATCH --time={}\n", safe_word("--time", t)?));
    }
    if let Some(m) = &o.mem {
        s.push_str(&format!("#SBATCH --mem={}\n", safe_word("--mem", m)?));
    }
    s.push_str(&format!(
        "exec {} sweep chunk {} --index \"$SLURM_ARRAY_TASK_ID\" --of {n}\n",
        quoted(exe),
        quoted(dir)
    ));
    Ok(s)
}

/// Writes `DIR/slurm/sweep.sbatch` and, unless a dry run, submits it with `sbatch`; returns
/// the script's path and the job id.
pub fn submit(plan: &Plan, o: &SlurmOptions) -> Result<(PathBuf, Option<String>), Error> {
    check_paths(&plan.dir)?;
    let dir = std::fs::canonicalize(&plan.dir).map_err(|e| Error::io(&plan.dir, e))?;
    let exe = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .map_err(|e| Error::Other(format!("cannot find the somalab binary to call: {e}")))?;
    let text = script(plan, o, &exe, &dir)?;
    let slurm = dir.join("slurm");
    std::fs::create_dir_all(&slurm).map_err(|e| Error::io(&slurm, e))?;
    let path = slurm.join("sweep.sbatch");
    write_atomic(&path, text.as_bytes())?;
    if o.dry_run {
        return Ok((path, None));
    }
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(&path)
        .output()
        .map_err(|e| Error::Missing {
            needed_by: "--slurm".into(),
            what: format!("Slurm's sbatch ({e})"),
            fix: "run on a Slurm login node, or use --dry-run to write the script only".into(),
        })?;
    if !out.status.success() {
        return Err(Error::Other(format!(
            "sbatch refused {}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    write_atomic(&slurm.join("job_id"), format!("{id}\n").as_bytes())?;
    Ok((path, Some(id)))
}

/// Runs chunk `index` of `of` (one array task), one point after another, skipping finished
/// ones; returns (runs made, of which incomplete).
pub fn run_chunk(plan: &Plan, index: usize, of: usize) -> Result<(usize, usize), Error> {
    if of == 0 || index >= of {
        return Err(Error::BadValue {
            key: "--index".into(),
            value: format!("{index} of {of}"),
            expected: "an index below --of (Slurm's $SLURM_ARRAY_TASK_ID)".into(),
        });
    }
    let (mut ran, mut incomplete) = (0, 0);
    for p in &plan.points[chunk_range(plan.points.len(), index, of)] {
        if finished(plan, p) {
            continue;
        }
        let sc = plan.scenario(p)?;
        let s = crate::run::run(
            &sc,
            &crate::run::RunOptions {
                out: Some(plan.run_dir(p)),
                progress: false,
                quiet: true,
            },
            &format!("somalab sweep chunk (array task {index})"),
        )?;
        ran += 1;
        if !s.complete {
            incomplete += 1;
        }
    }
    Ok((ran, incomplete))
}

/// The job's array tasks by state, from `squeue` (None when there is no job or no squeue).
pub fn queue_states(dir: &Path) -> Option<Vec<(String, usize)>> {
    let id = std::fs::read_to_string(dir.join("slurm/job_id")).ok()?;
    let out = Command::new("squeue")
        .args(["-h", "-r", "-j", id.trim(), "-o", "%T"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let mut counts: Vec<(String, usize)> = Vec::new();
    for state in String::from_utf8_lossy(&out.stdout).lines() {
        match counts.iter_mut().find(|c| c.0 == state) {
            Some(c) => c.1 += 1,
            None => counts.push((state.to_string(), 1)),
        }
    }
    Some(counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_every_point_once_and_fit_the_array_limit() {
        for points in [1, 24, 999, 1000, 1001, 4321, 100_000] {
            let n = chunks(points);
            assert!(n <= MAX_ARRAY_TASKS);
            let mut next = 0;
            for i in 0..n {
                let r = chunk_range(points, i, n);
                assert_eq!(r.start, next);
                assert!(!r.is_empty());
                next = r.end;
            }
            assert_eq!(next, points);
        }
    }
}
