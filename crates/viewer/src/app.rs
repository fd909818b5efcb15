//! The window: time controls on top, the brain and body controls on the left (generated from
//! their live parameters), the brain's matrices on the right, live plots at the bottom, the 3D
//! view in the middle. [`LabApp::show`] draws one frame into any `Ui`, so the same code runs in
//! the native window and in the UI tests.

use std::collections::BTreeSet;
use std::time::Duration;

use eframe::egui::{self, Color32, RichText, Sense, Vec2};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
use somalab_core::{Action, Kind, ParamSpec, Target, Value};

use crate::lab::{Lab, Saver};
use crate::view3d::View3d;

/// The fastest speed the slider offers before "as fast as the machine allows", × real time.
pub const MAX_SPEED: f64 = 100.0;

/// How much wall time one frame may spend simulating, so the window stays responsive.
pub const FRAME_BUDGET: Duration = Duration::from_millis(25);

/// The time between frames while the run is going.
pub const FRAME_INTERVAL: Duration = Duration::from_millis(33);

/// How many seconds the live plots show.
pub const PLOT_SECONDS: f64 = 10.0;

/// The viewer: a live run and what the window shows of it.
pub struct LabApp {
    /// The live run.
    pub lab: Lab,
    view: View3d,
    saver: Option<Saver>,
    /// Channels shown in the plots.
    pub plotted: BTreeSet<String>,
    slot_name: String,
    /// The snapshot file that "Save brain" writes and "Load brain" reads.
    pub snapshot_path: String,
    loaded: usize,
    seed: u64,
    speed: f64,
    fastest: bool,
    /// Time between frames when the caller does not say (tests step at a fixed rate).
    pub fixed_frame_dt: Option<f64>,
    /// Wall time one frame may spend simulating.
    pub frame_budget: Duration,
    /// Close the window after this much wall time, printing the real-time factor reached.
    pub quit_after: Option<Duration>,
    opened: Option<(std::time::Instant, f64)>,
    last_frame: Option<std::time::Instant>,
    frames: u64,
}

impl LabApp {
    /// A window on `lab`; `saver` writes recorded runs (none: saving is not offered).
    pub fn new(lab: Lab, saver: Option<Saver>) -> Self {
        let body = lab.experiment().body();
        let plotted = body
            .sensors()
            .iter()
            .take(2)
            .chain(body.motors().iter().take(2))
            .map(|c| c.name.clone())
            .collect();
        let seed = lab.seed();
        Self {
            lab,
            view: View3d::default(),
            saver,
            plotted,
            slot_name: "pattern1".into(),
            snapshot_path: "brain.json".into(),
            loaded: 0,
            seed,
            speed: 1.0,
            fastest: false,
            fixed_frame_dt: None,
            frame_budget: FRAME_BUDGET,
            quit_after: None,
            opened: None,
            last_frame: None,
            frames: 0,
        }
    }

