//! Render options in the fuzz harness (issue 31, README.md "Reliability"): any `--fps`,
//! `--width`, `--height`, `--from`, `--to`, `--channels` and `--matrix` on a recorded run ends
//! in a clean refusal that leaves no file behind, or a video of the frames it says it has.

use std::path::PathBuf;

use proptest::prelude::*;
use somalab::render_cmd::{render, RenderOptions};
use somalab::run::{run, RunOptions};
use somalab_experiments::scenario::Scenario;

/// Cases that gave a video: the property means little if hardly any do.
static RENDERED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn recorded() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("somalab-render-fuzz-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let (text, file) = somalab_experiments::catalog::load("dep-oscillators").unwrap();
        let sc = Scenario::parse(&text, &file, &["run.duration=1".into()]).unwrap();
        let opts = RunOptions {
            out: Some(d.join("run")),
            progress: false,
            quiet: true,
        };
        run(&sc, &opts, "render fuzz").unwrap();
        d
    })
    .clone()
}

fn time() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        4 => Just(None),
        4 => (0.0f64..1.2).prop_map(Some),
        1 => prop_oneof![
            Just(Some(f64::NAN)),
            Just(Some(f64::INFINITY)),
            Just(Some(-1.0)),
            Just(Some(0.0)),
            Just(Some(1e12)),
        ],
    ]
}

/// A frame side: mostly small enough to render fast, else at or past an end of 64 … 4096.
fn side() -> impl Strategy<Value = u32> {
    prop_oneof![
        4 => 64u32..=96,
        1 => prop_oneof![Just(0u32), Just(63), Just(4097), Just(u32::MAX)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    // Called by the test below, which then counts the videos.
    fn render_options_are_refused_cleanly_or_give_the_frames_they_promise(
        fps in prop_oneof![
            4 => 0.5f64..30.0,
            1 => prop_oneof![Just(0.0), Just(-1.0), Just(f64::NAN), Just(f64::INFINITY),
                Just(1e-9), Just(240.0), Just(240.0001), Just(1e300)],
        ],
        width in side(),
        height in side(),
        from in time(),
        to in time(),
        channels in proptest::collection::vec(prop_oneof![
            4 => Just("y0".to_string()), 4 => Just("x1".to_string()), 1 => Just("nope".to_string()),
            1 => Just(String::new()), 1 => Just("t".to_string())], 0..4),
        matrix in any::<bool>(),
        case in any::<u32>(),
    ) {
        let d = recorded();
        let out = d.join(format!("v{case}.gif"));
        let opts = RenderOptions {
            dir: d.join("run"),
            out: Some(out.clone()),
            fps, from, to, width, height, channels: channels.clone(), matrix,
        };
        let result = render(&opts, |_| {});
        // Read what was written, then remove it, before any assertion can end the case.
        let video = result.as_ref().ok().map(|r| {
            let frames = std::fs::File::open(&r.path).ok().and_then(|f| {
                use image::AnimationDecoder;
                let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f)).ok()?;
                let frames = dec.into_frames().collect_frames().ok()?;
                let size = frames.first().map(|f| f.buffer().dimensions());
                Some((frames.len(), size))
            });
            let _ = std::fs::remove_file(&r.path);
            frames
        });
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != "run").collect();
        for n in &left {
            let _ = std::fs::remove_file(d.join(n));
        }
        match (&result, video) {
            (Ok(r), Some(decoded)) => {
                RENDERED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                prop_assert!(r.frames >= 1 && r.frames as f64 <= somalab_core::limits::RENDER_FRAMES);
                prop_assert_eq!(r.size, (width, height));
                prop_assert_eq!(decoded, Some((r.frames, Some((width, height)))), "for {:?}", opts);
            }
            (Ok(_), None) => unreachable!(),
            (Err(e), _) => {
                prop_assert!(e.is_input_error(), "{e:?} for {opts:?}");
            }
        }
        prop_assert!(left.is_empty(), "left behind: {left:?}");
    }
}

#[test]
fn the_render_fuzz_renders_as_well_as_refuses() {
    render_options_are_refused_cleanly_or_give_the_frames_they_promise();
    let n = RENDERED.load(std::sync::atomic::Ordering::Relaxed);
    assert!(n >= 5, "only {n} of 64 cases gave a video");
}
