//! What the viewer shows, read from a path: a result directory of `reconstruct`, `evaluate`,
//! `demo` (one subject), `register` or `bootstrap`, a model `.npz`, a mesh or point cloud
//! (PLY/OBJ) or a depth frame (PNG/EXR). No GUI code here: [`open`] turns a path into
//! [`Content`] (layers, depth images, curves, a model, review items), tested on its own.
//!
//! Frames: layers are in a display frame with z up (mm). The model's frame is already z up;
//! camera-frame results (x right, y down, z forward) are turned with `(x, y, z) -> (x, z, -y)`,
//! so the "front" preset looks from the sensor.

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::read_mesh;
use crate::model::SScape;
use crate::render::scene::{OrbitCamera, RenderTarget};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// A mesh or a point cloud.
#[derive(Clone, Debug)]
pub enum LayerKind {
    /// Triangles (F) over the layer's positions.
    Mesh(Vec<[u32; 3]>),
    /// Points only.
    Points,
}

/// One toggleable thing in the 3D view.
#[derive(Clone, Debug)]
pub struct Layer {
    pub name: String,
    /// Which coordinate frame it lives in ("front camera", "back camera", "standard
    /// posture", "scan"): layers of different groups do not overlay.
    pub group: String,
    pub kind: LayerKind,
    /// Positions (N, display frame, mm).
    pub positions: Vec<Vec3>,
    /// Colours from the file (N), used when there are no errors.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Per-vertex error (N, mm); None where not measured.
    pub errors: Option<Vec<Option<f64>>>,
    /// Colour when there are neither errors nor file colours.
    pub base_color: [u8; 3],
    pub visible: bool,
}

/// A depth frame as a colour image with the segmentation over it.
#[derive(Clone, Debug)]
pub struct DepthImage {
    pub name: String,
    pub width: usize,
    pub height: usize,
    /// RGB, row-major (near red, far blue, no reading black, outside the person dimmed).
    pub rgb: Vec<u8>,
    /// Pixels with a reading and pixels kept as the person (0 when segmentation failed).
    pub valid: usize,
    pub kept: usize,
    /// Why segmentation failed, if it did.
    pub segmentation_error: Option<String>,
}

/// A cumulative error curve: (threshold mm, fraction of vertices below).
#[derive(Clone, Debug)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One registration of a bootstrap pass, for review.
#[derive(Clone, Debug)]
pub struct ReviewItem {
    /// The scan's name (the key of `review.json`).
    pub name: String,
    /// The automatic score: fraction of vertices within 10 mm of the scan (quality measure).
    pub score: f64,
    /// The registration's directory (`registered.ply`, `report.json`).
    pub dir: PathBuf,
    /// The automatic decision of the pass ("accept"/"reject") and why.
    pub auto_decision: String,
}

/// Everything the viewer can show of one path.
#[derive(Default)]
pub struct Content {
    pub title: String,
    /// "reconstruct", "evaluate", "register", "bootstrap", "model", "mesh" or "depth".
    pub kind: String,
    pub layers: Vec<Layer>,
    pub depth: Vec<DepthImage>,
    pub curves: Vec<Curve>,
    pub model: Option<SScape>,
    /// Registrations of the last bootstrap pass.
    pub review: Vec<ReviewItem>,
    /// The bootstrap directory (where `review.json` goes).
    pub review_dir: Option<PathBuf>,
    /// Things that could not be shown, and why.
    pub notes: Vec<String>,
    /// Body measurements of the result's standard-posture body (name, mm; ISO 7250-1 after
    /// docs/measurements.md), in the order `measurements.json` lists them.
    pub measurements: Vec<(String, f64)>,
}

