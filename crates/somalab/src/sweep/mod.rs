//! `somalab sweep`: a grid or random samples of `--set` values times seeds, each point an
//! ordinary run directory under `DIR/runs/`, run in parallel, resumable, and collected into
//! `DIR/sweep.csv` (README.md, "Sweeps").
//!
//! A sweep directory holds `sweep.toml` (the resolved spec), `source.toml` (the scenario text
//! the points were made from), `points.csv` (each run's id, values and seed), `runs/ID/` and
//! `sweep.csv`. Rerunning the same command skips the runs that finished; a different spec in
//! the same directory is refused.

mod exec;
mod report;
pub mod slurm;
mod table;

pub use exec::{run_points, SweepOutcome};
pub use report::{report, ReportOptions};
pub use slurm::SlurmOptions;
pub use table::{collect, status, SweepStatus};

use std::path::{Path, PathBuf};

use somalab_core::Error;
use somalab_experiments::scenario::Scenario;
use somalab_experiments::sweep::{self, Point, Sampling};
use somalab_experiments::{catalog, closed_loop};

use crate::rundir::write_atomic;

/// What the command line gives a sweep.
pub struct SweepArgs {
    /// Catalog name or scenario file.
    pub target: String,
    /// Fixed `--set` values, applied to every point.
    pub sets: Vec<String>,
    /// `--grid` axes.
    pub grid: Vec<String>,
    /// `--seeds` (default: the scenario's own seed only).
    pub seeds: Option<String>,
    /// `--random N`.
    pub random: Option<usize>,
    /// `--range KEY=LO:HI` for random sampling.
    pub range: Vec<String>,
    /// Seed of the random sampling.
    pub sample_seed: u64,
    /// Points allowed without `yes`.
    pub max_points: usize,
    /// Accept more points than `max_points`.
    pub yes: bool,
    /// The sweep directory.
    pub out: PathBuf,
}

/// A checked sweep: every point parsed (and, for closed loops, built) before any run starts.
pub struct Plan {
    /// The sweep directory.
    pub dir: PathBuf,
    /// The scenario text and its file name.
    pub source: (String, String),
    /// Fixed `--set` values.
    pub sets: Vec<String>,
    /// The swept keys, in column order.
    pub keys: Vec<String>,
    /// Every run.
    pub points: Vec<Point>,
    /// `sweep.toml`'s text.
    pub spec: String,
}

impl Plan {
    /// The scenario of `point`.
    pub fn scenario(&self, point: &Point) -> Result<Scenario, Error> {
        let mut sets = self.sets.clone();
        sets.extend(point.sets());
        Scenario::parse(&self.source.0, &self.source.1, &sets)
    }

    /// Where `point`'s run directory goes.
    pub fn run_dir(&self, point: &Point) -> PathBuf {
        self.dir.join("runs").join(point.id())
    }
}

fn sampling(args: &SweepArgs) -> Result<Sampling, Error> {
    let s = match args.random {
        Some(n) => {
            if !args.grid.is_empty() {
                return Err(Error::BadValue {
                    key: "--random".into(),
                    value: n.to_string(),
                    expected: "either --grid axes or --random N with --range keys, not both".into(),
                });
            }
            if n == 0 || args.range.is_empty() {
                return Err(Error::BadValue {
                    key: "--random".into(),
                    value: n.to_string(),
                    expected: "N ≥ 1 with at least one --range KEY=LO:HI".into(),
                });
            }
            Sampling::Random {
                n,
                ranges: args
                    .range
                    .iter()
                    .map(|r| sweep::parse_range(r))
                    .collect::<Result<_, _>>()?,
                seed: args.sample_seed,
            }
        }
        None => {
            if !args.range.is_empty() {
                return Err(Error::BadValue {
                    key: "--range".into(),
                    value: args.range.join(" "),
                    expected: "--range with --random N (a grid takes --grid)".into(),
                });
            }
            if args.grid.is_empty() && args.seeds.is_none() {
                return Err(Error::BadValue {
                    key: "--grid".into(),
                    value: "none".into(),
                    expected: "at least one --grid KEY=V1,V2,… (or --seeds, or --random N)".into(),
                });
            }
            Sampling::Grid(
                args.grid
                    .iter()
                    .map(|g| sweep::parse_axis(g))
                    .collect::<Result<_, _>>()?,
            )
        }
    };
    sweep::check_keys(&s)?;
    Ok(s)
}

