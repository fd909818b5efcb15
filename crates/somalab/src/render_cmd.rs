//! `somalab render RUN_DIR`: a video of a finished closed-loop run, drawn from its recording
//! without a GPU. The body is rebuilt from the run's `scenario.toml` and draws itself from each
//! frame's probe row (`Body::scene`); MP4 goes through the system `ffmpeg` when it is on the
//! PATH, GIF through the `image` crate otherwise or when asked for.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use somalab_analysis::render::{frame, Camera, MatrixPanel, Overlay, TracePanel};
use somalab_core::record::MatrixStream;
use somalab_core::{Error, Recording, Scene};
use somalab_experiments::{kinds, Scenario};

use crate::csvio;

/// What `render` is asked for.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// The run directory.
    pub dir: PathBuf,
    /// Output file (`.mp4` or `.gif`); `RUN_DIR/render.mp4` (or `.gif`) when absent.
    pub out: Option<PathBuf>,
    /// Frames per second.
    pub fps: f64,
    /// First shown time, s (the recording's start when absent).
    pub from: Option<f64>,
    /// Last shown time, s (the recording's end when absent).
    pub to: Option<f64>,
    /// Frame width, px (the side panels take 40 % of it).
    pub width: u32,
    /// Frame height, px.
    pub height: u32,
    /// Channels plotted beside the body (up to two).
    pub channels: Vec<String>,
    /// Show the brain's recorded matrix (`C_hat`) beside the body.
    pub matrix: bool,
}

/// What was written, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The video file.
    pub path: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// `(width, height)`.
    pub size: (u32, u32),
    /// Which encoder, and why.
    pub how: String,
}

fn bad(key: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> Error {
    Error::BadValue {
        key: key.into(),
        value: value.to_string(),
        expected: expected.into(),
    }
}

fn read(dir: &Path, rel: &str) -> Result<String, Error> {
    std::fs::read_to_string(dir.join(rel)).map_err(|e| Error::BadFile {
        file: dir.join(rel).display().to_string(),
        reason: format!(
            "cannot read it ({e}); is {} a run directory of `somalab run`?",
            dir.display()
        ),
    })
}

/// The `ffmpeg` on the PATH, if any.
fn ffmpeg() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("ffmpeg"))
        .find(|p| p.is_file())
}

/// Row index of the last recorded time ≤ `t` (the first row before it).
fn row_at(times: &[f64], t: f64) -> usize {
    times.partition_point(|&x| x <= t).saturating_sub(1)
}

fn snapshot_at(m: &MatrixStream, t: f64) -> Option<std::borrow::Cow<'_, [f64]>> {
    if m.is_empty() {
        return None;
    }
    Some(m.at(row_at(&m.times, t)))
}

