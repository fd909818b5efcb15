//! The 3D view: the body's scene ([`somalab_core::Scene`]) drawn through the orbit camera in
//! painter's order, far shapes first, and the mouse: drag a part's handle to pull it, drag
//! elsewhere to orbit, with the right button (or shift) to pan, scroll to zoom.

use eframe::egui::{self, Color32, Pos2, Sense, Shape as EShape, Stroke, Vec2};
use somalab_core::{Role, Scene, Shape};

use crate::camera::OrbitCamera;
use crate::lab::Lab;

/// How close (pixels) the mouse must come to a part's handle to grab it.
pub const GRAB_RADIUS: f32 = 14.0;

/// The state of the 3D view between frames.
#[derive(Debug, Clone)]
pub struct View3d {
    /// The camera; `None` until the first frame frames the body.
    pub camera: Option<OrbitCamera>,
    scene: Scene,
    /// Depth of the grabbed part when it was taken, m.
    grab_depth: f64,
    /// The part handles as the last frame drew them: what the person saw and aimed at.
    handles: Vec<(String, Pos2, f64)>,
}

impl Default for View3d {
    fn default() -> Self {
        Self {
            camera: None,
            scene: Scene::default(),
            grab_depth: 1.0,
            handles: Vec::new(),
        }
    }
}

fn role_colour(role: Role) -> Color32 {
    match role {
        Role::Link => Color32::from_rgb(200, 200, 210),
        Role::Base => Color32::from_rgb(120, 120, 130),
        Role::Object => Color32::from_rgb(230, 170, 60),
        Role::Marker => Color32::from_rgb(90, 200, 120),
    }
}

/// A tension share in [0, 1] as a colour from blue (light load) to red (full load).
pub fn load_colour(load: f64) -> Color32 {
    let l = load.clamp(0.0, 1.0) as f32;
    Color32::from_rgb(
        (60.0 + 195.0 * l) as u8,
        (110.0 * (1.0 - l) + 40.0) as u8,
        (230.0 * (1.0 - l) + 25.0) as u8,
    )
}

impl View3d {
    /// Where the last frame drew the handle of part `name`.
    pub fn handle(&self, name: &str) -> Option<Pos2> {
        self.handles.iter().find(|h| h.0 == name).map(|h| h.1)
    }

