//! Sweeps: a grid (or random samples) of `--set` values, times seeds, expanded into points,
//! each an ordinary scenario run. Parsing and expansion only; running the points and writing
//! their directories is the front end's (the command line's `somalab sweep`).
//!
//! Axes are written as `--set` would take them: `KEY=V1,V2,…` (values as written) or
//! `KEY=START:STOP:STEP` (numbers, STOP included when the steps land on it). Seeds are `A..B`
//! (inclusive) or `A,B,…`. Random sampling draws `N` points, each key uniform in `LO:HI`, from a
//! seeded generator, so the same spec always gives the same points.

use somalab_core::{Error, Rng};

/// The most values one axis may take, and the most points a sweep may have without `--yes`.
pub const MAX_AXIS_VALUES: usize = 100_000;
/// Points a sweep may have before it needs `--yes` (or a larger `--max-points`).
pub const DEFAULT_MAX_POINTS: usize = 1000;

/// One swept key and the values it takes, as `--set` text.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The key, e.g. `brain.kappa`.
    pub key: String,
    /// Its values, as text for `--set`.
    pub values: Vec<String>,
}

/// A key drawn uniformly from `[lo, hi]` by random sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// The key.
    pub key: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// How the points are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// Every combination of the axes' values (the first axis varies slowest).
    Grid(Vec<Axis>),
    /// `n` points, each key uniform in its range, drawn with `seed`.
    Random {
        /// Number of points.
        n: usize,
        /// The keys and their ranges.
        ranges: Vec<Range>,
        /// Seed of the sampling generator (not of the runs).
        seed: u64,
    },
}

/// One run of a sweep: its number, its values and its seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Index of the parameter point (shared by its seeds).
    pub index: usize,
    /// `(key, value)` pairs as `--set` text.
    pub values: Vec<(String, String)>,
    /// The run's seed (`run.seed`).
    pub seed: u64,
}

impl Point {
    /// The run's name inside the sweep directory: `p00012-s3`.
    pub fn id(&self) -> String {
        format!("p{:05}-s{}", self.index, self.seed)
    }

    /// The point's `--set` values, the seed last.
    pub fn sets(&self) -> Vec<String> {
        let mut s: Vec<String> = self
            .values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        s.push(format!("run.seed={}", self.seed));
        s
    }
}

fn bad(key: &str, value: &str, expected: impl Into<String>) -> Error {
    Error::BadValue {
        key: key.into(),
        value: value.into(),
        expected: expected.into(),
    }
}

fn split_key<'a>(arg: &'a str, what: &str, form: &str) -> Result<(&'a str, &'a str), Error> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && k.contains('.') => Ok((k.trim(), v.trim())),
        _ => Err(bad(
            what,
            arg,
            format!("{form}, e.g. brain.kappa={}", form_example(what)),
        )),
    }
}

fn form_example(what: &str) -> &'static str {
    if what == "--range" {
        "0.2:0.8"
    } else {
        "0.2,0.4,0.6 or brain.kappa=0.2:0.6:0.1"
    }
}

fn number(key: &str, text: &str) -> Result<f64, Error> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| bad(key, text, "a finite number"))
}

fn decimals(text: &str) -> usize {
    let t = text.trim();
    if t.contains(['e', 'E']) {
        return 12;
    }
    t.split_once('.').map_or(0, |(_, f)| f.len())
}

