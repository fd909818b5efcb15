//! `somalab render`: a video of a recorded run, as a GIF through the image crate and an MP4
//! through the system ffmpeg, with the requested frame count and size.

mod support;

use std::io::BufReader;
use std::process::Command;

use image::AnimationDecoder;
use support::{run, scenario, somalab, tmp};

fn on_path(tool: &str) -> bool {
    Command::new(tool)
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn a_gif_has_the_requested_frames_and_size_and_shows_the_moving_arm() {
    let d = tmp("gif");
    scenario("dep-pendulum", &d.join("run"), &["run.duration=3"]);
    let gif = d.join("pendulum.gif");
    let (code, out, err) = run(&[
        "render",
        d.join("run").to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--fps",
        "10",
        "--from",
        "1",
        "--to",
        "3",
        "--width",
        "320",
        "--height",
        "240",
        "--channels",
        "y0,bob_x",
        "--matrix",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("20 frames") && out.contains("GIF through the image crate"),
        "{out}"
    );
    let file = std::fs::File::open(&gif).unwrap();
    let frames = image::codecs::gif::GifDecoder::new(BufReader::new(file))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    // 2 s at 10 frames per second.
    assert_eq!(frames.len(), 20);
    assert!(frames.iter().all(|f| f.buffer().dimensions() == (320, 240)));
    // The pendulum swings after the push at 0.5 s: consecutive frames differ.
    assert_ne!(frames[0].buffer().as_raw(), frames[10].buffer().as_raw());
    let leftovers: Vec<_> = std::fs::read_dir(&*d)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn an_mp4_through_ffmpeg_has_the_requested_frames_and_size() {
    if !(on_path("ffmpeg") && on_path("ffprobe")) {
        eprintln!(
            "SKIPPED LOUDLY: ffmpeg and ffprobe are not on the PATH (apt-get install ffmpeg)"
        );
        return;
    }
    let d = tmp("mp4");
    scenario("dep-pendulum", &d.join("run"), &["run.duration=2"]);
    let mp4 = d.join("pendulum.mp4");
    let (code, out, err) = run(&[
        "render",
        d.join("run").to_str().unwrap(),
        "--out",
        mp4.to_str().unwrap(),
        "--fps",
        "25",
        "--width",
        "320",
        "--height",
        "240",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("MP4 (H.264) through"), "{out}");
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
        ])
        .args([
            "stream=nb_read_frames,width,height,codec_name",
            "-of",
            "csv=p=0",
        ])
        .arg(&mp4)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&probe.stdout);
    // The whole 2 s run at 25 fps.
    assert_eq!(text.trim(), "h264,320,240,50", "{text}");
}

#[test]
fn without_ffmpeg_an_mp4_request_becomes_a_gif_and_says_why() {
    let d = tmp("nompeg");
    scenario("dep-pendulum", &d.join("run"), &["run.duration=1"]);
    let out = somalab()
        .env("PATH", "/nonexistent")
        .args(["render", d.join("run").to_str().unwrap(), "--out"])
        .arg(d.join("v.mp4"))
        .args(["--fps", "5", "--width", "160", "--height", "120"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("no `ffmpeg` is on the PATH") && d.join("v.gif").exists(),
        "{stdout}"
    );
}

#[test]
fn bad_requests_are_refused_before_anything_is_written() {
    let d = tmp("bad");
    // The kinematic chains of the map experiments do not draw themselves.
    scenario("llm-reach-arm", &d.join("osc"), &["run.duration=2"]);
    let (code, _, err) = run(&["render", d.join("osc").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("does not draw itself yet"), "{err}");
    scenario("dep-pendulum", &d.join("run"), &["run.duration=1"]);
    let run_dir = d.join("run");
    let r = run_dir.to_str().unwrap();
    for (args, expect) in [
        (vec!["--from", "5"], "--from"),
        (vec!["--fps", "0"], "--fps"),
        (vec!["--out", "x.avi"], ".mp4 or .gif"),
        (vec!["--channels", "nope"], "a recorded column"),
    ] {
        let mut a = vec!["render", r];
        a.extend(args);
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains(expect), "{a:?}: {err}");
    }
    std::fs::write(d.join("mine.gif"), b"keep").unwrap();
    let (code, _, err) = run(&["render", r, "--out", d.join("mine.gif").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("never overwrites"), "{err}");
    assert_eq!(std::fs::read(d.join("mine.gif")).unwrap(), b"keep");
    std::fs::create_dir_all(d.join("task")).unwrap();
    scenario("dev-spindle", &d.join("task"), &[]);
    let (code, _, err) = run(&["render", d.join("task").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("[task]"), "{err}");
}