/// Renders the run in `opts.dir`.
pub fn render(opts: &RenderOptions, mut say: impl FnMut(&str)) -> Result<Rendered, Error> {
    let dir = &opts.dir;
    let sc = Scenario::parse(&read(dir, "scenario.toml")?, "scenario.toml", &[])?;
    if sc.task.is_some() {
        return Err(Error::Unsupported {
            what: format!("rendering the [task] run {}", dir.display()),
            reason: "a task keeps no closed-loop recording; render runs of closed-loop scenarios (dep-*, readout-*, …)".into(),
        });
    }
    if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 240.0) {
        return Err(bad("--fps", opts.fps, "frames per second in (0, 240]"));
    }
    if opts.width < 64 || opts.height < 64 || opts.width > 4096 || opts.height > 4096 {
        return Err(bad(
            "--width × --height",
            format!("{} × {}", opts.width, opts.height),
            "64 … 4096 pixels each",
        ));
    }
    if opts.channels.len() > 2 {
        return Err(bad(
            "--channels",
            opts.channels.join(","),
            "at most two channels",
        ));
    }
    let record = dir.join("record.csv");
    let input = std::fs::File::open(&record).map_err(|e| Error::BadFile {
        file: record.display().to_string(),
        reason: format!(
            "cannot read it ({e}); is {} a run directory of `somalab run`?",
            dir.display()
        ),
    })?;
    let rec: Recording = csvio::read_record_from(
        std::io::BufReader::with_capacity(1 << 16, input),
        "record.csv",
        sc.record.memory_bytes,
    )?;
    if rec.rows() == 0 {
        return Err(Error::BadFile {
            file: dir.join("record.csv").display().to_string(),
            reason: "the record has no rows".into(),
        });
    }
    let body = kinds::body(&sc.body_kind)?.build(&sc.body, sc.seed())?;
    let probes: Vec<String> = body.probes().iter().map(|c| c.name.clone()).collect();
    let cols: Vec<usize> = probes
        .iter()
        .map(|p| {
            rec.column_index(p).ok_or_else(|| Error::BadFile {
                file: dir.join("record.csv").display().to_string(),
                reason: format!(
                    "it has no column `{p}`, a probe the {} body draws itself from; rerun the \
                     scenario with its probes recorded",
                    sc.body_kind
                ),
            })
        })
        .collect::<Result<_, _>>()?;
    let times = rec.column("t").unwrap_or_default();
    // The recording spans [first, end): its last row stands for one recording interval.
    let first = times[0];
    let step = if times.len() > 1 {
        times[1] - times[0]
    } else {
        sc.dt()
    };
    let end = times[times.len() - 1] + step;
    let from = opts.from.unwrap_or(first);
    let to = opts.to.unwrap_or(end);
    if !(from.is_finite() && from >= first && from < end) {
        return Err(bad(
            "--from",
            from,
            format!("a time in [{first}, {end}) s, inside the recording"),
        ));
    }
    if !(to.is_finite() && to > from && to <= end + 1e-9) {
        return Err(bad(
            "--to",
            to,
            format!("a time in ({from}, {end}] s, after --from"),
        ));
    }
    let frames = ((to - from) * opts.fps).round().max(1.0);
    use somalab_core::limits::{check, Measure, RENDER_FRAMES, RENDER_PIXELS};
    check(
        "the video",
        "--from, --to and --fps (or the recording's last time)",
        Measure::Count,
        frames,
        RENDER_FRAMES,
    )?;
    check(
        "the video's pixels over all frames",
        "--width, --height, --fps, --from and --to",
        Measure::Count,
        frames * opts.width as f64 * opts.height as f64,
        RENDER_PIXELS,
    )?;
    let n_frames = frames as usize;
    let frame_times: Vec<f64> = (0..n_frames).map(|k| from + k as f64 / opts.fps).collect();
    let probe_row = |t: f64, out: &mut Vec<f64>| {
        let r = rec.row(row_at(&times, t));
        out.clear();
        out.extend(cols.iter().map(|&j| r[j]));
    };
    // One camera for the whole video, framing every frame's scene.
    let mut scene = Scene::default();
    let mut row = Vec::new();
    let mut bounds: Option<([f64; 3], [f64; 3])> = None;
    for &t in frame_times.iter().step_by((n_frames / 200).max(1)) {
        probe_row(t, &mut row);
        body.scene(&row, &mut scene);
        if let Some((lo, hi)) = scene.bounds() {
            bounds = Some(match bounds {
                None => (lo, hi),
                Some((a, b)) => (
                    [0, 1, 2].map(|k| a[k].min(lo[k])),
                    [0, 1, 2].map(|k| b[k].max(hi[k])),
                ),
            });
        }
    }
    let bounds = bounds.ok_or_else(|| Error::Unsupported {
        what: format!("rendering a {} body", sc.body_kind),
        reason: "this body kind does not draw itself yet (Body::scene); the muscle arm, soft arm, developmental arm and oscillators do".into(),
    })?;
    let cam = Camera::framing(bounds);
    let traces: Vec<(String, Vec<(f64, f64)>)> = opts
        .channels
        .iter()
        .map(|c| {
            let v = rec.column(c).ok_or_else(|| {
                bad(
                    "--channels",
                    c,
                    format!("a recorded column: {}", rec.columns.join(", ")),
                )
            })?;
            let pts = times
                .iter()
                .zip(v)
                .filter(|(t, _)| **t >= from && **t <= to)
                .map(|(t, v)| (*t, v))
                .collect();
            Ok((c.clone(), pts))
        })
        .collect::<Result<_, Error>>()?;
    let matrix = if opts.matrix {
        let name = sc
            .record
            .matrices
            .first()
            .cloned()
            .unwrap_or_else(|| "C_hat".into());
        let rel = format!("matrices/{name}.csv");
        let m = csvio::read_matrix(&name, &read(dir, &rel)?, &rel)?;
        let scale = m
            .data
            .chunks()
            .fold(0.0f64, |a, c| c.iter().fold(a, |a, v| a.max(v.abs())));
        Some((m, scale))
    } else {
        None
    };
    let (out, mp4, how) = destination(opts)?;
    // yuv420p wants even sizes; a GIF takes the size asked for.
    let (w, h) = if mp4 {
        (opts.width & !1, opts.height & !1)
    } else {
        (opts.width, opts.height)
    };
    let draw = |t: f64, row: &mut Vec<f64>, scene: &mut Scene| -> Result<Vec<u8>, Error> {
        probe_row(t, row);
        body.scene(row, scene);
        let overlay = Overlay {
            caption: format!("{}   t = {t:.2} s", sc.name),
            trace: (!traces.is_empty()).then(|| TracePanel {
                series: traces.clone(),
                window: (from, to),
                now: t,
            }),
            matrix: matrix.as_ref().and_then(|(m, scale)| {
                Some(MatrixPanel {
                    title: format!("{} at t = {:.1} s", m.name, m.times[row_at(&m.times, t)]),
                    rows: m.rows,
                    cols: m.cols,
                    data: snapshot_at(m, t)?.to_vec(),
                    scale: *scale,
                })
            }),
        };
        Ok(frame(scene, &cam, &overlay, w, h)?)
    };
    say(&format!(
        "rendering {n_frames} frames of {w}×{h} at {} fps: {how}",
        opts.fps
    ));
    let tmp = crate::rundir::temp_sibling(&out, if mp4 { "mp4" } else { "gif" });
    let result = if mp4 {
        encode_mp4(&tmp, &frame_times, w, h, opts.fps, |t| {
            draw(t, &mut row, &mut scene)
        })
    } else {
        encode_gif(&tmp, &frame_times, w, h, opts.fps, |t| {
            draw(t, &mut row, &mut scene)
        })
    };
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, &out).map_err(|e| io(&out, e))?;
    Ok(Rendered {
        path: out,
        frames: n_frames,
        size: (w, h),
        how,
    })
}

