//! The `somalab` command line. Exit codes: 0 ok, 1 run failed (the message says why), 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use somalab::run::{RunOptions, VERSION};
use somalab::{bench, brain_cmd, bridge_cmd, run, sweep};
use somalab_bridge::Pace;
use somalab_core::Error;
use somalab_experiments::catalog;
use somalab_experiments::scenario::{Scenario, Side};

#[derive(Parser)]
#[command(name = "somalab", version = VERSION, about = "Self-organizing, model-free sensorimotor control of robot bodies")]
struct Cli {
    /// Raise every resource bound 64× (memory, output, work per simulated minute, sweep points,
    /// video frames; README.md, "Reliability"): the input then takes what it needs.
    #[arg(long, global = true)]
    allow_large: bool,
    #[command(subcommand)]
    command: Command,
}

// Parsed once per process: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// List the scenario catalog.
    List,
    /// Run a scenario (catalog name or .toml file) and write a run directory.
    Run {
        /// Catalog name or path to a scenario file.
        scenario: String,
        /// Override a key: --set brain.kappa=0.3 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Seed of the ChaCha8 generator (overrides run.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Run directory (default runs/NAME-TIMESTAMP).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar and no summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a closed-loop scenario live in a window: watch it, handle the body, tune the brain
    /// (built with `--features view`; docs/view.md).
    View {
        /// Catalog name or path to a scenario file.
        scenario: String,
        /// Override a key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Seed (overrides run.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Where saved runs go (default runs/).
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// Start paused.
        #[arg(long)]
        paused: bool,
        /// Start at this speed, × real time (0.1 to 100), or `max`: as fast as possible.
        #[arg(long, default_value = "1")]
        speed: String,
        /// Close after this many seconds of wall time and print the real-time factor reached.
        #[arg(long, value_name = "SECONDS")]
        quit_after: Option<f64>,
    },
    /// Remove the partial directories (`.NAME.partial-*`) that killed runs left in DIR, listing
    /// each; those still being written, or not provably somalab's, stay.
    Clean {
        /// The directory holding them (e.g. runs/, or a sweep's runs/).
        dir: PathBuf,
        /// Also remove partial directories made on other hosts (whose processes this host
        /// cannot see): only once their jobs are over.
        #[arg(long)]
        other_hosts: bool,
    },
    /// Check a scenario and print it with every default filled in, without running it.
    Check {
        /// Catalog name or path to a scenario file.
        scenario: String,
        /// Override a key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Redraw metrics and figures of a run directory from its recording.
    Report {
        /// The run directory.
        dir: PathBuf,
    },
    /// Draw a video of a closed-loop run from its recording (MP4 through ffmpeg, else GIF).
    Render {
        /// The run directory.
        dir: PathBuf,
        /// Output file, .mp4 or .gif (default DIR/render.mp4, or .gif without ffmpeg).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Frames per second.
        #[arg(long, default_value_t = 25.0)]
        fps: f64,
        /// First shown time, s (default: the recording's start).
        #[arg(long)]
        from: Option<f64>,
        /// Last shown time, s (default: the recording's end).
        #[arg(long)]
        to: Option<f64>,
        /// Frame width in pixels, 64 … 4096 (an MP4 takes the even number at or below it).
        #[arg(long, default_value_t = 640)]
        width: u32,
        /// Frame height in pixels.
        #[arg(long, default_value_t = 480)]
        height: u32,
        /// Up to two recorded channels plotted beside the body, e.g. --channels y0,bob_x.
        #[arg(long, value_delimiter = ',')]
        channels: Vec<String>,
        /// Show the brain's recorded matrix (Ĉ) beside the body.
        #[arg(long)]
        matrix: bool,
    },
    /// Parameters of a kind (body, brain, task, analysis or figure), or of [run], [record] or
    /// [bridge].
    Params {
        /// body, brain, task, analysis or figure (with a kind), or run, record or bridge.
        section: String,
        /// The kind, e.g. dep or muscle_arm; `somalab kinds SECTION` lists them.
        kind: Option<String>,
    },
    /// The kinds a scenario can name in a section (body, brain, task, analysis, figure).
    Kinds {
        /// body, brain, task, analysis or figure; all of them when left out.
        section: Option<String>,
    },
    /// Run a brain open loop over recorded sensor data.
    Brain {
        #[command(subcommand)]
        command: BrainCommand,
    },
    /// Self-organizing maps (MiniSom conventions).
    Som {
        #[command(subcommand)]
        command: SomCommand,
    },
    /// Serve a brain over UDP at a robot's pace (docs/protocol.md); writes a run directory.
    Serve {
        /// Catalog name or scenario file with the [brain] (and [record], analyses, [bridge]).
        #[arg(long)]
        brain: String,
        /// Address to listen on, ADDR:PORT (port 0: any free port, printed at start).
        #[arg(long, required_unless_present = "ros2", conflicts_with = "ros2")]
        listen: Option<String>,
        /// Serve over ROS 2 topics NAMESPACE/to_brain and NAMESPACE/to_robot instead of UDP
        /// (needs a build with --features ros2).
        #[arg(long, value_name = "NAMESPACE")]
        ros2: Option<String>,
        /// Start the brain from a snapshot (snapshots/final.json of an earlier serve or run).
        #[arg(long)]
        restore: Option<PathBuf>,
        /// Override a key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Run directory (default runs/NAME-serve-TIMESTAMP).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Put a simulated body behind the protocol, against `somalab serve` at ADDR:PORT.
    Robot {
        /// Catalog name or scenario file with the [body] (and [run], body events, [bridge]).
        scenario: String,
        /// The brain's address, ADDR:PORT.
        #[arg(long, required_unless_present = "ros2", conflicts_with = "ros2")]
        connect: Option<String>,
        /// Talk over ROS 2 topics under NAMESPACE instead of UDP (needs --features ros2).
        #[arg(long, value_name = "NAMESPACE")]
        ros2: Option<String>,
        /// Keep the body's pace on the wall clock (else lock-step: wait for every answer).
        #[arg(long)]
        realtime: bool,
        /// With --realtime: simulated seconds per wall second.
        #[arg(long, default_value_t = 1.0, requires = "realtime")]
        speed: f64,
        /// Override a key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Seed (overrides run.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Run directory (default runs/NAME-robot-TIMESTAMP).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Change a parameter of a served brain while it runs: somalab param 127.0.0.1:9870 brain.kappa=0.3
    Param {
        /// The brain's address, ADDR:PORT.
        addr: String,
        /// KEY=VALUE (brain.KEY=VALUE, or learning=on|off).
        assignment: String,
    },
    /// Performance: medians and ratios against references measured in the same run.
    Bench {
        /// What to measure: all, dep (the DEP tick against NumPy and its memory floor), physics
        /// (every body, and the flagship against MuJoCo when installed) or som (against MiniSom).
        #[arg(default_value = "all")]
        what: String,
        /// Repetitions per measurement (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
    },
    /// Sweep a scenario over --grid values (or --random samples) times --seeds: one run
    /// directory per point, in parallel, resumable; sweep.csv collects them.
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepCommand>,
        /// Catalog name, path to a scenario file, or a sweep file (a [sweep] table).
        scenario: Option<String>,
        /// A swept key: KEY=V1,V2,… or KEY=START:STOP:STEP (repeatable; every combination runs).
        #[arg(long = "grid", value_name = "KEY=VALUES")]
        grid: Vec<String>,
        /// Seeds of every point: A..B (inclusive) or A,B,… (default: the scenario's seed).
        #[arg(long)]
        seeds: Option<String>,
        /// Draw N random points instead of a grid (each --range key uniform).
        #[arg(long, value_name = "N")]
        random: Option<usize>,
        /// With --random: KEY=LO:HI (repeatable).
        #[arg(long = "range", value_name = "KEY=LO:HI")]
        range: Vec<String>,
        /// With --random: the seed of the sampling (not of the runs).
        #[arg(long, default_value_t = 1)]
        sample_seed: u64,
        /// A fixed override for every point (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Runs at a time (default: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Sweep directory (default runs/sweep-NAME-TIMESTAMP); the same --out resumes a sweep.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs allowed without --yes.
        #[arg(long, default_value_t = somalab_experiments::sweep::DEFAULT_MAX_POINTS)]
        max_points: usize,
        /// Accept more than --max-points runs.
        #[arg(long)]
        yes: bool,
        /// No progress bar and no summary.
        #[arg(long)]
        quiet: bool,
        /// Submit the sweep to Slurm as a job array instead of running it here.
        #[arg(long)]
        slurm: bool,
        /// With --slurm: the partition.
        #[arg(long, requires = "slurm")]
        partition: Option<String>,
        /// With --slurm: the time limit of each array task (e.g. 2:00:00).
        #[arg(long, requires = "slurm")]
        time: Option<String>,
        /// With --slurm: the memory of each array task (e.g. 4G).
        #[arg(long, requires = "slurm")]
        mem: Option<String>,
        /// With --slurm: array tasks running at once.
        #[arg(long, requires = "slurm")]
        array_parallelism: Option<usize>,
        /// With --slurm: write the sbatch script, do not submit it.
        #[arg(long, requires = "slurm")]
        dry_run: bool,
        /// Remove the partial directories that killed runs of this sweep's points left (listing
        /// each) before running; other hosts' only when no Slurm job of the sweep is queued or
        /// running.
        #[arg(long)]
        clean_partials: bool,
    },
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Figures of a sweep: a map over two keys or a line over one, and the best points.
    Report {
        /// The sweep directory.
        dir: PathBuf,
        /// The metric (a column of sweep.csv), e.g. pendulum.swing_amplitude_deg.
        #[arg(long)]
        metric: String,
        /// The key along x (default: the first swept key).
        #[arg(long)]
        x: Option<String>,
        /// The key along y (default: the second swept key, unless --x is given alone).
        #[arg(long)]
        y: Option<String>,
        /// Rank the best points by the smallest mean (default: the largest).
        #[arg(long)]
        smallest: bool,
    },
    /// How many runs of a sweep are finished, incomplete and in flight.
    Status {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Rebuild sweep.csv from the run directories.
    Collect {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Run one chunk of a sweep's points (what each Slurm array task does).
    #[command(hide = true)]
    Chunk {
        /// The sweep directory.
        dir: PathBuf,
        /// The chunk ($SLURM_ARRAY_TASK_ID).
        #[arg(long)]
        index: usize,
        /// The number of chunks.
        #[arg(long)]
        of: usize,
    },
}

#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum SomCommand {
    /// Train a map on a CSV (header line; one sample per row).
    Train {
        /// Training data.
        #[arg(long)]
        data: PathBuf,
        /// Lattice rows (MiniSom's x).
        #[arg(long)]
        rows: usize,
        /// Lattice columns (MiniSom's y).
        #[arg(long)]
        cols: usize,
        /// rectangular or hexagonal.
        #[arg(long, default_value = "rectangular")]
        topology: String,
        /// Wrap the lattice into a torus.
        #[arg(long)]
        toroidal: bool,
        /// gaussian, bubble, mexican_hat, truncated_gaussian or triangle.
        #[arg(long, default_value = "gaussian")]
        neighborhood: String,
        /// Start width σ₀ in lattice units.
        #[arg(long, default_value_t = 1.0)]
        sigma: f64,
        /// Start learning rate η₀.
        #[arg(long = "learning-rate", default_value_t = 0.5)]
        learning_rate: f64,
        /// Schedule of η (MiniSom's names: asymptotic_decay, linear_decay_to_zero, …).
        #[arg(long, default_value = "asymptotic_decay")]
        decay: String,
        /// Schedule of σ (asymptotic_decay, linear_decay_to_one, inverse_decay_to_one, …).
        #[arg(long = "sigma-decay", default_value = "asymptotic_decay")]
        sigma_decay: String,
        /// Number of single-sample updates (in MiniSom's shuffled order).
        #[arg(long)]
        iterations: Option<usize>,
        /// Start codebook (one node per row, row-major i·cols + j).
        #[arg(long, conflicts_with = "init_method")]
        init: Option<PathBuf>,
        /// random (data samples) or pca.
        #[arg(long = "init-method", default_value = "random")]
        init_method: String,
        /// One 0-based sample index per line: fixes order and iteration count.
        #[arg(long)]
        order: Option<PathBuf>,
        /// Seed of the ChaCha8 generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Trained codebook CSV.
        #[arg(long)]
        out: PathBuf,
        /// Metrics JSON.
        #[arg(long)]
        metrics: Option<PathBuf>,
        /// Directory for the lattice, U-matrix and training-curve figures.
        #[arg(long)]
        figures: Option<PathBuf>,
    },
    /// Metrics of a codebook on data.
    Eval {
        /// Data CSV.
        #[arg(long)]
        data: PathBuf,
        /// Codebook CSV (one node per row, row-major).
        #[arg(long)]
        codebook: PathBuf,
        /// Lattice rows.
        #[arg(long)]
        rows: usize,
        /// Lattice columns.
        #[arg(long)]
        cols: usize,
        /// rectangular or hexagonal.
        #[arg(long, default_value = "rectangular")]
        topology: String,
        /// Toroidal lattice.
        #[arg(long)]
        toroidal: bool,
    },
}

#[derive(Subcommand)]
enum BrainCommand {
    /// Row t of SENSORS → row t of OUT (header y0,y1,…).
    Run {
        /// TOML with [run] control_hz and a [brain] table.
        #[arg(long)]
        brain: PathBuf,
        /// Input CSV: header line, one column per raw sensor, one row per tick.
        #[arg(long)]
        sensors: PathBuf,
        /// Output CSV of motor commands.
        #[arg(long)]
        out: PathBuf,
        /// Start from a stored brain snapshot.
        #[arg(long)]
        restore: Option<PathBuf>,
        /// Store the final brain state here.
        #[arg(long)]
        save: Option<PathBuf>,
    },
}

fn load(name: &str, sets: &[String], seed: Option<u64>) -> Result<Scenario, Error> {
    load_side(name, sets, seed, Side::Whole)
}

fn load_side(
    name: &str,
    sets: &[String],
    seed: Option<u64>,
    side: Side,
) -> Result<Scenario, Error> {
    let (text, file) = catalog::load(name)?;
    let mut sets = sets.to_vec();
    if let Some(s) = seed {
        sets.push(format!("run.seed={s}"));
    }
    Scenario::parse_side(&text, &file, &sets, side)
}

fn print_bridge(s: &bridge_cmd::BridgeSummary) {
    println!("{} → {}", s.ending, s.dir.display());
    if !s.counts.is_empty() {
        let c: Vec<String> = s.counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!("anomalies: {}", c.join(", "));
    }
    print_metrics(&s.report.metrics.to_json(), "");
}

/// How `somalab view` starts (read only by a build with the viewer).
#[cfg_attr(not(feature = "view"), allow(dead_code))]
struct ViewOptions {
    runs: PathBuf,
    paused: bool,
    speed: f64,
    quit_after: Option<f64>,
}

/// `somalab view`: the live lab, when this build has it.
#[cfg(feature = "view")]
fn view(scenario: &str, sets: &[String], how: ViewOptions) -> Result<(), Error> {
    let ViewOptions {
        runs,
        paused,
        speed,
        quit_after,
    } = how;
    let mut lab = somalab_viewer::Lab::open(scenario, sets)?;
    lab.paused = paused;
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let opened = std::time::Instant::now();
    let saver: somalab_viewer::Saver = Box::new(move |sc, outcome| {
        std::fs::create_dir_all(&runs).map_err(|e| Error::io(&runs, e))?;
        run::save_live(
            sc,
            outcome,
            &runs,
            &command_line,
            opened.elapsed().as_secs_f64(),
        )
    });
    let mut app = somalab_viewer::LabApp::new(lab, Some(saver));
    app.set_speed(speed);
    app.quit_after = quit_after.map(std::time::Duration::from_secs_f64);
    somalab_viewer::open_window(app)
}

/// `somalab view` in a build without the viewer: says how to get it.
#[cfg(not(feature = "view"))]
fn view(scenario: &str, sets: &[String], _how: ViewOptions) -> Result<(), Error> {
    // The scenario is still checked, so a typo is reported before the advice.
    somalab_experiments::Scenario::parse(
        &somalab_experiments::catalog::load(scenario)?.0,
        scenario,
        sets,
    )?;
    Err(Error::Unsupported {
        what: "`somalab view`".into(),
        reason: "this somalab was built without the viewer; install it with \
                 `cargo install --path crates/somalab --features view` (docs/view.md)"
            .into(),
    })
}

fn main_inner(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::List => {
            let entries = catalog::list();
            let w = entries.iter().map(|e| e.0.len()).max().unwrap_or(0);
            for (name, desc) in entries {
                println!("{name:w$}  {desc}");
            }
            Ok(())
        }
        Command::Clean { dir, other_hosts } => {
            let done = somalab::rundir::clean_partials(&dir, None, other_hosts);
            for p in &done.removed {
                println!("removed {}", p.display());
            }
            for (p, why) in &done.kept {
                println!("kept {}: {why}", p.display());
            }
            if done.removed.is_empty() && done.kept.is_empty() {
                println!("no partial directories in {}", dir.display());
            }
            Ok(())
        }
        Command::Check { scenario, set } => {
            let sc = load(&scenario, &set, None)?;
            // Build the closed loop too, so that check refuses what run would refuse before it
            // starts: a brain that does not fit the body, an inspectable the brain lacks.
            if sc.task.is_none() {
                somalab_experiments::closed_loop::build(&sc)?;
            }
            print!("{}", sc.resolved_toml);
            Ok(())
        }
        Command::Run {
            scenario,
            set,
            seed,
            out,
            quiet,
        } => {
            let sc = load(&scenario, &set, seed)?;
            let line = std::env::args().collect::<Vec<_>>().join(" ");
            let s = run::run(
                &sc,
                &RunOptions {
                    out,
                    progress: true,
                    quiet,
                },
                &line,
            )?;
            if let Some(f) = &s.failure {
                return Err(Error::Other(format!(
                    "{f}; what the run wrote up to then is in {} (manifest says complete: false)",
                    s.dir.display()
                )));
            }
            if !quiet && sc.task.is_some() {
                println!(
                    "{}: done in {:.1} s → {}",
                    sc.name,
                    s.wall_s,
                    s.dir.display()
                );
                print_metrics(&s.metrics.to_json(), "");
            } else if !quiet {
                println!(
                    "{}: {:.0} s simulated in {:.1} s ({:.1}× real time) → {}",
                    sc.name,
                    s.sim_s,
                    s.wall_s,
                    s.sim_s / s.wall_s.max(1e-9),
                    s.dir.display()
                );
                print_metrics(&s.metrics.to_json(), "");
            }
            Ok(())
        }
        Command::View {
            scenario,
            mut set,
            seed,
            runs,
            paused,
            speed,
            quit_after,
        } => {
            if let Some(s) = seed {
                set.push(format!("run.seed={s}"));
            }
            let speed = match speed.as_str() {
                "max" => f64::INFINITY,
                s => match s.parse::<f64>() {
                    Ok(v) if (0.1..=100.0).contains(&v) => v,
                    _ => {
                        return Err(Error::BadValue {
                            key: "--speed".into(),
                            value: s.into(),
                            expected: "a factor of real time from 0.1 to 100, or max".into(),
                        })
                    }
                },
            };
            if let Some(q) = quit_after {
                if !(q.is_finite() && q > 0.0) {
                    return Err(Error::BadValue {
                        key: "--quit-after".into(),
                        value: q.to_string(),
                        expected: "a number of seconds > 0".into(),
                    });
                }
            }
            let how = ViewOptions {
                runs,
                paused,
                speed,
                quit_after,
            };
            view(&scenario, &set, how)
        }
        Command::Report { dir } => {
            let (m, figs) = run::report(&dir)?;
            print_metrics(&m.to_json(), "");
            println!(
                "{} figures redrawn in {}",
                figs.len(),
                dir.join("figures").display()
            );
            Ok(())
        }
        Command::Render {
            dir,
            out,
            fps,
            from,
            to,
            width,
            height,
            channels,
            matrix,
        } => {
            let opts = somalab::render_cmd::RenderOptions {
                dir,
                out,
                fps,
                from,
                to,
                width,
                height,
                channels,
                matrix,
            };
            let r = somalab::render_cmd::render(&opts, |m| eprintln!("{m}"))?;
            println!(
                "wrote {} ({} frames, {}×{}; {})",
                r.path.display(),
                r.frames,
                r.size.0,
                r.size.1,
                r.how
            );
            Ok(())
        }
        Command::Params { section, kind } => {
            let kind = match (section.as_str(), kind) {
                ("run" | "record" | "bridge", None) => String::new(),
                ("run" | "record" | "bridge", Some(k)) => {
                    return Err(Error::BadValue {
                        key: "kind".into(),
                        value: format!("\"{k}\""),
                        expected: format!("nothing: [{section}] has no kinds"),
                    })
                }
                (_, Some(k)) => k,
                (_, None) => {
                    return Err(Error::BadValue {
                        key: "kind".into(),
                        value: "(missing)".into(),
                        expected: format!(
                            "a kind of {section}: `somalab kinds {section}` lists them"
                        ),
                    })
                }
            };
            let reg = somalab_experiments::kinds::params(&section, &kind)?;
            for s in &reg.specs {
                let def = if s.translated {
                    "(compat)".to_string()
                } else {
                    s.default.to_string()
                };
                println!(
                    "{:16} {:>12} {:10} {}  [{}]",
                    s.name,
                    def,
                    s.unit,
                    s.help,
                    s.describe_kind()
                );
            }
            for a in &reg.aliases {
                println!("{:16} alias of `{}`: {}", a.alias, a.canonical, a.note);
            }
            Ok(())
        }
        Command::Kinds { section } => {
            const SECTIONS: [&str; 5] = ["body", "brain", "task", "analysis", "figure"];
            let chosen: Vec<&str> = match section.as_deref() {
                None => SECTIONS.to_vec(),
                Some(s) if SECTIONS.contains(&s) => vec![s],
                Some(other) => {
                    return Err(Error::BadValue {
                        key: "section".into(),
                        value: format!("\"{other}\""),
                        expected: SECTIONS.join(", "),
                    })
                }
            };
            for s in chosen {
                println!("[{s}]");
                let kinds = somalab_experiments::kinds::list(s);
                let w = kinds.iter().map(|k| k.0.len()).max().unwrap_or(0);
                for (name, about) in kinds {
                    println!("  {name:w$}  {about}");
                }
            }
            Ok(())
        }
        Command::Brain {
            command:
                BrainCommand::Run {
                    brain,
                    sensors,
                    out,
                    restore,
                    save,
                },
        } => {
            let n = brain_cmd::run(&brain, &sensors, &out, restore.as_deref(), save.as_deref())?;
            eprintln!("{n} ticks → {}", out.display());
            Ok(())
        }
        Command::Som { command } => {
            let m = match command {
                SomCommand::Train {
                    data,
                    rows,
                    cols,
                    topology,
                    toroidal,
                    neighborhood,
                    sigma,
                    learning_rate,
                    decay,
                    sigma_decay,
                    iterations,
                    init,
                    init_method,
                    order,
                    seed,
                    out,
                    metrics,
                    figures,
                } => somalab::som_cmd::train(&somalab::som_cmd::TrainOptions {
                    data,
                    rows,
                    cols,
                    topology,
                    toroidal,
                    neighborhood,
                    sigma,
                    learning_rate,
                    decay,
                    sigma_decay,
                    iterations,
                    init,
                    init_method,
                    order,
                    seed,
                    out,
                    metrics,
                    figures,
                })?,
                SomCommand::Eval {
                    data,
                    codebook,
                    rows,
                    cols,
                    topology,
                    toroidal,
                } => somalab::som_cmd::eval(&data, &codebook, rows, cols, &topology, toroidal)?,
            };
            println!("{}", serde_json::to_string_pretty(&m).unwrap_or_default());
            Ok(())
        }
        Command::Serve {
            brain,
            listen,
            ros2,
            restore,
            set,
            out,
            quiet,
        } => {
            let sc = load_side(&brain, &set, None, Side::Brain)?;
            let line = std::env::args().collect::<Vec<_>>().join(" ");
            let at = match (listen, ros2) {
                (_, Some(ns)) => bridge_cmd::Carrier::Ros2(ns),
                (Some(a), None) => bridge_cmd::Carrier::Udp(a),
                (None, None) => unreachable!("clap requires --listen or --ros2"),
            };
            let s = bridge_cmd::serve_brain(&sc, &at, restore.as_deref(), out, &line, |a| {
                use std::io::Write;
                println!("somalab serve: listening on {a}");
                let _ = std::io::stdout().flush();
            })?;
            if !quiet {
                print_bridge(&s);
            }
            if let Some(f) = &s.report.failure {
                return Err(Error::Other(format!(
                    "{f} (record kept in {})",
                    s.dir.display()
                )));
            }
            if let Some(e) = &s.report.analysis_error {
                return Err(Error::Other(format!(
                    "the connection's analysis failed: {e} (record kept in {})",
                    s.dir.display()
                )));
            }
            Ok(())
        }
        Command::Robot {
            scenario,
            connect,
            ros2,
            realtime,
            speed,
            set,
            seed,
            out,
            quiet,
        } => {
            let sc = load_side(&scenario, &set, seed, Side::Body)?;
            let line = std::env::args().collect::<Vec<_>>().join(" ");
            let pace = if realtime {
                Pace::RealTime { speed }
            } else {
                Pace::LockStep
            };
            let at = match (connect, ros2) {
                (_, Some(ns)) => bridge_cmd::Carrier::Ros2(ns),
                (Some(a), None) => bridge_cmd::Carrier::Udp(a),
                (None, None) => unreachable!("clap requires --connect or --ros2"),
            };
            let s = bridge_cmd::robot(&sc, &at, pace, out, &line)?;
            if !quiet {
                print_bridge(&s);
            }
            if let Some(f) = &s.report.failure {
                return Err(Error::Other(format!(
                    "{f} (record kept in {})",
                    s.dir.display()
                )));
            }
            Ok(())
        }
        Command::Param { addr, assignment } => {
            println!("{}", bridge_cmd::param(&addr, &assignment)?);
            Ok(())
        }
        Command::Sweep {
            action: Some(action),
            ..
        } => sweep_action(action),
        Command::Sweep {
            action: None,
            scenario,
            grid,
            seeds,
            random,
            range,
            sample_seed,
            set,
            jobs,
            out,
            max_points,
            yes,
            quiet,
            slurm,
            partition,
            time,
            mem,
            array_parallelism,
            dry_run,
            clean_partials,
        } => {
            let Some(target) = scenario else {
                return Err(Error::BadValue {
                    key: "sweep".into(),
                    value: "no scenario".into(),
                    expected: "somalab sweep NAME|FILE --grid KEY=V1,V2 … (or sweep report|status|collect DIR)".into(),
                });
            };
            let out = out.unwrap_or_else(|| {
                let (stamp, _) = somalab::rundir::timestamps();
                let name = std::path::Path::new(&target)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| target.clone());
                PathBuf::from("runs").join(format!("sweep-{name}-{stamp}"))
            });
            let plan = sweep::plan(&sweep::SweepArgs {
                target,
                sets: set,
                grid,
                seeds,
                random,
                range,
                sample_seed,
                max_points,
                yes,
                out,
            })?;
            let slurm_options = sweep::SlurmOptions {
                partition,
                time,
                mem,
                parallelism: array_parallelism,
                dry_run,
            };
            if slurm {
                sweep::slurm::check(&slurm_options)?;
                sweep::slurm::check_paths(&plan.dir)?;
            }
            sweep::write_spec(&plan)?;
            if slurm {
                let (script, job) = sweep::slurm::submit(&plan, &slurm_options)?;
                let tasks = sweep::slurm::chunks(plan.points.len());
                match job {
                    Some(id) => println!(
                        "submitted job {id}: {} runs in {tasks} array tasks ({}); follow it with \
                         `somalab sweep status {d}`, then `somalab sweep collect {d}`",
                        plan.points.len(),
                        script.display(),
                        d = plan.dir.display()
                    ),
                    None => println!(
                        "wrote {} ({} runs in {tasks} array tasks); submit it with sbatch",
                        script.display(),
                        plan.points.len()
                    ),
                }
                return Ok(());
            }
            let jobs =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let o = sweep::run_points(&plan, jobs, quiet, clean_partials)?;
            let rows = sweep::collect(&plan)?;
            if !quiet {
                println!(
                    "sweep: {} runs ({} now, {} already there), {} incomplete → {}",
                    o.total,
                    o.ran,
                    o.skipped,
                    o.incomplete,
                    plan.dir.join("sweep.csv").display()
                );
            }
            for (id, e) in &o.errors {
                eprintln!("run {id} was not written: {e}");
            }
            if o.interrupted {
                return Err(Error::Other(format!(
                    "interrupted: {rows} of {} runs are done and in sweep.csv; the same command \
                     goes on where it stopped",
                    o.total
                )));
            }
            if !o.errors.is_empty() {
                return Err(Error::Other(format!(
                    "{} runs could not be written (above); the same command tries them again",
                    o.errors.len()
                )));
            }
            Ok(())
        }
        Command::Bench { what, reps } => {
            let reps = reps.max(1);
            match what.as_str() {
                "all" => {
                    bench::dep(reps);
                    println!();
                    bench::physics(reps);
                    println!();
                    bench::som(reps);
                }
                "dep" => bench::dep(reps),
                "physics" => bench::physics(reps),
                "som" => bench::som(reps),
                other => {
                    return Err(Error::BadValue {
                        key: "bench".into(),
                        value: format!("\"{other}\""),
                        expected: "all, dep, physics or som".into(),
                    })
                }
            }
            Ok(())
        }
    }
}

fn sweep_action(action: SweepCommand) -> Result<(), Error> {
    match action {
        SweepCommand::Report {
            dir,
            metric,
            x,
            y,
            smallest,
        } => {
            let plan = sweep::load(&dir)?;
            let files = sweep::report(
                &plan,
                &sweep::ReportOptions {
                    metric,
                    x,
                    y,
                    smallest,
                },
            )?;
            for f in files {
                println!("wrote {}", dir.join(f).display());
            }
            Ok(())
        }
        SweepCommand::Status { dir } => {
            let plan = sweep::load(&dir)?;
            let s = sweep::status(&plan)?;
            if let Some(states) = sweep::slurm::queue_states(&dir) {
                let q: Vec<String> = states.iter().map(|(k, n)| format!("{n} {k}")).collect();
                println!(
                    "slurm: {}",
                    if q.is_empty() {
                        "no array task in the queue".to_string()
                    } else {
                        q.join(", ")
                    }
                );
            }
            println!(
                "{}: {} of {} runs finished ({} incomplete), {} in flight, {} to go",
                dir.display(),
                s.finished,
                s.total,
                s.incomplete,
                s.in_flight,
                s.total - s.finished - s.in_flight.min(s.total - s.finished)
            );
            Ok(())
        }
        SweepCommand::Chunk { dir, index, of } => {
            let plan = sweep::load(&dir)?;
            let (ran, incomplete) = sweep::slurm::run_chunk(&plan, index, of)?;
            println!("chunk {index} of {of}: {ran} runs ({incomplete} incomplete)");
            Ok(())
        }
        SweepCommand::Collect { dir } => {
            let plan = sweep::load(&dir)?;
            let rows = sweep::collect(&plan)?;
            println!(
                "{}: {rows} of {} runs → {}",
                dir.display(),
                plan.points.len(),
                dir.join("sweep.csv").display()
            );
            Ok(())
        }
    }
}

fn print_metrics(v: &serde_json::Value, prefix: &str) {
    if let Some(o) = v.as_object() {
        if let Some(val) = o.get("value") {
            let unit = o.get("unit").and_then(|u| u.as_str()).unwrap_or("");
            let why = o
                .get("undefined")
                .and_then(|w| w.as_str())
                .map(|w| format!("  (no value: {w})"))
                .unwrap_or_default();
            match (val.as_f64(), val.as_array()) {
                (Some(x), _) => println!("  {prefix} = {x:.4} {unit}"),
                (None, Some(list)) => println!(
                    "  {prefix} = [{}] {unit}{why}",
                    list.iter()
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                _ if why.is_empty() => println!("  {prefix} = (undefined)"),
                _ => println!("  {prefix} = —{why}"),
            }
            return;
        }
        for (k, child) in o {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            print_metrics(child, &p);
        }
    }
}

/// What a command-line user can type next, for errors whose library message cannot know it.
fn hint(e: &Error) -> Option<String> {
    match e {
        Error::UnknownKey {
            section,
            suggestion: None,
            ..
        } => {
            let section = section.split('.').next().unwrap_or(section);
            ["body", "brain", "task", "analysis", "figure"]
                .contains(&section)
                .then(|| {
                    format!(
                        "`somalab params {section} KIND` lists the keys of a kind, \
                         `somalab kinds {section}` the kinds"
                    )
                })
        }
        _ => None,
    }
}

/// A closed pipe on stdout (`somalab … | head`) ends the program quietly, as it ends any shell
/// tool, instead of panicking in `println!`; every other panic keeps the default report.
fn quiet_on_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or_default();
        if text.starts_with("failed printing to stdout") && text.contains("Broken pipe") {
            // 128 + SIGPIPE, what a shell reports for a tool stopped by a closed pipe.
            std::process::exit(141);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    let cli = Cli::parse();
    somalab_core::limits::set_allow_large(cli.allow_large);
    match main_inner(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            if let Some(hint) = hint(&e) {
                eprintln!("hint: {hint}");
            }
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