    /// Starts at `speed` × real time, or as fast as possible for an infinite `speed`.
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(0.1, MAX_SPEED);
            self.fastest = false;
        } else {
            self.fastest = true;
        }
    }

    /// Draws one frame and advances the run by the frame's wall time.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let (opened, t0) = *self
            .opened
            .get_or_insert((std::time::Instant::now(), self.lab.time()));
        if let Some(limit) = self.quit_after {
            let wall = opened.elapsed();
            if wall >= limit {
                let sim = self.lab.time() - t0;
                println!(
                    "simulated {sim:.2} s in {:.2} s of wall time with the window open: {:.2}× \
                     real time, {} frames drawn",
                    wall.as_secs_f64(),
                    sim / wall.as_secs_f64(),
                    self.frames
                );
                self.quit_after = None;
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
        // The wall time since the last frame, measured (a slow renderer makes frames long, and
        // egui's predicted frame time would then slow the run down); a stall of more than a
        // quarter second is not made up.
        let now = std::time::Instant::now();
        let measured = self
            .last_frame
            .replace(now)
            .map_or(0.0, |t| now.duration_since(t).as_secs_f64().min(0.25));
        let dt = self.fixed_frame_dt.unwrap_or(measured);
        self.frames += 1;
        self.lab.speed = if self.fastest {
            f64::INFINITY
        } else {
            self.speed
        };
        self.lab.advance(dt, self.frame_budget);
        egui::Panel::top("time").show(ui, |ui| self.time_bar(ui));
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(290.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::Panel::right("brain")
            .resizable(true)
            .default_size(280.0)
            .show(ui, |ui| self.matrices(ui));
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size(210.0)
            .show(ui, |ui| self.plots(ui));
        egui::CentralPanel::default().show(ui, |ui| self.view.show(ui, &mut self.lab));
        if !self.lab.paused {
            // About 30 frames a second: smooth enough to watch, and the rest of the machine
            // is left to the simulation. A caller that steps the frames itself gets them now.
            if self.fixed_frame_dt.is_some() {
                ui.ctx().request_repaint();
            } else {
                ui.ctx().request_repaint_after(FRAME_INTERVAL);
            }
        }
    }

    fn time_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let label = if self.lab.paused { "Run" } else { "Pause" };
            if ui.button(label).clicked() {
                self.lab.paused = !self.lab.paused;
            }
            if ui
                .add_enabled(self.lab.paused, egui::Button::new("Step"))
                .on_hover_text("one control tick")
                .clicked()
            {
                self.lab.step_once();
            }
            ui.separator();
            ui.add_enabled(
                !self.fastest,
                egui::Slider::new(&mut self.speed, 0.1..=MAX_SPEED)
                    .logarithmic(true)
                    .text("speed")
                    .suffix("×"),
            )
            .on_hover_text("simulated seconds per second of wall time");
            ui.checkbox(&mut self.fastest, "as fast as possible");
            ui.label(format!("{:.1}× real time", self.lab.achieved_speed()))
                .on_hover_text("the speed reached over the last frames");
            ui.separator();
            ui.label(format!("t = {:.2} s", self.lab.time()));
            ui.separator();
            ui.add(egui::DragValue::new(&mut self.seed).prefix("seed "));
            if ui
                .button("Reset")
                .on_hover_text("start again from t = 0 with this seed; interactions are forgotten")
                .clicked()
            {
                if let Err(e) = self.lab.reset(Some(self.seed)) {
                    self.lab.say(format!("reset refused: {e}"));
                }
            }
            if ui.button("New seed").clicked() {
                self.seed += 1;
                if let Err(e) = self.lab.reset(Some(self.seed)) {
                    self.lab.say(format!("reset refused: {e}"));
                }
            }
            ui.separator();
            let can_save = self.saver.is_some();
            if ui
                .add_enabled(can_save, egui::Button::new("Save run"))
                .on_hover_text(
                    "write the run so far as a run directory; its scenario.toml replays it with \
                     `somalab run`",
                )
                .clicked()
            {
                self.save_run();
            }
        });
        if let Some(m) = self.lab.message() {
            ui.label(RichText::new(m).color(Color32::from_rgb(240, 200, 120)));
        }
    }

    /// Where the handle of part `name` is on screen, as the last frame drew it.
    pub fn screen_of_part(&self, name: &str) -> Option<egui::Pos2> {
        self.view.handle(name)
    }

    /// Writes the run so far through the saver and says where.
    pub fn save_run(&mut self) {
        let Some(saver) = self.saver.as_mut() else {
            return;
        };
        let said = match self.lab.outcome() {
            Ok((sc, outcome)) => match saver(&sc, &outcome) {
                Ok(dir) => format!("saved {}", dir.display()),
                Err(e) => format!("not saved: {e}"),
            },
            Err(e) => format!("not saved: {e}"),
        };
        self.lab.say(said);
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Brain");
        let learning = self.lab.learning();
        let label = if learning {
            "Freeze learning"
        } else {
            "Unfreeze learning"
        };
        if ui.button(label).clicked() {
            self.lab.act(if learning {
                Action::Freeze
            } else {
                Action::Unfreeze
            });
        }
        let (brain, body) = self.lab.live_params();
        for spec in &brain {
            self.param(ui, Target::Brain, spec);
        }
        ui.separator();
        ui.label("Memory slots");
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.slot_name).desired_width(110.0));
            if ui.button("Store").clicked() && !self.slot_name.trim().is_empty() {
                self.lab.act(Action::Store {
                    name: self.slot_name.trim().to_string(),
                });
            }
        });
        for slot in self.lab.slots() {
            ui.horizontal(|ui| {
                ui.label(&slot);
                if ui.button(format!("Recall {slot}")).clicked() {
                    self.lab.act(Action::Recall { name: slot.clone() });
                }
            });
        }
        ui.add(egui::TextEdit::singleline(&mut self.snapshot_path).desired_width(200.0))
            .on_hover_text("snapshot file");
        ui.horizontal(|ui| {
            if ui
                .button("Save brain")
                .on_hover_text("write the brain's state now as a snapshot file")
                .clicked()
            {
                let text = self.lab.brain_snapshot().to_json();
                let said = match write_new(&self.snapshot_path, text.as_bytes()) {
                    Ok(()) => format!("brain saved to {}", self.snapshot_path),
                    Err(e) => format!("brain not saved: {e}"),
                };
                self.lab.say(said);
            }
            if ui
                .button("Load brain")
                .on_hover_text("restore the brain from that snapshot file, kept as a slot")
                .clicked()
            {
                self.loaded += 1;
                let name = format!("loaded{}", self.loaded);
                if let Err(e) = self.lab.load_snapshot(&self.snapshot_path, &name) {
                    self.lab.say(format!("brain not loaded: {e}"));
                }
            }
        });
        ui.separator();
        ui.heading("Body");
        for spec in &body {
            self.param(ui, Target::Body, spec);
        }
        ui.separator();
        ui.heading("Wiring");
        for spec in &self.lab.run_params() {
            self.param(ui, Target::Run, spec);
        }
        let parts = self.lab.parts();
        if !parts.is_empty() {
            ui.separator();
            ui.label("Push (5 N for 0.2 s)");
            for (part, _) in parts {
                ui.horizontal(|ui| {
                    ui.label(part.as_str());
                    for (label, f) in [
                        ("+x", [5.0, 0.0, 0.0]),
                        ("-x", [-5.0, 0.0, 0.0]),
                        ("+y", [0.0, 5.0, 0.0]),
                        ("-y", [0.0, -5.0, 0.0]),
                        ("+z", [0.0, 0.0, 5.0]),
                        ("-z", [0.0, 0.0, -5.0]),
                    ] {
                        if ui
                            .small_button(label)
                            .on_hover_text(format!("push {part} along {label}"))
                            .clicked()
                        {
                            self.lab.act(Action::Push {
                                part: part.to_string(),
                                force: f,
                                duration: 0.2,
                            });
                        }
                    }
                });
            }
        }
        ui.separator();
        ui.label("Handling");
        ui.add(
            egui::Slider::new(&mut self.lab.drag_stiffness, 10.0..=2000.0)
                .logarithmic(true)
                .text("grab stiffness")
                .suffix(" N/m"),
        )
        .on_hover_text("the spring through which a grabbed part follows the mouse");
        ui.label(
            RichText::new(
                "Drag a ring in the view to pull that part; drag elsewhere to turn the \
                           view, with the right button to pan; scroll to zoom.",
            )
            .small(),
        );
    }

    /// One live parameter as a control; a change is queued for the next tick.
    fn param(&mut self, ui: &mut egui::Ui, target: Target, spec: &ParamSpec) {
        let help = if spec.unit.is_empty() || spec.unit == "1" {
            spec.help.to_string()
        } else {
            format!("{} [{}]", spec.help, spec.unit)
        };
        let changed: Option<Value> = match (&spec.kind, &spec.default) {
            (Kind::Num { min, max }, Value::Num(now)) => {
                let mut v = *now;
                let wide = *min >= 0.0 && *max > 100.0 * min.max(1e-3);
                let mut s = egui::Slider::new(&mut v, *min..=*max).text(spec.name);
                if wide {
                    s = s.logarithmic(true);
                }
                if !(spec.unit.is_empty() || spec.unit == "1") {
                    s = s.suffix(format!(" {}", spec.unit));
                }
                let r = ui.add(s).on_hover_text(help);
                (r.changed() && v != *now).then_some(Value::Num(v))
            }
            (Kind::Int { min, max }, Value::Num(now)) => {
                let mut v = *now as i64;
                let r = ui
                    .add(egui::Slider::new(&mut v, *min..=*max).text(spec.name))
                    .on_hover_text(help);
                (r.changed() && v as f64 != *now).then_some(Value::Num(v as f64))
            }
            (Kind::Bool, Value::Bool(now)) => {
                let mut v = *now;
                let r = ui.checkbox(&mut v, spec.name).on_hover_text(help);
                (r.changed() && v != *now).then_some(Value::Bool(v))
            }
            (Kind::Choice(words), Value::Text(now)) => {
                let mut v = now.clone();
                egui::ComboBox::from_label(spec.name)
                    .selected_text(&v)
                    .show_ui(ui, |ui| {
                        for w in words.iter() {
                            ui.selectable_value(&mut v, w.to_string(), *w);
                        }
                    })
                    .response
                    .on_hover_text(help);
                (v != *now).then_some(Value::Text(v))
            }
            _ => None,
        };
        if let Some(v) = changed {
            self.lab.set_param(target, spec.name, v);
        }
    }

    fn matrices(&mut self, ui: &mut egui::Ui) {
        ui.heading("Ĉ");
        match self.lab.inspect("C_hat") {
            Some((rows, cols, values)) => heat_map(ui, rows, cols, &values),
            None => {
                ui.label("this brain has no Ĉ");
            }
        }
        ui.separator();
        ui.label("eigenvalues of R = Ĉ M^T");
        match self.lab.response_eigenvalues() {
            Some(pts) => {
                let circle: PlotPoints = (0..=96)
                    .map(|i| {
                        let a = i as f64 / 96.0 * std::f64::consts::TAU;
                        [a.cos(), a.sin()]
                    })
                    .collect();
                Plot::new("eigenvalues")
                    .data_aspect(1.0)
                    .height(ui.available_height().max(120.0))
                    .allow_scroll(false)
                    .show(ui, |p| {
                        p.line(Line::new("|λ| = 1", circle).color(Color32::from_gray(120)));
                        p.points(
                            Points::new("λ", pts)
                                .radius(3.0)
                                .color(Color32::from_rgb(240, 120, 60)),
                        );
                    });
            }
            None => {
                ui.label("this brain has no Ĉ and M");
            }
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        let rec = self.lab.recording();
        let columns: Vec<String> = rec.columns.iter().skip(1).cloned().collect();
        ui.horizontal(|ui| {
            ui.menu_button("Channels", |ui| {
                egui::ScrollArea::vertical()
                    .max_height(300.0)
                    .show(ui, |ui| {
                        for c in &columns {
                            let mut on = self.plotted.contains(c);
                            if ui.checkbox(&mut on, c).changed() {
                                if on {
                                    self.plotted.insert(c.clone());
                                } else {
                                    self.plotted.remove(c);
                                }
                            }
                        }
                    });
            });
            ui.label(format!("the last {PLOT_SECONDS} s"));
        });
        let n = rec.rows();
        let dt = self.lab.scenario().dt() * self.lab.scenario().record.decimate.max(1) as f64;
        let from = n.saturating_sub((PLOT_SECONDS / dt).round() as usize);
        let stride = ((n - from) / 1500).max(1);
        let wanted: Vec<(String, usize)> = self
            .plotted
            .iter()
            .filter_map(|c| rec.column_index(c).map(|j| (c.clone(), j)))
            .collect();
        let mut series: Vec<Vec<[f64; 2]>> = vec![Vec::new(); wanted.len()];
        rec.for_rows(from, n, |i, row| {
            if (i - from) % stride == 0 {
                for (k, (_, j)) in wanted.iter().enumerate() {
                    series[k].push([row[0], row[*j]]);
                }
            }
        });
        Plot::new("signals")
            .legend(Legend::default())
            .allow_scroll(false)
            .show(ui, |p| {
                for ((name, _), pts) in wanted.iter().zip(series) {
                    p.line(Line::new(name.clone(), pts));
                }
            });
    }
}