/// The output path, whether it is MP4, and a sentence on the encoder chosen.
fn destination(opts: &RenderOptions) -> Result<(PathBuf, bool, String), Error> {
    let ff = ffmpeg();
    let (out, want_mp4) = match &opts.out {
        Some(p) => match p.extension().and_then(|e| e.to_str()) {
            Some("mp4") => (p.clone(), true),
            Some("gif") => (p.clone(), false),
            _ => return Err(bad("--out", p.display(), "a file ending in .mp4 or .gif")),
        },
        None => (
            opts.dir.join(if ff.is_some() {
                "render.mp4"
            } else {
                "render.gif"
            }),
            ff.is_some(),
        ),
    };
    let (out, mp4, how) = match (want_mp4, &ff) {
        (true, Some(f)) => (out, true, format!("MP4 (H.264) through {}", f.display())),
        (true, None) => (
            out.with_extension("gif"),
            false,
            "GIF through the image crate, because no `ffmpeg` is on the PATH for MP4 \
             (install ffmpeg for MP4)"
                .to_string(),
        ),
        (false, _) => (out, false, "GIF through the image crate".to_string()),
    };
    crate::rundir::check_out_file("--out", &out)?;
    if std::fs::symlink_metadata(&out).is_ok() {
        return Err(bad(
            "--out",
            out.display(),
            "a file that does not exist yet (render never overwrites one: remove it or name another)",
        ));
    }
    Ok((out, mp4, how))
}

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn encode_gif(
    path: &Path,
    times: &[f64],
    w: u32,
    h: u32,
    fps: f64,
    mut draw: impl FnMut(f64) -> Result<Vec<u8>, Error>,
) -> Result<(), Error> {
    let file = std::fs::File::create(path).map_err(|e| io(path, e))?;
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    enc.set_repeat(Repeat::Infinite).map_err(|e| io(path, e))?;
    let delay = Delay::from_numer_denom_ms(1000, fps.round().max(1.0) as u32);
    for &t in times {
        let rgb = draw(t)?;
        let rgba: Vec<u8> = rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let img = RgbaImage::from_raw(w, h, rgba).ok_or_else(|| io(path, "frame size mismatch"))?;
        enc.encode_frame(Frame::from_parts(img, 0, 0, delay))
            .map_err(|e| io(path, e))?;
    }
    Ok(())
}

fn encode_mp4(
    path: &Path,
    times: &[f64],
    w: u32,
    h: u32,
    fps: f64,
    mut draw: impl FnMut(f64) -> Result<Vec<u8>, Error>,
) -> Result<(), Error> {
    let ff = ffmpeg().ok_or_else(|| io(path, "ffmpeg disappeared from the PATH"))?;
    let mut child = Command::new(&ff)
        .args([
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
        ])
        .args([
            "-s",
            &format!("{w}x{h}"),
            "-r",
            &format!("{fps}"),
            "-i",
            "-",
        ])
        .args([
            "-an",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
        ])
        .arg(path)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| io(&ff, e))?;
    let mut stdin = child.stdin.take().ok_or_else(|| io(&ff, "no stdin"))?;
    let mut write_all = || -> Result<(), Error> {
        for &t in times {
            stdin.write_all(&draw(t)?).map_err(|e| io(&ff, e))?;
        }
        Ok(())
    };
    let written = write_all();
    drop(stdin);
    let out = child.wait_with_output().map_err(|e| io(&ff, e))?;
    written?;
    if !out.status.success() {
        return Err(io(
            &ff,
            format!(
                "ffmpeg failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ),
        ));
    }
    Ok(())
}
