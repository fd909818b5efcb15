//! `somalab som train` and `somalab som eval`: self-organizing maps from the command line, with
//! MiniSom's conventions (docs/model/som.md §6.1): CSVs with a header line, codebooks one node per row in
//! row-major order (node = i·cols + j), schedules by MiniSom's names.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;
use somalab_analysis::figures;
use somalab_brains::som::lattice::Adjacency;
use somalab_brains::som::{metrics, Lattice, Neighborhood, Schedule, Som, SomConfig, Topology};
use somalab_core::{Error, Rng};

use crate::csvio::{read_numeric, NonFinite};
use crate::rundir::write_atomic;

/// Options of `somalab som train`.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Training data CSV.
    pub data: PathBuf,
    /// Lattice rows.
    pub rows: usize,
    /// Lattice columns.
    pub cols: usize,
    /// `rectangular` or `hexagonal`.
    pub topology: String,
    /// Wrap the lattice.
    pub toroidal: bool,
    /// Kernel name.
    pub neighborhood: String,
    /// σ₀.
    pub sigma: f64,
    /// η₀.
    pub learning_rate: f64,
    /// Schedule of η (MiniSom name).
    pub decay: String,
    /// Schedule of σ (MiniSom name).
    pub sigma_decay: String,
    /// Number of updates (ignored with an order file).
    pub iterations: Option<usize>,
    /// Start codebook CSV.
    pub init: Option<PathBuf>,
    /// `random` (data samples) or `pca`.
    pub init_method: String,
    /// Sample order file.
    pub order: Option<PathBuf>,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Output codebook CSV.
    pub out: PathBuf,
    /// Output metrics JSON.
    pub metrics: Option<PathBuf>,
    /// Output figure directory.
    pub figures: Option<PathBuf>,
}

fn read(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|e| Error::BadFile {
        file: path.display().to_string(),
        reason: format!("cannot read it ({e})"),
    })
}

fn read_matrix(path: &Path) -> Result<(Vec<String>, Vec<f64>), Error> {
    let (cols, data) = read_numeric(&read(path)?, &path.display().to_string(), NonFinite::Refuse)?;
    if data.is_empty() {
        return Err(Error::BadFile {
            file: path.display().to_string(),
            reason: "no data rows after the header".into(),
        });
    }
    Ok((cols, data))
}

fn lattice(rows: usize, cols: usize, topology: &str, toroidal: bool) -> Result<Lattice, Error> {
    let topo = match topology {
        "rectangular" => Topology::Rectangular,
        "hexagonal" => Topology::Hexagonal,
        other => {
            return Err(Error::BadValue {
                key: "--topology".into(),
                value: format!("\"{other}\""),
                expected: "rectangular or hexagonal".into(),
            })
        }
    };
    Lattice::new(rows, cols, topo, toroidal)
}

fn read_order(path: &Path, n: usize) -> Result<Vec<usize>, Error> {
    let file = path.display().to_string();
    let mut order = Vec::new();
    for (i, line) in read(path)?.lines().enumerate() {
        let s = line.trim();
        if s.is_empty() {
            continue;
        }
        let k: usize = s.parse().map_err(|_| Error::BadFile {
            file: file.clone(),
            reason: format!(
                "line {}: `{s}` is not a sample index (0-based integer)",
                i + 1
            ),
        })?;
        if k >= n {
            return Err(Error::BadFile {
                file: file.clone(),
                reason: format!(
                    "line {}: sample index {k} is out of range (the data has {n} rows, 0 … {})",
                    i + 1,
                    n - 1
                ),
            });
        }
        order.push(k);
    }
    if order.is_empty() {
        return Err(Error::BadFile {
            file,
            reason: "no sample index in the order file".into(),
        });
    }
    Ok(order)
}

/// MiniSom's random order: `arange(T) % n`, shuffled (Fisher–Yates with the ChaCha8 stream).
fn random_order(iterations: usize, n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..iterations).map(|t| t % n).collect();
    for i in (1..order.len()).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        order.swap(i, j);
    }
    order
}

