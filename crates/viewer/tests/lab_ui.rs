//! The live lab driven through its own input path, rendered by wgpu on whatever adapter the
//! machine has (Mesa's lavapipe in CI): panels drawn and compared with stored snapshots, a
//! scripted drag and a κ change recorded, saved as a run directory and replayed headless by the
//! same library call `somalab run` makes, record for record, byte for byte.

use std::path::{Path, PathBuf};
use std::time::Duration;

use eframe::egui::accesskit::Role;
use eframe::egui::vec2;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use somalab::run::{save_live, RunOptions};
use somalab_core::{Action, Target};
use somalab_experiments::Scenario;
use somalab_viewer::{Lab, LabApp, Saver};

/// Frames per simulated second: the tests step the window at a fixed 30 Hz.
const FRAME_DT: f64 = 1.0 / 30.0;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("somalab-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn app(sets: &[&str], saver: Option<Saver>) -> LabApp {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lab = Lab::open("dep-pendulum", &sets).expect("dep-pendulum opens");
    let mut app = LabApp::new(lab, saver);
    app.fixed_frame_dt = Some(FRAME_DT);
    // Never behind the clock, so the frames are the same on a slow machine.
    app.frame_budget = Duration::from_secs(60);
    app
}

/// Whether wgpu finds an adapter and renders; says loudly when it does not, and fails where
/// `SOMALAB_REQUIRE_WGPU` is set (CI, which installs lavapipe).
fn can_render() -> bool {
    let ok = probe_render();
    assert!(
        ok || std::env::var_os("SOMALAB_REQUIRE_WGPU").is_none(),
        "SOMALAB_REQUIRE_WGPU is set but wgpu cannot render here"
    );
    ok
}

fn probe_render() -> bool {
    let probe = std::panic::catch_unwind(|| {
        let mut h = Harness::builder()
            .with_size([64.0, 64.0])
            .wgpu()
            .build_ui(|ui| {
                ui.label("probe");
            });
        h.run_steps(1);
        h.render().map(|_| ())
    });
    match probe {
        Ok(Ok(())) => true,
        Ok(Err(e)) => {
            eprintln!(
                "SKIPPED: wgpu could not render ({e}); install Mesa's lavapipe: \
                 apt-get install mesa-vulkan-drivers"
            );
            false
        }
        Err(_) => {
            eprintln!(
                "SKIPPED: no wgpu adapter on this machine; install Mesa's lavapipe: \
                 apt-get install mesa-vulkan-drivers"
            );
            false
        }
    }
}

/// A harness on the wgpu renderer, or `None` (with the reason printed) where none renders.
fn harness(app: LabApp) -> Option<Harness<'static, LabApp>> {
    if !can_render() {
        return None;
    }
    let mut h = Harness::builder()
        .with_size([1200.0, 800.0])
        .wgpu()
        .build_ui_state(|ui, a: &mut LabApp| a.show(ui), app);
    h.run_steps(1);
    Some(h)
}

fn saver(parent: &Path) -> Saver {
    let parent = parent.to_path_buf();
    Box::new(move |sc, outcome| save_live(sc, outcome, &parent, "somalab view (test)", 0.0))
}

fn only_dir(parent: &Path) -> PathBuf {
    let dirs: Vec<PathBuf> = std::fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    dirs[0].clone()
}

#[test]
fn the_window_runs_live_and_draws_every_panel() {
    let Some(mut h) = harness(app(&[], None)) else {
        return;
    };
    // 60 frames at 30 Hz and 1×: 2 s simulated (200 ticks at 100 Hz, give or take the tick
    // the frames' fractions carry), as the clock says.
    let t0 = h.state().lab.time();
    h.run_steps(60);
    let t = h.state().lab.time() - t0;
    assert!(
        (t - 2.0).abs() <= 0.01 + 1e-9,
        "{t} s simulated in 2 s at 1x"
    );
    // At 4×, 30 frames are 4 s.
    h.get_by_role_and_label(Role::Slider, "speed")
        .set_value_accesskit(4.0);
    h.run_steps(1);
    let t0 = h.state().lab.time();
    h.run_steps(30);
    let t = h.state().lab.time() - t0;
    assert!(
        (t - 4.0).abs() <= 0.01 + 1e-9,
        "{t} s simulated in 1 s at 4x"
    );
    // Every panel is there.
    for label in [
        "Pause",
        "Step",
        "Reset",
        "Freeze learning",
        "Store",
        "Channels",
    ] {
        h.get_by_label(label);
    }
    h.get_by_role_and_label(Role::Slider, "kappa");
    h.get_by_role_and_label(Role::Slider, "hand_stiffness");
    // Pause stops time, Step moves one tick.
    h.get_by_label("Pause").click();
    h.run_steps(3);
    let paused_at = h.state().lab.time();
    h.run_steps(5);
    assert_eq!(
        h.state().lab.time(),
        paused_at,
        "time stands still while paused"
    );
    h.get_by_label("Step").click();
    h.run_steps(2);
    assert!((h.state().lab.time() - paused_at - 0.01).abs() < 1e-12);
    // Lavapipe draws the same pixels run after run; a small allowance covers its versions.
    h.snapshot_options(
        "dep_pendulum_live",
        &SnapshotOptions::new().threshold(1.0).max_failed_pixels(600),
    );
    // Reset with a new seed starts from zero.
    h.get_by_label("New seed").click();
    h.run_steps(1);
    assert_eq!(h.state().lab.seed(), 2);
    assert!(h.state().lab.time() < 0.1);
}

