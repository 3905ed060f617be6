//! The viewer's state and its egui UI, independent of the window system: `eframe` hosts
//! [`Viewer::ui`] in a window (see [`super::run`]), `egui_kittest` drives it in tests.
//!
//! Tabs: **3D** (layers, orbit camera, error colours with a colour bar and threshold, the model
//! explorer, the review list), **Depth** (frames with the segmentation mask), **Curve** (the
//! cumulative error curve). The 3D view is drawn by the software renderer of
//! [`crate::render::scene`] into a texture, the same code that draws `evaluate`'s heat maps.

use super::content::{open_registration, Content, LayerKind};
use super::review::{Decision, Review};
use crate::geometry::Vec3;
use crate::model::SScape;
use crate::render::plot::{plot_curves, Series};
use crate::render::scene::{OrbitCamera, RenderTarget, View};
use crate::sensor::preview::colormap;
use eframe::egui;

/// The viewer's tabs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    View3d,
    Depth,
    Curve,
}

/// Colours of vertices without a value and below the threshold.
const UNMEASURED: [u8; 3] = [110, 110, 110];
const BELOW_THRESHOLD: [u8; 3] = [215, 215, 215];
const BACKGROUND: [u8; 3] = [30, 32, 36];

/// Sliders of the model explorer: shape components in standard deviations, joint angles in
/// degrees; the stature (mm) of the shape in the standard posture.
pub struct Explorer {
    pub shape_sd: Vec<f64>,
    pub angles_deg: Vec<f64>,
    pub stature_mm: f64,
}

/// The posed mesh (N, mm) and standard-posture stature (mm) of the explorer's sliders.
pub fn explorer_body(model: &SScape, shape_sd: &[f64], angles_deg: &[f64]) -> (Vec<Vec3>, f64) {
    let shape: Vec<f64> = shape_sd
        .iter()
        .zip(&model.eigenvalues)
        .map(|(s, l)| s * l.sqrt())
        .collect();
    let rest = model.posed(&shape, &model.zero_pose());
    let stature = SScape::stature(&rest);
    let mut pose = model.zero_pose();
    for (a, d) in pose.angles.iter_mut().zip(angles_deg) {
        *a = d.to_radians();
    }
    (model.posed(&shape, &pose), stature)
}

/// Frame statistics of the 3D view.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameStats {
    /// Renders of the 3D view and their total time (s).
    pub renders: u64,
    pub render_seconds: f64,
    /// Time of the last render (s).
    pub last_render_seconds: f64,
}

/// The viewer.
pub struct Viewer {
    pub content: Content,
    pub tab: Tab,
    pub camera: OrbitCamera,
    /// Colour scale top (mm) and threshold (mm): errors below it are drawn light grey.
    pub color_max_mm: f64,
    pub threshold_mm: f64,
    pub point_size: usize,
    pub explorer: Option<Explorer>,
    pub review: Option<Review>,
    /// Whether review keys (A/R/S) record decisions (`--review`).
    pub review_mode: bool,
    pub stats: FrameStats,
    /// While the camera moves, render at half resolution (each axis) and go back to full
    /// resolution when it stops.
    pub interactive_half_resolution: bool,
    /// Set by a host that moves the camera itself (the orbit measurement) for this frame.
    pub camera_moving: bool,
    /// The last message (errors of actions, review saves).
    pub status: String,
    target: RenderTarget,
    dirty: bool,
    low_res_shown: bool,
    camera_fitted: bool,
    texture: Option<egui::TextureHandle>,
    depth_textures: Vec<egui::TextureHandle>,
    curve_texture: Option<egui::TextureHandle>,
}