/// A seed as TOML holds it: an integer up to 2^63 − 1, above that its digits as a string
/// (TOML's integers are 64-bit signed; a cast would store 2^64 − 1 as −1).
fn seed_value(seed: u64) -> toml::Value {
    match i64::try_from(seed) {
        Ok(i) => toml::Value::Integer(i),
        Err(_) => toml::Value::String(seed.to_string()),
    }
}

/// A seed written by [`seed_value`] (or by hand): a non-negative integer or its digits.
fn read_seed(v: &toml::Value) -> Option<u64> {
    match v {
        toml::Value::Integer(i) => u64::try_from(*i).ok(),
        toml::Value::String(s) => s.trim().parse().ok(),
        _ => None,
    }
}

fn spec_text(args: &SweepArgs, s: &Sampling, seeds: &[u64], n: usize, file: &str) -> String {
    let mut t = toml::Table::new();
    let mut sw = toml::Table::new();
    sw.insert("target".into(), args.target.clone().into());
    sw.insert("file".into(), file.into());
    sw.insert(
        "sets".into(),
        toml::Value::Array(args.sets.iter().map(|v| v.clone().into()).collect()),
    );
    sw.insert(
        "seeds".into(),
        toml::Value::Array(seeds.iter().map(|v| seed_value(*v)).collect()),
    );
    sw.insert("points".into(), (n as i64).into());
    match s {
        Sampling::Grid(axes) => {
            let a: Vec<toml::Value> = axes
                .iter()
                .map(|a| {
                    let mut x = toml::Table::new();
                    x.insert("key".into(), a.key.clone().into());
                    x.insert(
                        "values".into(),
                        toml::Value::Array(a.values.iter().map(|v| v.clone().into()).collect()),
                    );
                    toml::Value::Table(x)
                })
                .collect();
            sw.insert("grid".into(), toml::Value::Array(a));
        }
        Sampling::Random { n, ranges, seed } => {
            let mut r = toml::Table::new();
            r.insert("n".into(), (*n as i64).into());
            r.insert("seed".into(), seed_value(*seed));
            for x in ranges {
                r.insert(
                    x.key.clone(),
                    toml::Value::Array(vec![x.lo.into(), x.hi.into()]),
                );
            }
            sw.insert("random".into(), toml::Value::Table(r));
        }
    }
    t.insert("sweep".into(), toml::Value::Table(sw));
    toml::to_string(&t).unwrap_or_default()
}