/// "-0" and "-0.00" read as 0.
fn zero_unsigned(text: String) -> String {
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// `KEY=V1,V2,…` or `KEY=START:STOP:STEP`.
pub fn parse_axis(arg: &str) -> Result<Axis, Error> {
    let (key, spec) = split_key(arg, "--grid", "KEY=V1,V2,… or KEY=START:STOP:STEP")?;
    let grid_key = format!("--grid {key}");
    let values: Vec<String> = if spec.contains(':') && !spec.contains(['"', '[']) {
        let parts: Vec<&str> = spec.split(':').collect();
        let [a, b, s] = parts[..] else {
            return Err(bad(&grid_key, spec, "START:STOP:STEP, e.g. 0.2:0.6:0.1"));
        };
        let (start, stop, step) = (
            number(&grid_key, a)?,
            number(&grid_key, b)?,
            number(&grid_key, s)?,
        );
        if step == 0.0 {
            return Err(bad(
                &grid_key,
                spec,
                "a step other than 0 (START:STOP:STEP)",
            ));
        }
        if (stop - start) * step < 0.0 {
            return Err(bad(
                &grid_key,
                spec,
                format!(
                    "a STOP that the step reaches from START ({} with a {} step): swap them, or \
                     flip the step's sign",
                    if step > 0.0 {
                        "STOP ≥ START"
                    } else {
                        "STOP ≤ START"
                    },
                    if step > 0.0 { "positive" } else { "negative" }
                ),
            ));
        }
        // The steps are counted, not accumulated, and STOP is kept when within 1e-9 steps.
        let n = ((stop - start) / step + 1e-9).floor();
        if n + 1.0 > MAX_AXIS_VALUES as f64 {
            return Err(bad(
                &grid_key,
                spec,
                format!("at most {MAX_AXIS_VALUES} values on one axis: a larger step"),
            ));
        }
        let d = decimals(a).max(decimals(s));
        let points: Vec<f64> = (0..=n as usize).map(|i| start + i as f64 * step).collect();
        let fixed: Vec<String> = points
            .iter()
            .map(|v| zero_unsigned(format!("{v:.d$}")))
            .collect();
        let distinct = fixed.windows(2).all(|w| w[0] != w[1]);
        if distinct {
            fixed
        } else {
            // Too few decimals to tell the values apart (a step in exponent notation, or
            // finer than 1e-12): each value at 15 significant digits, shortest text.
            points
                .iter()
                .map(|v| {
                    let rounded: f64 = format!("{v:.14e}").parse().unwrap_or(*v);
                    zero_unsigned(format!("{rounded}"))
                })
                .collect()
        }
    } else {
        spec.split(',').map(|v| v.trim().to_string()).collect()
    };
    if values.is_empty() || values.iter().any(String::is_empty) {
        return Err(bad(
            &grid_key,
            spec,
            "a non-empty list of values, e.g. 0.2,0.4 (no empty item)",
        ));
    }
    if values.len() > MAX_AXIS_VALUES {
        return Err(bad(
            &grid_key,
            spec,
            format!("at most {MAX_AXIS_VALUES} values on one axis"),
        ));
    }
    Ok(Axis {
        key: key.to_string(),
        values,
    })
}

/// `KEY=LO:HI` for random sampling.
pub fn parse_range(arg: &str) -> Result<Range, Error> {
    let (key, spec) = split_key(arg, "--range", "KEY=LO:HI")?;
    let range_key = format!("--range {key}");
    let Some((lo, hi)) = spec.split_once(':') else {
        return Err(bad(&range_key, spec, "LO:HI, e.g. 0.2:0.8"));
    };
    let (lo, hi) = (number(&range_key, lo)?, number(&range_key, hi)?);
    if lo >= hi {
        return Err(bad(&range_key, spec, "LO below HI, e.g. 0.2:0.8"));
    }
    Ok(Range {
        key: key.to_string(),
        lo,
        hi,
    })
}

/// `A..B` (inclusive), `A,B,…` or `A`.
pub fn parse_seeds(arg: &str) -> Result<Vec<u64>, Error> {
    let seed = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| bad("--seeds", arg, "whole numbers: A..B (inclusive) or A,B,…"))
    };
    let seeds: Vec<u64> = if let Some((a, b)) = arg.split_once("..") {
        let (a, b) = (seed(a)?, seed(b.trim_start_matches('='))?);
        if b < a {
            return Err(bad("--seeds", arg, "A..B with A ≤ B, e.g. 1..20"));
        }
        if b - a >= MAX_AXIS_VALUES as u64 {
            return Err(bad(
                "--seeds",
                arg,
                format!("at most {MAX_AXIS_VALUES} seeds"),
            ));
        }
        (a..=b).collect()
    } else {
        arg.split(',').map(seed).collect::<Result<_, _>>()?
    };
    let mut seen = std::collections::BTreeSet::new();
    if let Some(d) = seeds.iter().find(|s| !seen.insert(**s)) {
        return Err(bad("--seeds", arg, format!("each seed once ({d} twice)")));
    }
    Ok(seeds)
}

/// The number of points `sampling × seeds` expands to (saturating).
pub fn count(sampling: &Sampling, seeds: usize) -> usize {
    let per = match sampling {
        Sampling::Grid(axes) => axes
            .iter()
            .fold(1usize, |n, a| n.saturating_mul(a.values.len())),
        Sampling::Random { n, .. } => *n,
    };
    per.saturating_mul(seeds.max(1))
}

/// The number of points `sampling × seeds` expands to, as a float that cannot overflow (for
/// the resource bound, checked before anything is expanded).
pub fn count_f64(sampling: &Sampling, seeds: usize) -> f64 {
    let per = match sampling {
        Sampling::Grid(axes) => axes.iter().map(|a| a.values.len() as f64).product(),
        Sampling::Random { n, .. } => *n as f64,
    };
    per * seeds.max(1) as f64
}