impl Viewer {
    /// A viewer of `content`; with `review_mode`, a bootstrap directory's registrations are
    /// reviewed (decisions in `review.json`, resumed when it exists).
    pub fn new(mut content: Content, review_mode: bool) -> crate::Result<Viewer> {
        let review = match &content.review_dir {
            Some(dir) => {
                let items = std::mem::take(&mut content.review);
                let r = Review::open(dir, items)?;
                if r.current != 0 {
                    content = open_registration(&r.item().dir)?;
                    content.kind = "bootstrap".into();
                }
                Some(r)
            }
            None if review_mode => {
                return Err(crate::Error::invalid(
                    "--review needs a bootstrap directory (with pass-1/)",
                ))
            }
            None => None,
        };
        content.order_for_drawing();
        let explorer = content.model.as_ref().map(|m| {
            let n = m.n_components().min(10);
            let (_, stature) = explorer_body(m, &vec![0.0; n], &[]);
            Explorer {
                shape_sd: vec![0.0; n],
                angles_deg: vec![0.0; m.n_joints().saturating_sub(1)],
                stature_mm: stature,
            }
        });
        // Registrations sit within a few mm of their scans; depth fits within tens.
        let color_max_mm = if matches!(content.kind.as_str(), "register" | "bootstrap") {
            10.0
        } else {
            crate::render::pictures::HEAT_MAX_MM
        };
        let tab = if content.layers.is_empty() && !content.depth.is_empty() {
            Tab::Depth
        } else {
            Tab::View3d
        };
        Ok(Viewer {
            content,
            tab,
            camera: OrbitCamera::fit(View::Front, &[], 10, 10),
            // Registrations sit within a few mm of their scans; depth fits within tens.
            color_max_mm,
            threshold_mm: 0.0,
            point_size: 2,
            explorer,
            review,
            review_mode,
            stats: FrameStats::default(),
            interactive_half_resolution: true,
            camera_moving: false,
            status: String::new(),
            target: RenderTarget::new(1, 1, BACKGROUND),
            dirty: true,
            low_res_shown: false,
            camera_fitted: false,
            texture: None,
            depth_textures: Vec::new(),
            curve_texture: None,
        })
    }

    /// Size in pixels of the last 3D render.
    pub fn view_size(&self) -> (usize, usize) {
        (self.target.canvas.width, self.target.canvas.height)
    }

    /// Mark the 3D view for re-rendering.
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// Points of the visible layers (display frame, mm).
    fn visible_points(&self) -> Vec<Vec3> {
        self.content
            .layers
            .iter()
            .filter(|l| l.visible)
            .flat_map(|l| l.positions.iter().copied())
            .collect()
    }

    /// Point the camera from `view` at the visible layers, filling a `w` x `h` image.
    pub fn reset_camera(&mut self, view: View, w: usize, h: usize) {
        let pts = self.visible_points();
        self.camera = OrbitCamera::fit(view, &pts, w, h);
        self.camera.zoom(0.9);
        self.dirty = true;
    }

    /// The colour of a vertex with error `e`.
    fn error_color(&self, e: Option<f64>) -> [u8; 3] {
        match e {
            None => UNMEASURED,
            Some(e) if e < self.threshold_mm => BELOW_THRESHOLD,
            Some(e) => colormap(e / self.color_max_mm.max(1e-9)),
        }
    }

    /// Render the visible layers into a `w` x `h` image with the current camera.
    pub fn render(&mut self, w: usize, h: usize) -> &RenderTarget {
        self.render_with_point_size(w, h, self.point_size)
    }

    fn render_with_point_size(&mut self, w: usize, h: usize, point_size: usize) -> &RenderTarget {
        let t0 = std::time::Instant::now();
        if self.target.canvas.width != w || self.target.canvas.height != h {
            self.target = RenderTarget::new(w.max(1), h.max(1), BACKGROUND);
        } else {
            self.target.clear(BACKGROUND);
        }
        let mut target = std::mem::replace(&mut self.target, RenderTarget::new(1, 1, BACKGROUND));
        for l in self.content.layers.iter().filter(|l| l.visible) {
            l.draw(&mut target, &self.camera, point_size, |e| {
                self.error_color(e)
            });
        }
        self.target = target;
        let dt = t0.elapsed().as_secs_f64();
        self.stats.renders += 1;
        self.stats.render_seconds += dt;
        self.stats.last_render_seconds = dt;
        &self.target
    }