/// A sweep file (`scenarios/sweeps/*.toml`): a `[sweep]` table in the form `sweep.toml` is
/// written in, with `target`, and any of `sets`, `seeds`, `grid` and `random`. Its values come
/// first; the command line's are added to them.
fn from_file(args: &SweepArgs) -> Result<Option<SweepArgs>, Error> {
    let path = Path::new(&args.target);
    if path.extension().is_none_or(|e| e != "toml") || !path.is_file() {
        return Ok(None);
    }
    let text = somalab_core::limits::read_text(path, somalab_core::limits::FILE_BYTES)?;
    let Ok(doc) = text.parse::<toml::Table>() else {
        return Ok(None);
    };
    let Some(sw) = doc.get("sweep").and_then(|v| v.as_table()) else {
        return Ok(None);
    };
    let file = args.target.clone();
    let bad = |key: &str, expected: &str| Error::BadValue {
        key: format!("sweep.{key}"),
        value: format!("in {file}"),
        expected: expected.into(),
    };
    let words = |v: &toml::Value| -> Option<String> {
        match v {
            toml::Value::String(s) => Some(s.clone()),
            toml::Value::Integer(i) => Some(i.to_string()),
            toml::Value::Float(f) => Some(f.to_string()),
            toml::Value::Boolean(b) => Some(b.to_string()),
            _ => None,
        }
    };
    let target = sw.get("target").and_then(|v| v.as_str()).ok_or_else(|| {
        bad(
            "target",
            "the scenario to sweep, e.g. target = \"dep-pendulum\"",
        )
    })?;
    let mut out = SweepArgs {
        target: target.to_string(),
        sets: Vec::new(),
        grid: Vec::new(),
        seeds: args.seeds.clone(),
        random: args.random,
        range: Vec::new(),
        sample_seed: args.sample_seed,
        max_points: args.max_points,
        yes: args.yes,
        out: args.out.clone(),
    };
    for v in sw
        .get("sets")
        .and_then(|v| v.as_array())
        .into_iter()
        .flatten()
    {
        out.sets.push(
            v.as_str()
                .ok_or_else(|| bad("sets", "a list of \"KEY=VALUE\" texts"))?
                .into(),
        );
    }
    out.sets.extend(args.sets.iter().cloned());
    if let (Some(seeds), None) = (sw.get("seeds"), &args.seeds) {
        let list: Vec<String> = seeds
            .as_array()
            .ok_or_else(|| bad("seeds", "a list of whole numbers"))?
            .iter()
            .map(|v| read_seed(v).map(|i| i.to_string()))
            .collect::<Option<_>>()
            .ok_or_else(|| bad("seeds", "a list of whole numbers from 0 to 2^64 − 1"))?;
        out.seeds = Some(list.join(","));
    }
    for a in sw
        .get("grid")
        .and_then(|v| v.as_array())
        .into_iter()
        .flatten()
    {
        let key = a.get("key").and_then(|v| v.as_str());
        let values: Option<Vec<String>> = a
            .get("values")
            .and_then(|v| v.as_array())
            .map(|v| v.iter().filter_map(words).collect());
        match (key, values) {
            (Some(k), Some(v)) if !v.iter().any(|x| x.contains(',')) => {
                out.grid.push(format!("{k}={}", v.join(",")))
            }
            _ => {
                return Err(bad(
                    "grid",
                    "[[sweep.grid]] tables with key = \"…\" and values = [ … ] (no commas inside a value)",
                ))
            }
        }
    }
    out.grid.extend(args.grid.iter().cloned());
    if let Some(r) = sw.get("random").and_then(|v| v.as_table()) {
        out.random = match r.get("n") {
            None => None,
            Some(v) => Some(
                v.as_integer()
                    .and_then(|n| usize::try_from(n).ok())
                    .ok_or_else(|| bad("random.n", "a whole number of points, at least 1"))?,
            ),
        };
        if let Some(v) = r.get("seed") {
            out.sample_seed = read_seed(v).ok_or_else(|| {
                bad(
                    "random.seed",
                    "a whole number from 0 to 2^64 − 1 (as digits in quotes above 2^63 − 1)",
                )
            })?;
        }
        for (k, v) in r.iter().filter(|(k, _)| *k != "n" && *k != "seed") {
            let lh: Option<Vec<f64>> = v.as_array().map(|a| {
                a.iter()
                    .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect()
            });
            match lh.as_deref() {
                Some([lo, hi]) => out.range.push(format!("{k}={lo}:{hi}")),
                _ => return Err(bad(&format!("random.{k}"), "[LO, HI]")),
            }
        }
    }
    out.range.extend(args.range.iter().cloned());
    Ok(Some(out))
}