    /// Draws the body into the space left in `ui` and handles the mouse.
    pub fn show(&mut self, ui: &mut egui::Ui, lab: &mut Lab) {
        let size = ui.available_size().max(Vec2::splat(50.0));
        let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
        let rect = response.rect;
        painter.rect_filled(rect, 0.0, Color32::from_rgb(24, 26, 32));
        lab.scene(&mut self.scene);
        if self.camera.is_none() {
            if let Some((lo, hi)) = self.scene.bounds() {
                self.camera = Some(OrbitCamera::framing(lo, hi));
            }
        }
        let Some(mut cam) = self.camera else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "this body does not draw itself",
                egui::FontId::proportional(16.0),
                Color32::GRAY,
            );
            return;
        };
        let view = [rect.width() as f64, rect.height() as f64];
        let to_screen = |p: [f64; 3], cam: &OrbitCamera| {
            cam.project(p, view).map(|(s, z)| {
                (
                    Pos2::new(rect.left() + s[0] as f32, rect.top() + s[1] as f32),
                    z,
                )
            })
        };
        let local = |p: Pos2| [(p.x - rect.left()) as f64, (p.y - rect.top()) as f64];

        // The mouse: grab a part near the pointer, or move the camera.
        let parts = lab.parts();
        if response.drag_started_by(egui::PointerButton::Primary) {
            // Aimed where the press began, at the handles as they were drawn.
            let origin = ui.input(|i| i.pointer.press_origin());
            if let Some(pos) = origin.or(response.interact_pointer_pos()) {
                let near = self
                    .handles
                    .iter()
                    .map(|(name, s, z)| (name.clone(), s.distance(pos), *z))
                    .filter(|(_, d, _)| *d <= GRAB_RADIUS)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((name, _, z)) = near {
                    if let Some((_, at)) = parts.iter().find(|(p, _)| *p == name) {
                        self.grab_depth = z;
                        lab.grab(&name, *at);
                    }
                }
            }
        }
        if response.dragged() {
            let delta = response.drag_delta();
            let pan = response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Middle)
                || ui.input(|i| i.modifiers.shift);
            if lab.drag().is_some() {
                if let Some(pos) = response.interact_pointer_pos() {
                    lab.pull_to(cam.unproject(local(pos), self.grab_depth, view));
                }
            } else if pan {
                cam.pan(delta.x as f64, delta.y as f64, view);
            } else {
                cam.orbit(delta.x as f64, delta.y as f64);
            }
        }
        if response.drag_stopped() {
            lab.release();
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                cam.zoom((scroll as f64 * 0.002).exp());
            }
        }
        self.camera = Some(cam);

        // Painter's order: the farthest shape first.
        let f = 0.5 * view[1] / (0.5 * cam.fov).tan();
        let px = |r: f64, z: f64| (f * r / z) as f32;
        let mut drawn: Vec<(f64, EShape)> = Vec::new();
        for s in &self.scene.shapes {
            match s {
                Shape::Rod { a, b, radius, role } => {
                    if let (Some((pa, za)), Some((pb, zb))) =
                        (to_screen(*a, &cam), to_screen(*b, &cam))
                    {
                        let z = 0.5 * (za + zb);
                        let w = (2.0 * px(*radius, z)).max(1.5);
                        drawn.push((
                            z,
                            EShape::line_segment([pa, pb], Stroke::new(w, role_colour(*role))),
                        ));
                    }
                }
                Shape::Cable {
                    points,
                    load,
                    slack,
                } => {
                    let pts: Vec<(Pos2, f64)> =
                        points.iter().filter_map(|p| to_screen(*p, &cam)).collect();
                    if pts.len() >= 2 {
                        let z = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
                        let colour = if *slack {
                            Color32::from_gray(110)
                        } else {
                            load_colour(*load)
                        };
                        let line: Vec<Pos2> = pts.iter().map(|p| p.0).collect();
                        let stroke = Stroke::new(if *slack { 1.0 } else { 2.0 }, colour);
                        if *slack {
                            drawn.extend(
                                EShape::dashed_line(&line, stroke, 4.0, 3.0)
                                    .into_iter()
                                    .map(|s| (z, s)),
                            );
                        } else {
                            drawn.push((z, EShape::line(line, stroke)));
                        }
                    }
                }
                Shape::Ball {
                    center,
                    radius,
                    role,
                } => {
                    if let Some((c, z)) = to_screen(*center, &cam) {
                        drawn.push((
                            z,
                            EShape::circle_filled(c, px(*radius, z).max(2.0), role_colour(*role)),
                        ));
                    }
                }
                Shape::Slab { center, half } => {
                    let corners =
                        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
                            to_screen(
                                [
                                    center[0] + sx * half[0],
                                    center[1] + sy * half[1],
                                    center[2],
                                ],
                                &cam,
                            )
                        });
                    if corners.iter().all(Option::is_some) {
                        let c: Vec<(Pos2, f64)> = corners.into_iter().flatten().collect();
                        // A table lies under everything on it.
                        let z = c.iter().map(|p| p.1).fold(0.0, f64::max);
                        drawn.push((
                            z,
                            EShape::convex_polygon(
                                c.iter().map(|p| p.0).collect(),
                                Color32::from_rgb(70, 60, 50),
                                Stroke::new(1.0, Color32::from_rgb(110, 95, 80)),
                            ),
                        ));
                    }
                }
                Shape::String { a, b } => {
                    if let (Some((pa, za)), Some((pb, zb))) =
                        (to_screen(*a, &cam), to_screen(*b, &cam))
                    {
                        drawn.push((
                            0.5 * (za + zb),
                            EShape::line_segment(
                                [pa, pb],
                                Stroke::new(1.0, Color32::from_gray(220)),
                            ),
                        ));
                    }
                }
            }
        }
        drawn.sort_by(|a, b| b.0.total_cmp(&a.0));
        painter.extend(drawn.into_iter().map(|(_, s)| s));

        // Handles of the parts a person can grab, and the spring of a drag.
        let hover = response.hover_pos();
        self.handles.clear();
        for (name, at) in &parts {
            if let Some((s, z)) = to_screen(*at, &cam) {
                self.handles.push((name.clone(), s, z));
                let near = hover.is_some_and(|h| h.distance(s) <= GRAB_RADIUS);
                let held = lab.drag().is_some_and(|(p, _)| p == *name);
                let colour = if held || near {
                    Color32::from_rgb(255, 230, 90)
                } else {
                    Color32::from_rgba_unmultiplied(255, 255, 255, 90)
                };
                painter.circle_stroke(s, 6.0, Stroke::new(1.5, colour));
                if near && !held {
                    painter.text(
                        s + Vec2::new(9.0, -9.0),
                        egui::Align2::LEFT_BOTTOM,
                        name,
                        egui::FontId::proportional(13.0),
                        colour,
                    );
                }
            }
        }
        if let Some((part, target)) = lab.drag() {
            let at = parts.iter().find(|(p, _)| *p == part).map(|(_, a)| *a);
            if let (Some(a), Some((h, _))) =
                (at.and_then(|a| to_screen(a, &cam)), to_screen(target, &cam))
            {
                painter.line_segment([a.0, h], Stroke::new(1.5, Color32::from_rgb(255, 230, 90)));
                painter.circle_filled(h, 4.0, Color32::from_rgb(255, 230, 90));
            }
        }
        painter.text(
            rect.left_top() + Vec2::new(8.0, 8.0),
            egui::Align2::LEFT_TOP,
            format!("t = {:.2} s", lab.time()),
            egui::FontId::monospace(14.0),
            Color32::from_gray(230),
        );
    }
}
