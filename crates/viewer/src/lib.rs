//! `somalab view`: the live lab (issue 13). A scenario runs live in a native window
//! (eframe/egui on wgpu, which runs on Mesa's software Vulkan where there is no GPU): the body
//! in 3D with an orbit camera, the signals scrolling, Ĉ and the eigenvalues of R = Ĉ Mᵀ, a
//! control for every live parameter of brain and body, pause/step/speed/reset, the body
//! grabbed and pulled with the mouse, brain slots; every interaction is an event at a tick,
//! so a saved session replays headless bit for bit.
//!
//! The viewer reads only the library's traits (`Body::scene`, `Body::parts`,
//! `Body::live_params`, `Brain::inspect` …), never a physics engine, and writes no files of
//! its own: a front-end hands it a [`lab::Saver`].

pub mod app;
pub mod camera;
pub mod drag;
pub mod lab;
pub mod view3d;

pub use app::LabApp;
pub use lab::{Lab, Saver};

use somalab_core::Error;

/// Opens the window and runs until it is closed.
pub fn open_window(app: LabApp) -> Result<(), Error> {
    let title = format!("somalab view — {}", app.lab.scenario().name);
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 820.0])
            .with_title(title.clone()),
        ..Default::default()
    };
    eframe::run_native(&title, options, Box::new(|_cc| Ok(Box::new(app))))
        .map_err(|e| Error::Other(format!("the window could not open: {e}")))
}