impl Layer {
    /// The colours this layer is drawn with: `error_color` of each vertex's error when it
    /// has errors, else the file's colours (one per vertex), else its base colour (one
    /// entry for points, which [`RenderTarget::draw_points`] takes for all; N for a mesh).
    pub fn draw_colors(&self, error_color: impl Fn(Option<f64>) -> [u8; 3]) -> Cow<'_, [[u8; 3]]> {
        match (&self.errors, &self.colors, &self.kind) {
            (Some(e), _, _) => Cow::Owned(e.iter().map(|&e| error_color(e)).collect()),
            (None, Some(c), _) if c.len() == self.positions.len() => Cow::Borrowed(c),
            (None, _, LayerKind::Points) => Cow::Owned(vec![self.base_color]),
            (None, _, LayerKind::Mesh(_)) => {
                Cow::Owned(vec![self.base_color; self.positions.len()])
            }
        }
    }

    /// Draw this layer into `target` seen by `camera`: a mesh flat-shaded, points as
    /// `point_size`-pixel squares, coloured by [`Self::draw_colors`].
    pub fn draw(
        &self,
        target: &mut RenderTarget,
        camera: &OrbitCamera,
        point_size: usize,
        error_color: impl Fn(Option<f64>) -> [u8; 3],
    ) {
        let colors = self.draw_colors(error_color);
        match &self.kind {
            LayerKind::Mesh(faces) => target.draw_mesh(camera, &self.positions, faces, &colors),
            LayerKind::Points => target.draw_points(camera, &self.positions, &colors, point_size),
        }
    }

    /// Put a point layer's points (with their colours and errors) in
    /// [`crate::render::scene::coherent_order`], which draws several times faster; meshes
    /// are left as they are.
    pub fn order_for_drawing(&mut self) {
        if !matches!(self.kind, LayerKind::Points) {
            return;
        }
        let order = crate::render::scene::coherent_order(&self.positions);
        self.positions = order.iter().map(|&i| self.positions[i]).collect();
        if let Some(c) = &self.colors {
            if c.len() == order.len() {
                self.colors = Some(order.iter().map(|&i| c[i]).collect());
            }
        }
        if let Some(e) = &self.errors {
            if e.len() == order.len() {
                self.errors = Some(order.iter().map(|&i| e[i]).collect());
            }
        }
    }
}

impl Content {
    /// [`Layer::order_for_drawing`] on every layer.
    pub fn order_for_drawing(&mut self) {
        self.layers.iter_mut().for_each(Layer::order_for_drawing);
    }
}

/// Camera frame (x right, y down, z forward) to the display frame (z up).
pub fn camera_to_display(p: &Vec3) -> Vec3 {
    Vec3::new(p.x, p.z, -p.y)
}

/// Read a report of type `T` (a result directory's `report.json`, `pass.json`).
fn read_report<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    crate::io::atomic::read_json(path, 64 << 20)
}

/// Millimetres from a guess on the extent (under 10 units is metres), as `reconstruct --units
/// auto` does.
fn to_mm(mut m: Mesh) -> Mesh {
    if let Some((lo, hi)) = m.bounds() {
        if (hi - lo).max() < 10.0 {
            m.positions.iter_mut().for_each(|p| *p *= 1000.0);
        }
    }
    m
}

fn mesh_layer(name: &str, group: &str, m: Mesh, visible: bool, color: [u8; 3]) -> Layer {
    let kind = if m.faces.is_empty() {
        LayerKind::Points
    } else {
        LayerKind::Mesh(m.faces)
    };
    Layer {
        name: name.into(),
        group: group.into(),
        kind,
        positions: m.positions,
        colors: m.colors,
        errors: None,
        base_color: color,
        visible,
    }
}

/// Resolve a path recorded in a report: as written (relative to the working directory of the
/// run), else relative to `dir` and its ancestors.
fn resolve(recorded: &str, dir: &Path) -> Option<PathBuf> {
    let p = PathBuf::from(recorded);
    if p.exists() {
        return Some(p);
    }
    dir.ancestors().map(|a| a.join(&p)).find(|c| c.exists())
}

/// Open `path` for viewing.
pub fn open(path: &Path) -> Result<Content> {
    if !path.exists() {
        return Err(Error::invalid(format!(
            "{}: no such file or directory",
            path.display()
        )));
    }
    let mut c = if path.is_dir() {
        open_dir(path)?
    } else if crate::model::file::builtin_name(path).is_some() {
        open_model(path)?
    } else {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "npz" => open_model(path)?,
            "ply" | "obj" => open_mesh_file(path)?,
            "png" | "exr" => open_depth_file(path)?,
            _ => {
                return Err(Error::parse(
                    path,
                    0,
                    "cannot view this file: expected a result directory, a model .npz, a \
                     .ply/.obj mesh or point cloud, or a .png/.exr depth frame",
                ))
            }
        }
    };
    if c.title.is_empty() {
        c.title = path.display().to_string();
    }
    Ok(c)
}