/// Refuses a key swept twice.
pub fn check_keys(sampling: &Sampling) -> Result<(), Error> {
    let keys: Vec<&str> = match sampling {
        Sampling::Grid(a) => a.iter().map(|a| a.key.as_str()).collect(),
        Sampling::Random { ranges, .. } => ranges.iter().map(|r| r.key.as_str()).collect(),
    };
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].contains(k) {
            return Err(bad(
                k,
                "swept twice",
                "each key on one --grid or --range only",
            ));
        }
        if *k == "run.seed" {
            return Err(bad(k, "swept", "seeds through --seeds, not a grid"));
        }
    }
    Ok(())
}

/// Every point, in order: parameter points (the first axis slowest), each with every seed.
pub fn expand(sampling: &Sampling, seeds: &[u64]) -> Vec<Point> {
    let params: Vec<Vec<(String, String)>> = match sampling {
        Sampling::Grid(axes) => {
            let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
            for a in axes {
                out = out
                    .into_iter()
                    .flat_map(|p| {
                        a.values.iter().map(move |v| {
                            let mut q = p.clone();
                            q.push((a.key.clone(), v.clone()));
                            q
                        })
                    })
                    .collect();
            }
            out
        }
        Sampling::Random { n, ranges, seed } => {
            // A stream of its own ("SWEEP"), apart from any run's.
            let mut rng = Rng::derive(*seed, 0x0053_5745_4550);
            (0..*n)
                .map(|_| {
                    ranges
                        .iter()
                        .map(|r| {
                            let v = r.lo + (r.hi - r.lo) * rng.uniform();
                            (r.key.clone(), format!("{v}"))
                        })
                        .collect()
                })
                .collect()
        }
    };
    let seeds: Vec<u64> = if seeds.is_empty() {
        vec![1]
    } else {
        seeds.to_vec()
    };
    params
        .into_iter()
        .enumerate()
        .flat_map(|(index, values)| {
            seeds.iter().map(move |&seed| Point {
                index,
                values: values.clone(),
                seed,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_count_their_steps_and_keep_stop() {
        let a = parse_axis("brain.kappa=0.1:0.5:0.1").unwrap();
        assert_eq!(a.values, ["0.1", "0.2", "0.3", "0.4", "0.5"]);
        let a = parse_axis("body.damping=1:10:3").unwrap();
        assert_eq!(a.values, ["1", "4", "7", "10"]);
        let a = parse_axis("x.y=1:-1:-0.5").unwrap();
        assert_eq!(
            a.values,
            ["1.0", "0.5", "0.0", "-0.5", "-1.0"].map(|v| v.to_string())
        );
        let a = parse_axis("brain.kind=dep,reservoir").unwrap();
        assert_eq!(a.values, ["dep", "reservoir"]);
    }

    #[test]
    fn bad_axes_name_the_key_and_the_fix() {
        for (arg, says) in [
            ("brain.kappa=0:1:0", "other than 0"),
            ("brain.kappa=1:0:0.1", "STOP ≥ START"),
            ("brain.kappa=", "non-empty"),
            ("brain.kappa=1,,2", "non-empty"),
            ("kappa=1,2", "KEY=V1"),
            ("brain.kappa=0:1e9:1e-9", "at most"),
            ("brain.kappa=a:1:0.1", "finite number"),
        ] {
            let e = parse_axis(arg).unwrap_err().to_string();
            assert!(e.contains(says), "{arg}: {e}");
        }
        assert!(parse_seeds("5..1").is_err());
        assert!(parse_seeds("1,1").is_err());
        assert!(parse_range("brain.kappa=1:1").is_err());
    }

    #[test]
    fn grid_times_seeds_expands_first_axis_slowest() {
        let s = Sampling::Grid(vec![
            parse_axis("a.x=1,2").unwrap(),
            parse_axis("a.y=3,4,5").unwrap(),
        ]);
        let seeds = parse_seeds("1..2").unwrap();
        let p = expand(&s, &seeds);
        assert_eq!(p.len(), count(&s, seeds.len()));
        assert_eq!(p.len(), 12);
        assert_eq!(p[0].sets(), ["a.x=1", "a.y=3", "run.seed=1"]);
        assert_eq!(p[1].sets(), ["a.x=1", "a.y=3", "run.seed=2"]);
        assert_eq!(p[11].sets(), ["a.x=2", "a.y=5", "run.seed=2"]);
        assert_eq!(p[11].id(), "p00005-s2");
    }

    #[test]
    fn random_points_are_the_same_for_the_same_seed_and_inside_their_range() {
        let s = Sampling::Random {
            n: 50,
            ranges: vec![parse_range("brain.kappa=0.2:0.8").unwrap()],
            seed: 7,
        };
        let (a, b) = (expand(&s, &[1]), expand(&s, &[1]));
        assert_eq!(a, b);
        for p in &a {
            let v: f64 = p.values[0].1.parse().unwrap();
            assert!((0.2..=0.8).contains(&v), "{v}");
        }
    }
}