#[test]
fn a_drag_and_a_kappa_change_replay_headless_bit_for_bit() {
    let runs = tmp("drag");
    let Some(mut h) = harness(app(&["run.duration=150"], Some(saver(&runs)))) else {
        return;
    };
    h.run_steps(30);
    // A slot and a snapshot file of the brain as it is now.
    let brain_file = runs.join("brain.json");
    h.state_mut().snapshot_path = brain_file.display().to_string();
    h.get_by_label("Store").click();
    // The slot's row appears once the next tick has stored it.
    h.run_steps(2);
    assert_eq!(h.state().lab.slots(), ["pattern1"]);
    h.get_by_label("Save brain").click();
    h.run_steps(1);
    assert!(brain_file.exists(), "{:?}", h.state().lab.message());
    // Grab the bob's handle and pull it sideways and up over half a second.
    let bob = h
        .state()
        .screen_of_part("bob")
        .expect("the bob is on screen");
    h.drag_at(bob);
    h.run_steps(1);
    for k in 1..=15 {
        h.hover_at(bob + vec2(6.0 * k as f32, -4.0 * k as f32));
        h.run_steps(1);
    }
    h.drop_at(bob + vec2(90.0, -60.0));
    h.run_steps(10);
    // κ through its slider, as a person's edit arrives.
    h.get_by_role_and_label(Role::Slider, "kappa")
        .set_value_accesskit(0.25);
    h.run_steps(20);
    // Back to the stored pattern, then to the saved file, then a push by button.
    h.get_by_label("Recall pattern1").click();
    h.run_steps(10);
    h.get_by_label("Load brain").click();
    h.run_steps(10);
    h.get_by_label("Freeze learning").click();
    h.run_steps(5);
    h.get_by_label("Unfreeze learning").click();
    h.run_steps(5);
    let lab = &h.state().lab;
    let fired: Vec<&str> = lab
        .interactions()
        .iter()
        .map(|e| match &e.action {
            Action::Store { .. } => "store",
            Action::Recall { .. } => "recall",
            Action::Load { .. } => "load",
            Action::Freeze => "freeze",
            Action::Unfreeze => "unfreeze",
            _ => "",
        })
        .filter(|w| !w.is_empty())
        .collect();
    assert_eq!(
        fired,
        ["store", "recall", "load", "freeze", "unfreeze"],
        "{:?}",
        lab.message()
    );
    let pushes = lab
        .interactions()
        .iter()
        .filter(|e| matches!(&e.action, Action::Push { part, force, .. } if part == "bob" && force.iter().any(|f| *f != 0.0)))
        .count();
    assert!(pushes >= 10, "the drag pushed the bob at {pushes} ticks");
    assert!(lab.interactions().iter().any(|e| matches!(&e.action,
        Action::Set { target: Target::Brain, key, value } if key == "kappa" && value.to_string() == "0.25")));
    let kappa_now = lab
        .live_params()
        .0
        .into_iter()
        .find(|s| s.name == "kappa")
        .unwrap();
    assert_eq!(kappa_now.default.to_string(), "0.25");
    h.get_by_label("Save run").click();
    h.run_steps(1);
    let message = h.state().lab.message().unwrap_or_default().to_string();
    assert!(message.starts_with("saved "), "{message}");
    let live_dir = only_dir(&runs);

    // Replay headless from the saved scenario alone.
    let scenario_file = live_dir.join("scenario.toml");
    let text = std::fs::read_to_string(&scenario_file).unwrap();
    // The saved run replays from its own folder: the loaded brain is its snapshots/loaded1.json.
    std::fs::remove_file(&brain_file).unwrap();
    let sc = Scenario::parse(&text, &scenario_file.display().to_string(), &[]).unwrap();
    let replay_dir = runs.join("replay");
    let summary = somalab::run::run(
        &sc,
        &RunOptions {
            out: Some(replay_dir.clone()),
            progress: false,
            quiet: true,
        },
        "somalab run (test)",
    )
    .unwrap();
    assert!(summary.complete);
    for f in [
        "record.csv",
        "events.csv",
        "matrices/C_hat.csv",
        "snapshots/final.json",
    ] {
        let a = std::fs::read(live_dir.join(f)).unwrap();
        let b = std::fs::read(replay_dir.join(f)).unwrap();
        assert!(a == b, "{f} differs between the live run and its replay");
    }

    // The interactions mattered: without them the same seconds record something else.
    let mut plain = Lab::open("dep-pendulum", &["run.duration=150".to_string()]).unwrap();
    let ticks = h.state().lab.recording().rows();
    for _ in 0..ticks {
        plain.tick();
    }
    let (_, plain_outcome) = plain.outcome().unwrap();
    let (_, live_outcome) = h.state().lab.outcome().unwrap();
    let bob_x = live_outcome.recording.column_index("bob_x").unwrap();
    let last = ticks - 1;
    let moved =
        (live_outcome.recording.row(last)[bob_x] - plain_outcome.recording.row(last)[bob_x]).abs();
    assert!(moved > 1e-3, "the drag moved the bob by only {moved} m");
    let _ = std::fs::remove_dir_all(&runs);
}