fn open_dir(dir: &Path) -> Result<Content> {
    use crate::ops::{bootstrap, demo, evaluate, reconstruct, register};
    let has = |f: &str| dir.join(f).exists();
    if has(&bootstrap::files::pass_dir(1)) {
        return open_bootstrap(dir);
    }
    if has(demo::files::FIT) || has(demo::files::EVAL) {
        // One subject of `demo`: fit/ (reconstruct) and eval/ (evaluate).
        let mut c = Content {
            kind: "reconstruct".into(),
            ..Default::default()
        };
        if has(demo::files::FIT) {
            c = open_reconstruct(&dir.join(demo::files::FIT))?;
        }
        if has(demo::files::EVAL) {
            let e = open_evaluate(&dir.join(demo::files::EVAL))?;
            c.kind = "evaluate".into();
            c.layers.extend(e.layers);
            c.curves.extend(e.curves);
            c.notes.extend(e.notes);
        }
        c.title = dir.display().to_string();
        return Ok(c);
    }
    if has(reconstruct::files::FIT_FRONT) {
        return open_reconstruct(dir);
    }
    if has(evaluate::files::ERRORS_CSV) {
        // Alone, show the errors.
        let mut c = open_evaluate(dir)?;
        c.layers[0].visible = true;
        return Ok(c);
    }
    if has(register::files::REGISTERED) {
        return open_registration(dir);
    }
    Err(Error::parse(
        dir,
        0,
        "not a result directory: expected fit_front.ply (reconstruct), errors.csv (evaluate), \
         registered.ply (register), fit/ and eval/ (demo) or pass-1/ (bootstrap)",
    ))
}

/// A depth frame colour-mapped, with the segmentation's person mask over it; also returns
/// the segmented points (camera frame, mm).
pub fn depth_image(path: &Path) -> Result<(DepthImage, Vec<Vec3>)> {
    use crate::sensor::depth::DepthFrame;
    // A frame whose camera is unknown is still shown, with the reason in place of a mask.
    let (f, seg) = match DepthFrame::read_with_camera(path, None, None) {
        Ok(c) => {
            let seg = crate::fit::segment::segment_frame(path, &c.frame, &c.intrinsics);
            (c.frame, seg)
        }
        Err(e) => (DepthFrame::read(path, 1000.0)?, Err(e)),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (mask, kept, points, err) = match seg {
        Ok(s) => {
            let mut m = vec![false; f.width * f.height];
            for &i in &s.pixels {
                m[i] = true;
            }
            (Some(m), s.kept, s.points, None)
        }
        Err(e) => (None, 0, Vec::new(), Some(e.to_string())),
    };
    let rgb = crate::sensor::preview::depth_rgb(&f, None, mask.as_deref());
    Ok((
        DepthImage {
            name,
            width: f.width,
            height: f.height,
            rgb,
            valid: f.valid_count(),
            kept,
            segmentation_error: err,
        },
        points,
    ))
}

fn open_depth_file(path: &Path) -> Result<Content> {
    let (img, pts) = depth_image(path)?;
    let mut c = Content {
        kind: "depth".into(),
        ..Default::default()
    };
    if let Some(e) = &img.segmentation_error {
        c.notes.push(format!("segmentation: {e}"));
    }
    c.layers.push(Layer {
        name: "person points".into(),
        group: "camera".into(),
        kind: LayerKind::Points,
        positions: pts.iter().map(camera_to_display).collect(),
        colors: None,
        errors: None,
        base_color: [90, 160, 230],
        visible: true,
    });
    c.depth.push(img);
    Ok(c)
}

fn open_mesh_file(path: &Path) -> Result<Content> {
    let m = to_mm(read_mesh(path)?);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Content {
        kind: "mesh".into(),
        layers: vec![mesh_layer(&name, "file", m, true, [200, 200, 200])],
        ..Default::default()
    })
}

fn open_model(path: &Path) -> Result<Content> {
    let model = crate::model::file::read_model(path)?;
    let positions = model.posed(&[], &model.zero_pose());
    Ok(Content {
        kind: "model".into(),
        layers: vec![Layer {
            name: "model".into(),
            group: "standard posture".into(),
            kind: LayerKind::Mesh(model.faces.clone()),
            positions,
            colors: None,
            errors: None,
            base_color: [205, 190, 175],
            visible: true,
        }],
        model: Some(model),
        ..Default::default()
    })
}