/// Every metric of a map on data, as JSON.
pub fn evaluate(som: &Som, data: &[f64]) -> serde_json::Value {
    let lat = som.config().lattice;
    let mut m = json!({
        "n_samples": data.len() / som.config().dim,
        "quantization_error": metrics::quantization_error(som, data),
        "msqe": metrics::mean_squared_quantization_error(som, data),
        "hits": metrics::hits(som, data),
    });
    match lat.topology {
        Topology::Rectangular => {
            m["te_4"] = json!(metrics::topographic_error(som, data, Adjacency::Four));
            m["te_8"] = json!(metrics::topographic_error(som, data, Adjacency::Eight));
            m["topographic_error"] = m["te_8"].clone();
            m["topographic_error_convention"] =
                json!("te_8 (rectangular 8-neighbourhood, MiniSom's)");
        }
        Topology::Hexagonal => {
            m["te_hex"] = json!(metrics::topographic_error(som, data, Adjacency::Hex));
            m["topographic_error"] = m["te_hex"].clone();
            m["topographic_error_convention"] =
                json!("te_hex (hexagonal 6-neighbourhood, MiniSom's)");
        }
    }
    m
}

/// The codebook as CSV, one node per row; an error, and nothing written, if any weight is not
/// finite (a degenerate width or rate).
fn codebook_csv(som: &Som, header: &[String], what: &str) -> Result<Vec<u8>, Error> {
    let n = som.config().lattice.len();
    let data: Vec<f64> = (0..n).flat_map(|i| som.node(i).to_vec()).collect();
    if let Some(k) = data.iter().position(|v| !v.is_finite()) {
        let d = header.len().max(1);
        return Err(Error::Numerical {
            what: "som train".into(),
            reason: format!(
                "weight `{}` of node {} is {}: the map diverged (check --sigma and \
                 --learning-rate); no codebook was written",
                header.get(k % d).map_or("?", String::as_str),
                k / d,
                data[k]
            ),
        });
    }
    crate::csvio::numeric_csv(what, header, &data)
}

/// `somalab som train`; returns the metrics.
pub fn train(o: &TrainOptions) -> Result<serde_json::Value, Error> {
    let (header, data) = read_matrix(&o.data)?;
    let d = header.len();
    let n = data.len() / d;
    let lat = lattice(o.rows, o.cols, &o.topology, o.toroidal)?;
    let cfg = SomConfig {
        lattice: lat,
        dim: d,
        learning_rate: o.learning_rate,
        sigma: o.sigma,
        neighborhood: Neighborhood::from_name(&o.neighborhood)?,
        eta_schedule: Schedule::from_name(&o.decay)?,
        sigma_schedule: Schedule::from_name(&o.sigma_decay)?,
    };
    let mut som = Som::new(cfg)?;
    let mut rng = Rng::new(o.seed);
    match &o.init {
        Some(path) => {
            let (cols, w) = read_matrix(path)?;
            if cols.len() != d {
                return Err(Error::BadFile {
                    file: path.display().to_string(),
                    reason: format!("the codebook has {} columns, the data {d}", cols.len()),
                });
            }
            if w.len() / d != lat.len() {
                return Err(Error::BadFile {
                    file: path.display().to_string(),
                    reason: format!(
                        "{} nodes, the {}×{} map has {}",
                        w.len() / d,
                        o.rows,
                        o.cols,
                        lat.len()
                    ),
                });
            }
            som.set_weights(&w)?;
        }
        None => match o.init_method.as_str() {
            "random" => som.init_random_samples(&data, &mut rng),
            "pca" => som.init_pca(&data)?,
            other => {
                return Err(Error::BadValue {
                    key: "--init-method".into(),
                    value: format!("\"{other}\""),
                    expected: "random or pca".into(),
                })
            }
        },
    }
    let order = match (&o.order, o.iterations) {
        (Some(p), _) => read_order(p, n)?,
        (None, Some(t)) if t > 0 => random_order(t, n, &mut rng),
        _ => {
            return Err(Error::BadValue {
                key: "--iterations".into(),
                value: "(missing)".into(),
                expected: "a number of updates ≥ 1, or an --order file".into(),
            })
        }
    };
    // QE and TE during training at 20 checkpoints, on at most 2000 rows.
    let probe_rows = n.min(2000);
    let probe = &data[..probe_rows * d];
    let checkpoints = 20usize.min(order.len());
    let mut curve = Vec::new();
    let mut train_s = 0.0;
    let t_max = order.len() as f64;
    let chunk = order.len().div_ceil(checkpoints);
    for (c, part) in order.chunks(chunk).enumerate() {
        let start = Instant::now();
        for (k, &idx) in part.iter().enumerate() {
            let t = (c * chunk + k) as f64;
            som.update(&data[idx * d..(idx + 1) * d], t, t_max);
        }
        train_s += start.elapsed().as_secs_f64();
        if o.figures.is_some() {
            let qe = metrics::quantization_error(&som, probe);
            let te = metrics::topographic_error(&som, probe, lat.default_adjacency());
            curve.push(((c * chunk + part.len()) as f64, qe, te));
        }
    }
    let mut m = evaluate(&som, &data);
    m["updates"] = json!(order.len());
    m["train_wall_s"] = json!(train_s);
    m["updates_per_s"] = json!(order.len() as f64 / train_s.max(1e-12));
    m["seed"] = json!(o.seed);
    m["rng"] = json!(somalab_core::RNG_ALGORITHM);
    let codebook = codebook_csv(&som, &header, &o.out.display().to_string())?;
    write_atomic(&o.out, &codebook)?;
    if let Some(p) = &o.metrics {
        write_atomic(
            p,
            serde_json::to_string_pretty(&m)
                .unwrap_or_default()
                .as_bytes(),
        )?;
    }
    if let Some(dir) = &o.figures {
        draw(&som, &data, &curve, dir, &header)?;
    }
    Ok(m)
}

