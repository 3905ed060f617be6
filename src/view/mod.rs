//! `bodyfit view`: look at depth frames, fits, errors, registrations and models, and review
//! bootstrap registrations.
//!
//! - [`content`]: a path to what can be shown (no GUI code);
//! - [`review`]: accept / reject / skip decisions kept in `review.json`;
//! - [`app`] (feature `viewer`): the egui UI, hosted by eframe (glow) in a window by [`run`],
//!   driven headless by `egui_kittest` in the tests.

pub mod content;
pub mod review;

#[cfg(feature = "viewer")]
pub mod app;

#[cfg(feature = "viewer")]
pub use run_window::{run, RunOptions};

#[cfg(feature = "viewer")]
mod run_window {
    use super::app::{Tab, Viewer};
    use crate::error::{Error, Result};
    use eframe::egui;
    use std::path::PathBuf;
    use std::sync::{Arc, Mutex};
    use std::time::Instant;

    /// How to run the window.
    #[derive(Clone, Debug, Default)]
    pub struct RunOptions {
        /// Window size in points.
        pub size: Option<[f32; 2]>,
        /// Start on this tab.
        pub tab: Option<Tab>,
        /// Save a screenshot of the window to this PNG after the first frames, then close.
        pub screenshot: Option<PathBuf>,
        /// Orbit the camera for this many seconds, print frames per second, then close.
        pub orbit_seconds: Option<f64>,
        /// Keep full resolution while the camera moves (default: half resolution).
        pub full_resolution: bool,
    }

    struct App {
        viewer: Viewer,
        opts: RunOptions,
        frames: u64,
        shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
        shot_requested: bool,
        orbit_start: Option<(Instant, u64, u64, f64)>,
        result: Arc<Mutex<Option<Result<String>>>>,
    }

    impl eframe::App for App {
        fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
            self.frames += 1;
            if self.frames == 1 {
                if let Some(t) = self.opts.tab {
                    self.viewer.tab = t;
                }
                self.viewer.interactive_half_resolution = !self.opts.full_resolution;
            }
            if let Some(secs) = self.opts.orbit_seconds {
                // Warm up 10 frames, then count.
                if self.frames == 10 {
                    let s = self.viewer.stats;
                    self.orbit_start =
                        Some((Instant::now(), self.frames, s.renders, s.render_seconds));
                }
                self.viewer.camera.orbit(0.03, 0.0);
                self.viewer.camera_moving = true;
                self.viewer.invalidate();
                if let Some((t0, f0, r0, rs0)) = self.orbit_start {
                    let el = t0.elapsed().as_secs_f64();
                    if el >= secs {
                        let frames = self.frames - f0;
                        let s = self.viewer.stats;
                        let renders = (s.renders - r0).max(1);
                        let msg = format!(
                            "orbit: {frames} frames in {el:.2} s = {:.1} frames per second; \
                             software render {:.1} ms per frame ({}x{} px rendered)",
                            frames as f64 / el,
                            (s.render_seconds - rs0) / renders as f64 * 1e3,
                            self.viewer.view_size().0,
                            self.viewer.view_size().1,
                        );
                        *self.result.lock().unwrap() = Some(Ok(msg));
                        ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                }
                ui.ctx().request_repaint();
            }
            self.viewer.ui(ui);
            if let Some(path) = self.opts.screenshot.clone() {
                if self.frames == 8 && !self.shot_requested {
                    let slot = self.shot.clone();
                    ui.ctx().request_screenshot(move |img| {
                        *slot.lock().unwrap() = Some(img);
                    });
                    self.shot_requested = true;
                }
                if let Some(img) = self.shot.lock().unwrap().take() {
                    let r =
                        save_color_image(&path, &img).map(|_| format!("wrote {}", path.display()));
                    *self.result.lock().unwrap() = Some(r);
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
                ui.ctx().request_repaint();
            }
        }
    }

    fn save_color_image(path: &std::path::Path, img: &egui::ColorImage) -> Result<()> {
        let [w, h] = img.size;
        let mut rgb = Vec::with_capacity(w * h * 3);
        for c in &img.pixels {
            rgb.extend_from_slice(&[c.r(), c.g(), c.b()]);
        }
        crate::sensor::preview::write_rgb_png(path, w, h, rgb)
    }

    /// Open a window on `viewer` and run until it is closed (or the screenshot / orbit
    /// measurement of `opts` is done). Returns what it measured or wrote, if anything.
    ///
    /// Needs a display: X11 (`DISPLAY`) or Wayland (`WAYLAND_DISPLAY`); without one this is an
    /// error that says how to run under Xvfb.
    pub fn run(viewer: Viewer, opts: RunOptions) -> Result<Option<String>> {
        let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
            .iter()
            .any(|k| std::env::var_os(k).is_some_and(|v| !v.is_empty()));
        if !has_display {
            return Err(Error::invalid(
                "no display: bodyfit view needs an X11 or Wayland session (DISPLAY or \
                 WAYLAND_DISPLAY is unset). On a headless machine run it under Xvfb: \
                 `xvfb-run -a bodyfit view PATH` (Debian: apt install xvfb xauth \
                 libgl1-mesa-dri)",
            ));
        }
        let size = opts.size.unwrap_or([1280.0, 800.0]);
        let title = format!("bodyfit view: {}", viewer.content.title);
        let result: Arc<Mutex<Option<Result<String>>>> = Arc::new(Mutex::new(None));
        let app = App {
            viewer,
            opts,
            frames: 0,
            shot: Arc::new(Mutex::new(None)),
            shot_requested: false,
            orbit_start: None,
            result: result.clone(),
        };
        let native = eframe::NativeOptions {
            viewport: egui::ViewportBuilder::default()
                .with_inner_size(size)
                .with_title(title),
            ..Default::default()
        };
        eframe::run_native("bodyfit view", native, Box::new(|_cc| Ok(Box::new(app)))).map_err(
            |e| {
                Error::invalid(format!(
                    "could not open a window: {e} (under Xvfb, Mesa's software OpenGL is \
                     needed: apt install libgl1-mesa-dri libegl1)"
                ))
            },
        )?;
        let r = result.lock().unwrap().take();
        r.transpose()
    }
}