/// A matrix as a grid of cells, blue for negative, red for positive, scaled by its largest
/// magnitude.
fn heat_map(ui: &mut egui::Ui, rows: usize, cols: usize, values: &[f64]) {
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    let width = ui.available_width().min(260.0);
    let cell = (width / cols.max(1) as f32).clamp(2.0, 28.0);
    let (resp, painter) = ui.allocate_painter(
        Vec2::new(cell * cols as f32, cell * rows as f32),
        Sense::hover(),
    );
    for i in 0..rows {
        for j in 0..cols {
            let v = (values[i * cols + j] / scale) as f32;
            let c = if v >= 0.0 {
                Color32::from_rgb(255, (255.0 * (1.0 - v)) as u8, (255.0 * (1.0 - v)) as u8)
            } else {
                Color32::from_rgb((255.0 * (1.0 + v)) as u8, (255.0 * (1.0 + v)) as u8, 255)
            };
            let min = resp.rect.min + Vec2::new(j as f32 * cell, i as f32 * cell);
            painter.rect_filled(
                egui::Rect::from_min_size(min, Vec2::splat(cell - 0.5)),
                0.0,
                c,
            );
        }
    }
    ui.label(format!("{rows} × {cols}, largest |Ĉ_ij| = {scale:.3}"));
}