/// Parses and checks a sweep: the axes, the seeds, the number of points, every point's
/// scenario (and for closed loops its build), and the sweep directory. Nothing is written.
pub fn plan(args: &SweepArgs) -> Result<Plan, Error> {
    let merged = from_file(args)?;
    let args = merged.as_ref().unwrap_or(args);
    let s = sampling(args)?;
    let (text, file) = catalog::load(&args.target)?;
    let base = Scenario::parse(&text, &file, &args.sets)?;
    let seeds = match &args.seeds {
        Some(a) => sweep::parse_seeds(a)?,
        None => vec![base.seed()],
    };
    somalab_core::limits::check(
        "the sweep",
        "--grid, --random or --seeds",
        somalab_core::limits::Measure::Count,
        sweep::count_f64(&s, seeds.len()),
        somalab_core::limits::SWEEP_POINTS,
    )?;
    let n = sweep::count(&s, seeds.len());
    if n > args.max_points && !args.yes {
        return Err(Error::BadValue {
            key: "--grid".into(),
            value: format!("{n} runs"),
            expected: format!(
                "at most {} runs without --yes (or raise --max-points)",
                args.max_points
            ),
        });
    }
    let points = sweep::expand(&s, &seeds);
    let keys: Vec<String> = points
        .first()
        .map(|p| p.values.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let plan = Plan {
        dir: args.out.clone(),
        source: (text, file.clone()),
        sets: args.sets.clone(),
        keys,
        spec: spec_text(args, &s, &seeds, n, &file),
        points,
    };
    // Every parameter point checked as `check` would; seeds do not change what is valid.
    let mut last_index = usize::MAX;
    for p in &plan.points {
        if p.index == last_index {
            continue;
        }
        last_index = p.index;
        let sc = plan.scenario(p).map_err(|e| at_point(p, e))?;
        if sc.task.is_none() {
            closed_loop::build(&sc).map_err(|e| at_point(p, e))?;
        }
    }
    check_dir(&plan)?;
    Ok(plan)
}

fn at_point(p: &Point, e: Error) -> Error {
    match e {
        Error::BadValue {
            key,
            value,
            expected,
        } => Error::BadValue {
            key,
            value: format!("{value} (at sweep point {})", p.id()),
            expected,
        },
        other => other,
    }
}

/// The sweep directory may be new, empty, or this very sweep (to resume it); anything else is
/// refused, and nothing in it is touched.
fn check_dir(plan: &Plan) -> Result<(), Error> {
    let d = &plan.dir;
    match std::fs::symlink_metadata(d) {
        Err(_) => return Ok(()),
        Ok(m) if !m.file_type().is_dir() => {
            return Err(Error::BadValue {
                key: "--out".into(),
                value: d.display().to_string(),
                expected: "a new directory, an empty one or an earlier sweep's: this is not a \
                           directory (a file, a link, a FIFO or a device), and it is left as it is"
                    .into(),
            })
        }
        Ok(_) => {}
    }
    let spec = d.join("sweep.toml");
    if spec.is_file() {
        let old = std::fs::read_to_string(&spec).map_err(|e| Error::io(&spec, e))?;
        let source = std::fs::read_to_string(d.join("source.toml")).unwrap_or_default();
        if old != plan.spec || source != plan.source.0 {
            return Err(Error::BadValue {
                key: "--out".into(),
                value: d.display().to_string(),
                expected: "a new directory: it holds another sweep (its sweep.toml or \
                           source.toml differ from this one's); resume it with its own \
                           command, or choose another --out"
                    .into(),
            });
        }
        return Ok(());
    }
    let foreign = std::fs::read_dir(d)
        .map_err(|e| Error::io(d, e))?
        .filter_map(Result::ok)
        .next();
    if let Some(f) = foreign {
        return Err(Error::BadValue {
            key: "--out".into(),
            value: d.display().to_string(),
            expected: format!(
                "a new or empty directory, or an earlier sweep (it holds {} and no sweep.toml; \
                 somalab writes into no directory it did not make)",
                f.file_name().to_string_lossy()
            ),
        });
    }
    Ok(())
}

/// Writes `sweep.toml`, `source.toml` and `points.csv` (once; the same on a resume).
pub fn write_spec(plan: &Plan) -> Result<(), Error> {
    let d = &plan.dir;
    std::fs::create_dir_all(d.join("runs")).map_err(|e| Error::io(d, e))?;
    write_atomic(&d.join("sweep.toml"), plan.spec.as_bytes())?;
    write_atomic(&d.join("source.toml"), plan.source.0.as_bytes())?;
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["id".to_string(), "point".into(), "seed".into()];
    head.extend(plan.keys.iter().cloned());
    let csv_err = |e: csv::Error| Error::Other(format!("points.csv: {e}"));
    w.write_record(&head).map_err(csv_err)?;
    for p in &plan.points {
        let mut row = vec![p.id(), p.index.to_string(), p.seed.to_string()];
        row.extend(p.values.iter().map(|(_, v)| v.clone()));
        w.write_record(&row).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Other(format!("points.csv: {e}")))?;
    write_atomic(&d.join("points.csv"), &bytes)
}

/// Reads a sweep directory's plan back (for `collect`, `status` and `report`).
pub fn load(dir: &Path) -> Result<Plan, Error> {
    let spec_path = dir.join("sweep.toml");
    let spec = std::fs::read_to_string(&spec_path).map_err(|_| Error::BadValue {
        key: "sweep directory".into(),
        value: dir.display().to_string(),
        expected: "a directory made by `somalab sweep` (it has no sweep.toml)".into(),
    })?;
    let t: toml::Table = spec.parse().map_err(|e| Error::BadFile {
        file: spec_path.display().to_string(),
        reason: format!("{e}"),
    })?;
    let sw = t.get("sweep").and_then(|v| v.as_table());
    let get_str = |k: &str| {
        sw.and_then(|s| s.get(k))
            .and_then(|v| v.as_str())
            .map(String::from)
    };
    let strings = |k: &str| -> Vec<String> {
        sw.and_then(|s| s.get(k))
            .and_then(|v| v.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    };
    let file = get_str("file").unwrap_or_else(|| "source.toml".into());
    let text = std::fs::read_to_string(dir.join("source.toml"))
        .map_err(|e| Error::io(&dir.join("source.toml"), e))?;
    let points = table::read_points(&dir.join("points.csv"))?;
    let keys = points
        .first()
        .map(|p| p.values.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    Ok(Plan {
        dir: dir.to_path_buf(),
        source: (text, file),
        sets: strings("sets"),
        keys,
        points,
        spec,
    })
}