fn open_reconstruct(dir: &Path) -> Result<Content> {
    let mut c = Content {
        kind: "reconstruct".into(),
        title: dir.display().to_string(),
        ..Default::default()
    };
    use crate::ops::reconstruct::{files, ReconstructReport};
    let report: Option<ReconstructReport> = read_report(&dir.join(files::REPORT)).ok();
    for (side, color) in [("front", [230, 150, 60]), ("back", [90, 160, 230])] {
        let group = format!("{side} camera");
        let visible = side == "front";
        let input = report
            .as_ref()
            .map(|r| if side == "front" { &r.front } else { &r.back });
        if let Some(rec) = input {
            match resolve(rec, dir) {
                Some(p) => {
                    let is_cloud = matches!(
                        p.extension().and_then(|e| e.to_str()),
                        Some("ply" | "obj" | "PLY" | "OBJ")
                    );
                    if is_cloud {
                        let mut m = to_mm(read_mesh(&p)?);
                        m.faces.clear();
                        m.positions = m.positions.iter().map(camera_to_display).collect();
                        c.layers.push(mesh_layer(
                            &format!("{side} points"),
                            &group,
                            m,
                            visible,
                            color,
                        ));
                    } else {
                        let (img, pts) = depth_image(&p)?;
                        c.layers.push(Layer {
                            name: format!("{side} points"),
                            group: group.clone(),
                            kind: LayerKind::Points,
                            positions: pts.iter().map(camera_to_display).collect(),
                            colors: None,
                            errors: None,
                            base_color: color,
                            visible,
                        });
                        c.depth.push(img);
                    }
                }
                None => c
                    .notes
                    .push(format!("{side} frame {rec} not found: points not shown")),
            }
        }
        let fit = dir.join(if side == "front" {
            files::FIT_FRONT
        } else {
            files::FIT_BACK
        });
        let mut m = read_mesh(&fit)?;
        m.positions = m.positions.iter().map(camera_to_display).collect();
        c.layers.push(mesh_layer(
            &format!("fit {side}"),
            &group,
            m,
            visible,
            [205, 190, 175],
        ));
    }
    if dir.join(files::SHAPE).exists() {
        let shape = read_mesh(&dir.join(files::SHAPE))?;
        let found = measured(dir, &shape.positions);
        c.layers.push(mesh_layer(
            "shape",
            "standard posture",
            shape,
            false,
            [205, 190, 175],
        ));
        match found {
            Ok((values, lines)) => {
                c.measurements = values;
                c.layers.push(Layer {
                    name: "measured lines".into(),
                    group: "standard posture".into(),
                    kind: LayerKind::Points,
                    positions: lines,
                    colors: None,
                    errors: None,
                    base_color: [220, 30, 30],
                    visible: false,
                });
            }
            Err(e) => c.notes.push(format!("measurements not shown: {e}")),
        }
    }
    Ok(c)
}

/// Measurements by name, mm.
type Measured = Vec<(String, f64)>;

/// Spacing of the points that draw a measured line (mm).
const LINE_STEP_MM: f64 = 3.0;

/// The measurements of a reconstruct result's standard-posture body `positions` (with the
/// model its params.json names) and its measured lines as points every [`LINE_STEP_MM`].
fn measured(dir: &Path, positions: &[Vec3]) -> Result<(Measured, Vec<Vec3>)> {
    let ppath = dir.join(crate::ops::reconstruct::files::PARAMS);
    let params = crate::ops::reconstruct::Params::read(&ppath)?;
    let name = params
        .model
        .as_deref()
        .ok_or_else(|| Error::parse(&ppath, 0, "no 'model'"))?;
    let path = if crate::model::file::builtin_name(Path::new(name)).is_some() {
        PathBuf::from(name)
    } else {
        resolve(name, dir)
            .ok_or_else(|| Error::invalid(format!("the fit's model {name} not found")))?
    };
    let model = crate::model::file::read_model(&path)?;
    if model.n_vertices() != positions.len() {
        return Err(Error::invalid(format!(
            "shape.ply has {} vertices, the model {} {}",
            positions.len(),
            name,
            model.n_vertices()
        )));
    }
    let m = crate::measure::measure(&crate::measure::Topology::of(&model), positions)?;
    let values = m
        .measurements
        .entries()
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let mut pts = Vec::new();
    for (_, line) in &m.lines {
        for (k, a) in line.iter().enumerate() {
            let b = line[(k + 1) % line.len()];
            let steps = ((b - a).norm() / LINE_STEP_MM).ceil().max(1.0) as usize;
            pts.extend((0..steps).map(|t| a + (b - a) * (t as f64 / steps as f64)));
        }
    }
    Ok((values, pts))
}