/// Writes `bytes` to a new file at `path`, whole or not at all (a temporary file linked into
/// place), refusing to replace anything that stands there, a dangling link included.
fn write_new(path: &str, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let target = std::path::Path::new(path);
    if target.symlink_metadata().is_ok() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{path} exists; choose another name"),
        ));
    }
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "snapshot".into());
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let tmp = target.with_file_name(format!(".{name}.partial-{}-{nanos:09}", std::process::id()));
    // create_new: a file of the user's that happens to have the temporary name is left alone.
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)?;
    let written = (|| {
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::hard_link(&tmp, target)
    })();
    drop(f);
    let _ = std::fs::remove_file(&tmp);
    written
}

impl eframe::App for LabApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

#[cfg(test)]
mod tests {
    use super::write_new;

    #[test]
    fn save_brain_writes_a_new_file_and_leaves_whatever_stands_at_the_name() {
        let d = std::env::temp_dir().join(format!("somalab-write-new-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let file = d.join("mine.json");
        std::fs::write(&file, b"the user's").unwrap();
        assert!(write_new(file.to_str().unwrap(), b"brain").is_err());
        assert_eq!(std::fs::read(&file).unwrap(), b"the user's");
        let link = d.join("dangling.json");
        std::os::unix::fs::symlink(d.join("nowhere"), &link).unwrap();
        assert!(write_new(link.to_str().unwrap(), b"brain").is_err());
        assert!(!d.join("nowhere").exists());
        let new = d.join("new.json");
        write_new(new.to_str().unwrap(), b"brain").unwrap();
        assert_eq!(std::fs::read(&new).unwrap(), b"brain");
        let mut names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["dangling.json", "mine.json", "new.json"]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