    /// The explorer's stature (mm), when a model is open.
    pub fn stature_mm(&self) -> Option<f64> {
        self.explorer.as_ref().map(|e| e.stature_mm)
    }

    /// Recompute the model layer from the explorer's sliders.
    fn update_model_layer(&mut self) {
        let (Some(model), Some(ex)) = (&self.content.model, &mut self.explorer) else {
            return;
        };
        let (pos, stature) = explorer_body(model, &ex.shape_sd, &ex.angles_deg);
        ex.stature_mm = stature;
        if let Some(l) = self.content.layers.iter_mut().find(|l| l.name == "model") {
            l.positions = pos;
        }
        self.dirty = true;
    }

    /// Show the review item at the review's current index.
    fn load_review_item(&mut self) {
        let Some(r) = &self.review else { return };
        match open_registration(&r.item().dir) {
            Ok(mut c) => {
                c.order_for_drawing();
                c.kind = "bootstrap".into();
                c.title = self.content.title.clone();
                self.content.layers = c.layers;
                self.content.curves = c.curves;
                self.content.notes = c.notes;
                self.curve_texture = None;
                self.camera_fitted = false;
                self.dirty = true;
            }
            Err(e) => self.status = format!("{}: {e}", r.item().name),
        }
    }

    /// Apply a review decision to the registration on screen (review mode only).
    pub fn decide(&mut self, d: Decision) {
        if !self.review_mode {
            self.status = "open with --review to record decisions".into();
            return;
        }
        let Some(r) = &mut self.review else { return };
        let name = r.item().name.clone();
        match r.decide(d) {
            Ok(()) => {
                self.status = format!("{name}: {} (saved {})", d.as_str(), r.path.display());
                self.load_review_item();
            }
            Err(e) => self.status = format!("could not save: {e}"),
        }
    }