/// Read `errors.csv` (`vertex,error_mm`) into per-vertex errors for `n` vertices.
pub fn read_errors_csv(path: &Path, n: usize) -> Result<Vec<Option<f64>>> {
    let b = crate::io::atomic::read_limited(path, 256 << 20)?;
    let text = String::from_utf8_lossy(&b);
    let mut e = vec![None; n];
    for (ln, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let bad = || {
            Error::parse(
                path,
                ln + 1,
                format!("expected VERTEX,ERROR_MM, got {line:?}"),
            )
        };
        let (i, v) = line.split_once(',').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let v: f64 = v.trim().parse().map_err(|_| bad())?;
        if i >= n || !v.is_finite() {
            return Err(Error::parse(
                path,
                ln + 1,
                format!("vertex {i} with error {v}: the mesh has {n} vertices"),
            ));
        }
        e[i] = Some(v);
    }
    Ok(e)
}

fn open_evaluate(dir: &Path) -> Result<Content> {
    use crate::ops::evaluate::files;
    let mut m = read_mesh(&dir.join(files::ERRORS_PLY))?;
    m.colors = None;
    let errors = read_errors_csv(&dir.join(files::ERRORS_CSV), m.len())?;
    let flat: Vec<f64> = errors.iter().flatten().copied().collect();
    let mut fit = mesh_layer("fit errors", "standard posture", m, false, [205, 190, 175]);
    fit.errors = Some(errors);
    let mut c = Content {
        kind: "evaluate".into(),
        title: dir.display().to_string(),
        layers: vec![fit],
        curves: vec![Curve {
            label: "depth fit vs laser-scan fit".into(),
            points: crate::fit::evaluate::cumulative_curve(&flat, 50),
        }],
        ..Default::default()
    };
    if dir.join(files::GROUND_TRUTH_FIT).exists() {
        c.layers.push(mesh_layer(
            "laser-scan fit",
            "standard posture",
            read_mesh(&dir.join(files::GROUND_TRUTH_FIT))?,
            false,
            [150, 200, 150],
        ));
    }
    Ok(c)
}

/// A registration directory: the registered mesh coloured by the quality measure against its
/// scan (when the report names a scan that is found), the scan's points, the initial mesh.
pub fn open_registration(dir: &Path) -> Result<Content> {
    use crate::ops::register::{files, RegistrationSummary};
    let reg = read_mesh(&dir.join(files::REGISTERED))?;
    let report = RegistrationSummary::read(dir).ok();
    let mut c = Content {
        kind: "register".into(),
        title: dir.display().to_string(),
        ..Default::default()
    };
    let scan = report.and_then(|r| r.scan);
    let mut layer = mesh_layer("registered", "scan", reg.clone(), true, [205, 190, 175]);
    layer.colors = None;
    match scan.as_deref().map(|s| (s, resolve(s, dir))) {
        Some((_, Some(p))) => {
            let s = to_mm(read_mesh(&p)?);
            let q = crate::register::quality(&reg, &s)?;
            let curve: Vec<(f64, f64)> = q
                .curve
                .iter()
                .enumerate()
                .map(|(t, &f)| (t as f64, f))
                .collect();
            c.curves.push(Curve {
                label: "registered (quality measure)".into(),
                points: curve,
            });
            layer.errors = Some(q.per_vertex);
            c.layers.push(layer);
            let mut pts = s;
            pts.faces.clear();
            pts.colors = None;
            c.layers.push(mesh_layer(
                "scan points",
                "scan",
                pts,
                true,
                [175, 175, 175],
            ));
        }
        Some((s, None)) => {
            c.notes
                .push(format!("scan {s} not found: no quality colours"));
            c.layers.push(layer);
        }
        None => {
            c.notes
                .push("the report names no scan: no quality colours".into());
            c.layers.push(layer);
        }
    }
    if dir.join(files::INITIAL).exists() {
        c.layers.push(mesh_layer(
            "initial (S-SCAPE)",
            "scan",
            read_mesh(&dir.join(files::INITIAL))?,
            false,
            [150, 200, 150],
        ));
    }
    Ok(c)
}