fn draw(
    som: &Som,
    data: &[f64],
    curve: &[(f64, f64, f64)],
    dir: &Path,
    header: &[String],
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let lat = som.config().lattice;
    let d = som.config().dim;
    let fig = |name: &str, r: Result<Vec<u8>, figures::FigureError>| {
        let png = r.map_err(|e| Error::Figure {
            name: name.into(),
            message: e.to_string(),
        })?;
        crate::rundir::write_atomic(&dir.join(name), &png)
    };
    // The lattice over the first two data columns.
    let (jx, jy) = (0, if d > 1 { 1 } else { 0 });
    let points: Vec<(f64, f64)> = data.chunks_exact(d).map(|x| (x[jx], x[jy])).collect();
    let nodes: Vec<(f64, f64)> = (0..lat.len())
        .map(|i| (som.node(i)[jx], som.node(i)[jy]))
        .collect();
    let adj = lat.default_adjacency();
    let mut segments = Vec::new();
    for i in 0..lat.len() {
        for j in i + 1..lat.len() {
            let near = match adj {
                Adjacency::Eight => lat.adjacent(i, j, Adjacency::Four),
                other => lat.adjacent(i, j, other),
            };
            if near {
                segments.push((nodes[i], nodes[j]));
            }
        }
    }
    fig(
        "lattice.png",
        figures::points_and_segments(
            "map lattice over the data",
            &header[jx],
            &header[jy],
            &points,
            &nodes,
            &segments,
        ),
    )?;
    let u = metrics::u_matrix(som);
    fig(
        "u_matrix.png",
        figures::heatmaps(
            "U-matrix (mean distance to lattice neighbours)",
            &[figures::Heat {
                label: format!("{}×{}", lat.rows, lat.cols),
                rows: lat.rows,
                cols: lat.cols,
                data: &u,
                axes: ("column", "row"),
            }],
        ),
    )?;
    if !curve.is_empty() {
        let qe: Vec<(f64, f64)> = curve.iter().map(|c| (c.0, c.1)).collect();
        let te: Vec<(f64, f64)> = curve.iter().map(|c| (c.0, c.2)).collect();
        fig(
            "training.png",
            figures::stacked(
                "quantization and topographic error during training",
                "updates",
                &[
                    ("QE".into(), vec![("QE".into(), qe)]),
                    ("TE".into(), vec![("TE".into(), te)]),
                ],
            ),
        )?;
    }
    Ok(())
}

/// `somalab som eval`: metrics of a stored codebook on data.
pub fn eval(
    data: &Path,
    codebook: &Path,
    rows: usize,
    cols: usize,
    topology: &str,
    toroidal: bool,
) -> Result<serde_json::Value, Error> {
    let (header, x) = read_matrix(data)?;
    let (wh, w) = read_matrix(codebook)?;
    if wh.len() != header.len() {
        return Err(Error::BadFile {
            file: codebook.display().to_string(),
            reason: format!(
                "the codebook has {} columns, the data {}",
                wh.len(),
                header.len()
            ),
        });
    }
    let lat = lattice(rows, cols, topology, toroidal)?;
    if w.len() / wh.len() != lat.len() {
        return Err(Error::BadFile {
            file: codebook.display().to_string(),
            reason: format!(
                "{} nodes, the {rows}×{cols} map has {}",
                w.len() / wh.len(),
                lat.len()
            ),
        });
    }
    let cfg = SomConfig {
        lattice: lat,
        dim: header.len(),
        learning_rate: 0.5,
        sigma: 1.0,
        neighborhood: Neighborhood::Gaussian,
        eta_schedule: Schedule::Constant,
        sigma_schedule: Schedule::Constant,
    };
    let mut som = Som::new(cfg)?;
    som.set_weights(&w)?;
    Ok(evaluate(&som, &x))
}