    fn review_keys(&mut self, ui: &egui::Ui) {
        if self.review.is_none() {
            return;
        }
        let (a, r, s, next, prev) = ui.input(|i| {
            (
                i.key_pressed(egui::Key::A),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::S),
                i.key_pressed(egui::Key::ArrowRight) || i.key_pressed(egui::Key::N),
                i.key_pressed(egui::Key::ArrowLeft) || i.key_pressed(egui::Key::P),
            )
        });
        if a {
            self.decide(Decision::Accept);
        } else if r {
            self.decide(Decision::Reject);
        } else if s {
            self.decide(Decision::Skip);
        } else if next || prev {
            let moved =
                self.review
                    .as_mut()
                    .is_some_and(|rv| if next { rv.forward() } else { rv.back() });
            if moved {
                self.load_review_item();
            }
        }
    }

    /// The whole UI, inside `ui` (the window's root).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.review_keys(ui);
        egui::Panel::top("bodyfit_top").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.strong(format!("bodyfit view: {}", self.content.title));
                ui.separator();
                ui.selectable_value(&mut self.tab, Tab::View3d, "3D");
                if !self.content.depth.is_empty() {
                    ui.selectable_value(&mut self.tab, Tab::Depth, "Depth frames");
                }
                if !self.content.curves.is_empty() {
                    ui.selectable_value(&mut self.tab, Tab::Curve, "Error curve");
                }
            });
            for n in &self.content.notes {
                ui.colored_label(egui::Color32::from_rgb(230, 180, 80), n);
            }
            if !self.status.is_empty() {
                ui.label(&self.status);
            }
        });
        if self.review.is_some() {
            egui::Panel::right("bodyfit_review")
                .default_size(230.0)
                .show(ui, |ui| self.review_panel(ui));
        }
        match self.tab {
            Tab::View3d => {
                egui::Panel::left("bodyfit_controls")
                    .default_size(260.0)
                    .show(ui, |ui| {
                        egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
                    });
                egui::CentralPanel::default().show(ui, |ui| self.view3d(ui));
            }
            Tab::Depth => {
                egui::CentralPanel::default().show(ui, |ui| self.depth_tab(ui));
            }
            Tab::Curve => {
                egui::CentralPanel::default().show(ui, |ui| self.curve_tab(ui));
            }
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Layers");
        let mut changed = false;
        let mut group = String::new();
        for l in &mut self.content.layers {
            if l.group != group {
                group = l.group.clone();
                ui.weak(&group);
            }
            let what = match &l.kind {
                LayerKind::Mesh(_) => "mesh",
                LayerKind::Points => "points",
            };
            changed |= ui
                .checkbox(&mut l.visible, &l.name)
                .on_hover_text(format!(
                    "{} {what}, {} vertices",
                    l.group,
                    l.positions.len()
                ))
                .changed();
        }
        if !self.content.measurements.is_empty() {
            ui.separator();
            ui.heading("Measurements (mm)");
            egui::Grid::new("bodyfit_measurements")
                .striped(true)
                .show(ui, |ui| {
                    for (name, v) in &self.content.measurements {
                        let label = name.trim_end_matches("_mm").replace('_', " ");
                        ui.label(label);
                        ui.monospace(format!("{v:.0}"));
                        ui.end_row();
                    }
                });
            ui.weak("ISO 7250-1 (docs/measurements.md); the layer 'measured lines' draws them");
        }
        ui.separator();
        ui.heading("Camera");
        ui.horizontal(|ui| {
            let (w, h) = (self.target.canvas.width, self.target.canvas.height);
            for (label, v) in [
                ("Front", View::Front),
                ("Back", View::Back),
                ("Side", View::Side),
            ] {
                if ui.button(label).clicked() {
                    self.reset_camera(v, w, h);
                }
            }
            if ui.button("Reset").clicked() {
                self.reset_camera(View::Front, w, h);
            }
        });
        ui.weak("drag: orbit; right/middle drag or shift: pan; wheel: zoom");
        let has_errors = self
            .content
            .layers
            .iter()
            .any(|l| l.visible && l.errors.is_some());
        if has_errors {
            ui.separator();
            ui.heading("Error colours");
            changed |= ui
                .add(egui::Slider::new(&mut self.color_max_mm, 5.0..=100.0).text("colour max (mm)"))
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut self.threshold_mm, 0.0..=50.0).text("threshold (mm)"))
                .on_hover_text("vertices with a smaller error are drawn light grey")
                .changed();
        }
        changed |= ui
            .add(egui::Slider::new(&mut self.point_size, 1..=6).text("point size (px)"))
            .changed();
        if changed {
            self.dirty = true;
        }
        if self.explorer.is_some() {
            ui.separator();
            self.explorer_controls(ui);
        }
        ui.separator();
        let s = self.stats;
        if s.renders > 0 {
            ui.weak(format!(
                "render {:.1} ms ({} renders, mean {:.1} ms)",
                s.last_render_seconds * 1e3,
                s.renders,
                s.render_seconds / s.renders as f64 * 1e3
            ));
        }
    }

    fn explorer_controls(&mut self, ui: &mut egui::Ui) {
        let Some(model) = &self.content.model else {
            return;
        };
        let names: Vec<(usize, String)> = model
            .skeleton
            .joints
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != model.skeleton.root)
            .map(|(j, jt)| (j, jt.name.clone()))
            .collect();
        let root = model.skeleton.root;
        let Some(ex) = &mut self.explorer else { return };
        ui.heading("Model explorer");
        ui.label(format!("stature {:.1} mm", ex.stature_mm));
        let mut changed = false;
        for (q, v) in ex.shape_sd.iter_mut().enumerate() {
            changed |= ui
                .add(egui::Slider::new(v, -3.0..=3.0).text(format!("PC {}", q + 1)))
                .on_hover_text("shape component, standard deviations")
                .changed();
        }
        egui::CollapsingHeader::new("Pose (degrees)")
            .default_open(false)
            .show(ui, |ui| {
                for (j, name) in &names {
                    let idx = crate::model::Pose::angle_index(root, *j);
                    if let Some(a) = ex.angles_deg.get_mut(idx) {
                        changed |= ui
                            .add(egui::Slider::new(a, -120.0..=120.0).text(name.as_str()))
                            .changed();
                    }
                }
            });
        if ui.button("Mean shape, rest pose").clicked() {
            ex.shape_sd.iter_mut().for_each(|v| *v = 0.0);
            ex.angles_deg.iter_mut().for_each(|v| *v = 0.0);
            changed = true;
        }
        if changed {
            self.update_model_layer();
        }
    }

    fn review_panel(&mut self, ui: &mut egui::Ui) {
        let Some(r) = &self.review else { return };
        ui.heading("Review");
        ui.label(format!(
            "{} of {} decided{}",
            r.decided(),
            r.items.len(),
            if self.review_mode { "" } else { " (read only)" }
        ));
        if self.review_mode {
            ui.weak("A accept, R reject, S skip; arrows or N/P move");
        } else {
            ui.weak("open with --review to record decisions");
        }
        let it = r.item();
        ui.label(format!(
            "{}: {:.1}% < 10 mm; automatic: {}",
            it.name,
            it.score * 100.0,
            it.auto_decision
        ));
        ui.separator();
        let mut pick = None;
        egui::ScrollArea::vertical().show(ui, |ui| {
            for (i, it) in r.items.iter().enumerate() {
                let d = r.decisions.get(&it.name).map(|s| s.as_str()).unwrap_or("-");
                let text = format!("{}  {:.1}%  {d}", it.name, it.score * 100.0);
                if ui.selectable_label(i == r.current, text).clicked() {
                    pick = Some(i);
                }
            }
        });
        if let Some(i) = pick {
            if let Some(r) = &mut self.review {
                r.current = i;
            }
            self.load_review_item();
        }
    }

    fn view3d(&mut self, ui: &mut egui::Ui) {
        let avail = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(avail, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = (
            ((rect.width() * ppp) as usize).max(16),
            ((rect.height() * ppp) as usize).max(16),
        );
        if !self.camera_fitted {
            self.reset_camera(View::Front, w, h);
            self.camera_fitted = true;
        }
        // Interaction.
        let mut moving = std::mem::take(&mut self.camera_moving);
        let shift = ui.input(|i| i.modifiers.shift);
        if resp.dragged() {
            moving = true;
            let d = resp.drag_delta() * ppp;
            let pan = resp.dragged_by(egui::PointerButton::Secondary)
                || resp.dragged_by(egui::PointerButton::Middle)
                || shift;
            if pan {
                self.camera.pan(d.x as f64, d.y as f64, h);
            } else {
                self.camera.orbit(-d.x as f64 * 0.01, d.y as f64 * 0.01);
            }
            self.dirty = true;
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((scroll as f64 * 0.003).exp());
                self.dirty = true;
                moving = true;
            }
        }
        if resp.double_clicked() {
            self.reset_camera(View::Front, w, h);
        }
        let low = moving && self.interactive_half_resolution;
        let (rw, rh, ps) = if low {
            (w / 2, h / 2, self.point_size.div_ceil(2))
        } else {
            (w, h, self.point_size)
        };
        let resized = self.target.canvas.width != rw || self.target.canvas.height != rh;
        let sharpen = !low && self.low_res_shown;
        if self.dirty || resized || sharpen || self.texture.is_none() {
            self.render_with_point_size(rw, rh, ps);
            self.low_res_shown = low;
            if low {
                // One more frame after the camera stops, at full resolution.
                ui.ctx().request_repaint();
            }
            let img = egui::ColorImage::from_rgb([rw, rh], &self.target.canvas.rgb);
            match &mut self.texture {
                Some(t) => t.set(img, egui::TextureOptions::LINEAR),
                None => {
                    self.texture = Some(ui.ctx().load_texture(
                        "bodyfit-3d",
                        img,
                        egui::TextureOptions::LINEAR,
                    ))
                }
            }
            self.dirty = false;
        }
        if let Some(t) = &self.texture {
            ui.painter().image(
                t.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        if self
            .content
            .layers
            .iter()
            .any(|l| l.visible && l.errors.is_some())
        {
            self.color_bar(ui, rect);
        }
    }

    /// A vertical colour bar at the right of `rect`, 0..colour max (mm).
    fn color_bar(&self, ui: &egui::Ui, rect: egui::Rect) {
        let p = ui.painter();
        let (x0, top, bot) = (rect.right() - 70.0, rect.top() + 40.0, rect.bottom() - 40.0);
        let n = 64;
        for k in 0..n {
            let t0 = k as f32 / n as f32;
            let y0 = bot - (bot - top) * (k + 1) as f32 / n as f32;
            let y1 = bot - (bot - top) * k as f32 / n as f32;
            let c = colormap(t0 as f64);
            p.rect_filled(
                egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x0 + 16.0, y1)),
                0.0,
                egui::Color32::from_rgb(c[0], c[1], c[2]),
            );
        }
        for k in 0..=5 {
            let t = k as f32 / 5.0;
            let y = bot - (bot - top) * t;
            p.text(
                egui::pos2(x0 + 20.0, y),
                egui::Align2::LEFT_CENTER,
                format!("{:.0}", self.color_max_mm * t as f64),
                egui::FontId::proportional(12.0),
                egui::Color32::WHITE,
            );
        }
        p.text(
            egui::pos2(x0, top - 18.0),
            egui::Align2::LEFT_CENTER,
            "error mm",
            egui::FontId::proportional(12.0),
            egui::Color32::WHITE,
        );
    }

    fn depth_tab(&mut self, ui: &mut egui::Ui) {
        if self.depth_textures.len() != self.content.depth.len() {
            self.depth_textures = self
                .content
                .depth
                .iter()
                .map(|d| {
                    ui.ctx().load_texture(
                        format!("depth-{}", d.name),
                        egui::ColorImage::from_rgb([d.width, d.height], &d.rgb),
                        egui::TextureOptions::NEAREST,
                    )
                })
                .collect();
        }
        egui::ScrollArea::both().show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                for (d, t) in self.content.depth.iter().zip(&self.depth_textures) {
                    ui.vertical(|ui| {
                        let caption = match &d.segmentation_error {
                            None => format!(
                                "{}: {} x {}, {} of {} pixels kept as the person (dimmed: not kept)",
                                d.name, d.width, d.height, d.kept, d.valid
                            ),
                            Some(e) => format!("{}: segmentation failed: {e}", d.name),
                        };
                        ui.label(caption);
                        ui.image((t.id(), egui::vec2(d.width as f32, d.height as f32)));
                    });
                }
            });
        });
    }

    fn curve_tab(&mut self, ui: &mut egui::Ui) {
        if self.curve_texture.is_none() {
            let palette = [[200, 40, 40], [40, 90, 200], [40, 160, 60], [150, 60, 160]];
            let series: Vec<Series> = self
                .content
                .curves
                .iter()
                .enumerate()
                .map(|(i, c)| Series {
                    label: c.label.clone(),
                    color: palette[i % palette.len()],
                    points: c.points.clone(),
                })
                .collect();
            match plot_curves(
                &series,
                "Per-vertex error",
                50.0,
                "error (mm)",
                "vertices below the error (%)",
                760,
                520,
            ) {
                Ok(plot) => {
                    self.curve_texture = Some(ui.ctx().load_texture(
                        "bodyfit-curve",
                        egui::ColorImage::from_rgb([plot.width, plot.height], &plot.rgb),
                        egui::TextureOptions::LINEAR,
                    ))
                }
                Err(e) => {
                    ui.label(e.to_string());
                }
            }
        }
        for c in &self.content.curves {
            let at = |t: f64| {
                c.points
                    .iter()
                    .find(|p| (p.0 - t).abs() < 1e-9)
                    .map(|p| p.1 * 100.0)
                    .unwrap_or(f64::NAN)
            };
            ui.label(format!(
                "{}: {:.1}% < 5 mm, {:.1}% < 10 mm, {:.1}% < 20 mm",
                c.label,
                at(5.0),
                at(10.0),
                at(20.0)
            ));
        }
        if let Some(t) = &self.curve_texture {
            ui.image((t.id(), egui::vec2(760.0, 520.0)));
        }
    }
}