/// The last pass of a bootstrap directory (`pass-K/pass.json`).
fn last_pass(dir: &Path) -> Option<PathBuf> {
    (1..1000)
        .map(|k| dir.join(crate::ops::bootstrap::files::pass_dir(k)))
        .take_while(|p| p.exists())
        .filter(|p| p.join(crate::ops::bootstrap::files::PASS).exists())
        .last()
}

fn open_bootstrap(dir: &Path) -> Result<Content> {
    let pass = last_pass(dir).ok_or_else(|| {
        Error::parse(
            dir,
            0,
            "a bootstrap directory with no finished pass (pass-K/pass.json)",
        )
    })?;
    let pj = pass.join(crate::ops::bootstrap::files::PASS);
    let v: crate::ops::bootstrap::PassReport = read_report(&pj)?;
    let mut review = Vec::new();
    for it in v.items {
        let rdir = pass.join(&it.scan);
        if it.scan.is_empty() || !rdir.join(crate::ops::register::files::REGISTERED).exists() {
            continue;
        }
        review.push(ReviewItem {
            score: it.below_10mm.unwrap_or(0.0),
            dir: rdir,
            auto_decision: format!("{} ({})", it.decision, it.why),
            name: it.scan,
        });
    }
    if review.is_empty() {
        return Err(Error::parse(&pj, 0, "no registered scans to show"));
    }
    // Worst first.
    review.sort_by(|a, b| a.score.total_cmp(&b.score).then(a.name.cmp(&b.name)));
    let mut c = open_registration(&review[0].dir)?;
    c.kind = "bootstrap".into();
    c.title = format!("{} ({})", dir.display(), pass.display());
    c.review = review;
    c.review_dir = Some(dir.to_path_buf());
    Ok(c)
}

/// The benchmark scene: a model's mean mesh and `n_points` points sampled uniformly on its
/// surface (seeded), coloured by height, the way a dense laser scan overlays a fit.
pub fn benchmark_scene(model: &SScape, n_points: usize, seed: u64) -> Content {
    let mesh = model.posed(&[], &model.zero_pose());
    let faces = &model.faces;
    let area: Vec<f64> = faces
        .iter()
        .map(|f| crate::geometry::mesh::face_cross(&mesh, f).norm())
        .collect();
    let total: f64 = area.iter().sum();
    let mut cdf = Vec::with_capacity(area.len());
    let mut acc = 0.0;
    for a in &area {
        acc += a / total;
        cdf.push(acc);
    }
    let mut rng = crate::rng::Rng::new(seed);
    let (lo, hi) = crate::geometry::mesh::bounds(&mesh).unwrap_or_default();
    let mut pts = Vec::with_capacity(n_points);
    let mut cols = Vec::with_capacity(n_points);
    for _ in 0..n_points {
        let u = rng.uniform();
        let fi = cdf.partition_point(|&c| c < u).min(faces.len() - 1);
        let [a, b, c] = faces[fi].map(|i| mesh[i as usize]);
        let (mut s, mut t) = (rng.uniform(), rng.uniform());
        if s + t > 1.0 {
            s = 1.0 - s;
            t = 1.0 - t;
        }
        let p = a + (b - a) * s + (c - a) * t;
        cols.push(colormap_height((p.z - lo.z) / (hi.z - lo.z).max(1e-9)));
        pts.push(p);
    }
    Content {
        kind: "benchmark".into(),
        title: format!("benchmark: {}-vertex mesh + {n_points} points", mesh.len()),
        layers: vec![
            Layer {
                name: "mesh".into(),
                group: "standard posture".into(),
                kind: LayerKind::Mesh(faces.clone()),
                positions: mesh,
                colors: None,
                errors: None,
                base_color: [205, 190, 175],
                visible: true,
            },
            Layer {
                name: "points".into(),
                group: "standard posture".into(),
                kind: LayerKind::Points,
                positions: pts,
                colors: Some(cols),
                errors: None,
                base_color: [90, 160, 230],
                visible: true,
            },
        ],
        ..Default::default()
    }
}

fn colormap_height(t: f64) -> [u8; 3] {
    crate::sensor::preview::colormap(t)
}
