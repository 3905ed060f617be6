//! Release-mode benchmarks behind `bodyfit bench`: each case is run repeatedly on one
//! thread and reported as median, min and max wall time.

use crate::geometry::Vec3;
use crate::model::synthetic::synthetic_model;
use crate::model::{Pose, SScape};
use std::time::Instant;

/// One benchmark result (milliseconds).
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchResult {
    pub name: String,
    pub reps: usize,
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
}

/// The whole report, with the machine facts that make it comparable.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub cores: usize,
    pub profile: String,
    pub threads_used: usize,
    pub results: Vec<BenchResult>,
    /// Groups that could not run, and why (e.g. the fixtures are not at hand).
    pub skipped: Vec<String>,
}

/// Time `f` `reps` times after one warm-up call.
pub fn measure<F: FnMut()>(name: &str, reps: usize, mut f: F) -> BenchResult {
    f();
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    BenchResult {
        name: name.into(),
        reps: t.len(),
        median_ms: t[t.len() / 2],
        min_ms: t[0],
        max_ms: t[t.len() - 1],
    }
}

/// Run every benchmark; `quick` uses fewer repetitions.
///
/// `only`: run only the groups whose name contains it (model, solvers, sensors, registration,
/// protocol, viewer).
/// The benchmark groups, in the order they run.
pub const GROUPS: [&str; 6] = [
    "model",
    "solvers",
    "sensors",
    "registration",
    "protocol",
    "viewer",
];

/// `only` as [`run`] takes it, checked: an error naming the groups when it matches none.
pub fn check_only(only: Option<&str>) -> crate::Result<()> {
    match only {
        Some(o) if !GROUPS.iter().any(|g| g.contains(o)) => Err(crate::Error::invalid(format!(
            "bench --only {o:?} matches no group: {}",
            GROUPS.join(", ")
        ))),
        _ => Ok(()),
    }
}

pub fn run(quick: bool, only: Option<&str>) -> BenchReport {
    let reps = if quick { 10 } else { 100 };
    let mut results = Vec::new();
    let mut skipped = Vec::new();
    let want = |group: &str| only.is_none_or(|o| group.contains(o));
    if want("model") {
        model_cases(reps, &mut results);
    }
    if want("solvers") {
        solver_comparison(&mut results);
    }
    // Sensors on a real body, when the MakeHuman wheel is at hand.
    if want("sensors") {
        match crate::population::dataset::Generator::load(
            &crate::makehuman::wheel::default_wheel_path(),
        ) {
            Ok(g) => sensor_cases(&g, reps.min(20), &mut results),
            Err(e) => skipped.push(format!("sensor cases skipped ({e})")),
        }
    }
    // One core for the registration and the protocol (the targets are per core).
    if want("registration") {
        let n = if quick { 2 } else { 5 };
        match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
            Ok(one) => one.install(|| registration_cases(n, &mut results, &mut skipped)),
            Err(_) => registration_cases(n, &mut results, &mut skipped),
        }
    }
    if want("protocol") {
        protocol_and_statistics_cases(if quick { 2 } else { 5 }, &mut results, &mut skipped);
    }
    if want("viewer") {
        viewer_render_cases(if quick { 5 } else { 30 }, &mut results, &mut skipped);
    }
    BenchReport {
        cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        profile: if cfg!(debug_assertions) {
            "debug".into()
        } else {
            "release".into()
        },
        threads_used: 1,
        results,
        skipped,
    }
}

fn model_cases(reps: usize, results: &mut Vec<BenchResult>) {
    let model = synthetic_model(50, 1);
    let shape: Vec<f64> = (0..50)
        .map(|k| 0.5 * model.eigenvalues[k].sqrt() * if k % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let mut pose = Pose::zero(model.n_joints());
    for (k, a) in pose.angles.iter_mut().enumerate() {
        *a = 0.1 * ((k as f64) * 0.7).sin();
    }
    pose.rotation = crate::geometry::Vec3::new(0.1, -0.2, 0.3);
    let label = format!(
        "{} vertices, {} components",
        model.n_vertices(),
        model.n_components()
    );
    results.push(measure(
        &format!("model forward pass ({label})"),
        reps,
        || {
            std::hint::black_box(model.posed(&shape, &pose));
        },
    ));
    results.push(measure(
        &format!("  of which shape step, mean + B phi ({label})"),
        reps,
        || {
            std::hint::black_box(model.shaped(&shape));
        },
    ));
    let mut jac = model.posed_with_jacobian(&shape, &pose).1;
    results.push(measure(
        &format!("model forward pass + full Jacobian ({label})"),
        reps,
        || {
            std::hint::black_box(model.posed_with_jacobian_into(&shape, &pose, &mut jac));
        },
    ));
    // The body measurements need a template with landmarks: the fixture model's mean.
    if let Ok(broad) =
        crate::model::read_model(std::path::Path::new(crate::model::file::DEFAULT_MODEL))
    {
        let top = crate::measure::Topology::of(&broad);
        let body = broad.posed(&[], &broad.zero_pose());
        results.push(measure(
            &format!(
                "body measurements, 13 ISO 7250-1 measures ({} vertices)",
                broad.n_vertices()
            ),
            reps,
            || {
                std::hint::black_box(crate::measure::measure(&top, &body).ok());
            },
        ));
    }
}

fn sensor_cases(
    g: &crate::population::dataset::Generator,
    reps: usize,
    results: &mut Vec<BenchResult>,
) {
    use crate::population::capture::{pose_body, CaptureSettings};
    use crate::sensor::kinect::{render, KinectProfile};
    use crate::sensor::scanner::LaserScanner;
    use crate::sensor::scene::Scene;
    let Ok(subjects) = crate::population::sampler::sample(
        crate::population::sampler::Population::Broad,
        1,
        9,
        &g.assets,
        &g.rig,
    ) else {
        return;
    };
    let Ok(body) = subjects[0].body(&g.assets, &g.rig) else {
        return;
    };
    let posed = pose_body(
        g,
        &body,
        &subjects[0].angles,
        0.0,
        crate::geometry::Vec3::zeros(),
    );
    let tris = g.assets.body_faces.len();
    let scene = Scene::new(&posed.full, &g.assets.body_faces, Scene::room(1200.0));
    let cam = CaptureSettings::default().camera();
    for prof in [KinectProfile::v1(), KinectProfile::v2()] {
        let k = prof.intrinsics;
        let name = format!(
            "Kinect {:?} frame with noise, {}x{}, {} triangles (1 thread)",
            prof.version, k.width, k.height, tris
        );
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("thread pool");
        results.push(measure(&name, reps, || {
            pool.install(|| std::hint::black_box(render(&scene, &prof, &cam, true, 1)));
        }));
    }
    let person = Scene::new(&posed.full, &g.assets.body_faces, Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    results.push(measure(
        "laser scan, 4 heads, 3 mm grid, subsampled to 19,500 points (1 thread)",
        reps.min(5),
        || {
            pool.install(|| std::hint::black_box(LaserScanner::default().scan(&person, 1, 19500)));
        },
    ));
    results.push(measure("BVH build over the full body", reps, || {
        std::hint::black_box(crate::geometry::bvh::Bvh::new(
            &posed.full,
            &g.assets.body_faces,
        ));
    }));
}

/// The dense fit (shape 20 + pose 30 to known vertices) with the engine's LM and with
/// argmin's L-BFGS: time, iterations and the mean vertex error reached (in the case name).
fn solver_comparison(results: &mut Vec<BenchResult>) {
    use crate::fit::solvers::DenseFit;
    let model = synthetic_model(20, 3);
    let k = 20;
    let mut truth = vec![0.0; k + model.n_pose()];
    for (q, t) in truth.iter_mut().enumerate().take(k) {
        *t = if q % 2 == 0 { 1.0 } else { -0.7 };
    }
    truth[k..k + 3].copy_from_slice(&[0.1, 0.2, 0.3]);
    truth[k + 3..k + 6].copy_from_slice(&[100.0, -50.0, 2000.0]);
    for a in 0..model.n_pose() - 6 {
        truth[k + 6 + a] = 0.2 * ((a as f64) * 0.9).sin();
    }
    let fit0 = DenseFit {
        model: &model,
        targets: Vec::new(),
        k,
    };
    let (s, p) = {
        let shape: Vec<f64> = (0..k)
            .map(|q| truth[q] * model.eigenvalues[q].sqrt())
            .collect();
        (shape, Pose::from_vec(&truth[k..], 1.0).expect("finite"))
    };
    let fit = DenseFit {
        targets: model.posed(&s, &p),
        ..fit0
    };
    let mut x0 = truth.clone();
    x0[..k].iter_mut().for_each(|v| *v = 0.0);
    x0[k + 6..].iter_mut().for_each(|v| *v = 0.0);
    x0[k] += 0.1;
    x0[k + 5] += 50.0;
    let err = |x: &[f64]| {
        let shape: Vec<f64> = (0..k).map(|q| x[q] * model.eigenvalues[q].sqrt()).collect();
        let v = model.posed(&shape, &Pose::from_vec(&x[k..], 1.0).expect("finite"));
        v.iter()
            .zip(&fit.targets)
            .map(|(a, b)| (a - b).norm())
            .sum::<f64>()
            / v.len() as f64
    };
    let (xl, il) = fit.solve_lm(&x0, 100);
    let lm_err = err(&xl);
    results.push(measure(
        &format!("dense fit, own LM: {il} iterations, mean vertex error {lm_err:.4} mm"),
        3,
        || {
            std::hint::black_box(fit.solve_lm(&x0, 100));
        },
    ));
    let (xb, ib) = fit.solve_lbfgs(&x0, 500);
    let bf_err = err(&xb);
    results.push(measure(
        &format!("dense fit, argmin L-BFGS: {ib} iterations, mean vertex error {bf_err:.4} mm"),
        3,
        || {
            std::hint::black_box(fit.solve_lbfgs(&x0, 500));
        },
    ));
}

/// One registration of the narrow model to `fixtures/scans/S01` (run from the repository
/// root): the whole of it, the S-SCAPE initialisation, the NRD pattern and symbolic
/// factorisation, and one exact NRD solve (numeric factorisation + 3 right-hand sides).
fn registration_cases(reps: usize, results: &mut Vec<BenchResult>, skipped: &mut Vec<String>) {
    use crate::register::nrd::{AffineSystem, NrdTerms, NrdWeights};
    use crate::register::{register, RegisterOptions, Scan, Template};
    let dir = std::path::Path::new("fixtures/scans/S01");
    let load = || -> crate::Result<(crate::model::SScape, crate::geometry::Mesh, crate::sensor::lnd::Landmarks)> {
        Ok((
            crate::model::read_model(std::path::Path::new(crate::model::file::DEFAULT_TEMPLATE))?,
            crate::io::read_mesh(&dir.join("scan.ply"))?,
            crate::sensor::lnd::read_landmarks(&dir.join("scan.lnd"))?,
        ))
    };
    let (model, mesh, lms) = match load() {
        Ok(x) => x,
        Err(e) => {
            skipped.push(format!(
                "registration cases skipped ({e}; run from the repository root)"
            ));
            return;
        }
    };
    let t = Template::from_model(&model);
    let Ok(scan) = Scan::new("S01", &mesh, lms.clone()) else {
        return;
    };
    let o = RegisterOptions::default();
    let components = o.components.min(model.n_components());
    let label = format!(
        "{}-vertex template, {} scan points, {components} components",
        t.mesh.len(),
        scan.points.len(),
    );
    results.push(measure(
        &format!("registration, S-SCAPE + NRD, whole ({label}, 1 thread)"),
        reps,
        || {
            std::hint::black_box(register(&t, &scan, &o).ok());
        },
    ));
    // The initialisation as `register` runs it: on the seeded subsample, `o.components`.
    let (sub_pts, sub_nrm) = crate::register::pipeline::subsample(
        &scan.points,
        &scan.normals,
        o.subsample_factor * t.mesh.len(),
        o.seed,
    );
    let sub = crate::geometry::Mesh {
        positions: sub_pts,
        normals: Some(sub_nrm),
        faces: Vec::new(),
        colors: None,
    };
    results.push(measure(
        &format!(
            "  S-SCAPE initialisation, {components} components ({}-vertex template, {} points of the subsample)",
            t.mesh.len(),
            sub.len()
        ),
        reps,
        || {
            std::hint::black_box(
                crate::fit::evaluate::fit_scan(
                    &model,
                    &sub,
                    &lms,
                    o.components,
                    &crate::fit::evaluate::ScanFitOptions::clean_scan(),
                )
                .ok(),
            );
        },
    ));
    let edges = crate::geometry::mesh::edges(&t.mesh.faces);
    results.push(measure(
        &format!(
            "  NRD pattern + symbolic Cholesky ({} unknowns)",
            4 * t.mesh.len()
        ),
        reps,
        || {
            std::hint::black_box(AffineSystem::new(&t.mesh.positions, &edges).ok());
        },
    ));
    let Ok(sys) = AffineSystem::new(&t.mesh.positions, &edges) else {
        return;
    };
    let terms = NrdTerms {
        data: t
            .mesh
            .positions
            .iter()
            .map(|p| (1.0, p + crate::geometry::Vec3::new(1.0, 2.0, 3.0)))
            .collect(),
        landmarks: Vec::new(),
    };
    let w = NrdWeights {
        data: 1.0,
        smooth: 1e4,
        landmark: 0.0,
    };
    results.push(measure(
        &format!(
            "  NRD exact solve: numeric Cholesky + 3 solves ({} non-zeros)",
            sys.nnz()
        ),
        reps,
        || {
            std::hint::black_box(sys.solve(&w, &terms).ok());
        },
    ));
}

/// The Helten protocol on `fixtures/kinect/F1` (segmentation, per-frame fits, joint fit), the
/// k-d tree, and the shape-space statistics on shapes drawn from the broad model.
fn protocol_and_statistics_cases(
    reps: usize,
    results: &mut Vec<BenchResult>,
    skipped: &mut Vec<String>,
) {
    let Some((model, front)) = protocol_cases(reps, results, skipped) else {
        return;
    };
    kd_tree_cases(reps, results, &model, &front.points);
    statistics_cases(results, &model);
}

/// Run `f` on the one-thread pool `one` (on the caller's threads without one).
fn on_pool(one: &Option<rayon::ThreadPool>, f: &mut (dyn FnMut() + Send)) {
    match one {
        Some(pool) => pool.install(f),
        None => f(),
    }
}

/// The protocol's cases, on one thread; returns the model and the segmented front frame
/// for the cases after (None, with the reason in `skipped`, without the fixtures).
fn protocol_cases(
    reps: usize,
    results: &mut Vec<BenchResult>,
    skipped: &mut Vec<String>,
) -> Option<(SScape, crate::fit::segment::Segmented)> {
    use crate::fit::reconstruct::{reconstruct, ReconstructOptions};
    use crate::fit::segment::segment_frame;
    use crate::sensor::camera::Intrinsics;
    use crate::sensor::depth::DepthFrame;
    let dir = std::path::Path::new("fixtures/kinect/F1");
    let load = || -> crate::Result<_> {
        let model =
            crate::model::read_model(std::path::Path::new(crate::model::file::DEFAULT_MODEL))?;
        let k = Intrinsics::read(&dir.join("intrinsics.json"))?;
        let f = DepthFrame::read(&dir.join("front.png"), 1000.0)?;
        let b = DepthFrame::read(&dir.join("back.png"), 1000.0)?;
        Ok((model, k, f, b))
    };
    let (model, k, f, b) = match load() {
        Ok(x) => x,
        Err(e) => {
            skipped.push(format!(
                "protocol cases skipped ({e}; run from the repository root)"
            ));
            return None;
        }
    };
    let p = dir.join("front.png");
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().ok();
    results.push(measure(
        "segmentation of one 640x480 frame (F1 front, 1 thread)",
        reps,
        || {
            on_pool(&one, &mut || {
                std::hint::black_box(segment_frame(&p, &f, &k).ok());
            })
        },
    ));
    let (Ok(sf), Ok(sb)) = (
        segment_frame(&p, &f, &k),
        segment_frame(&dir.join("back.png"), &b, &k),
    ) else {
        return None;
    };
    let o = ReconstructOptions::default();
    results.push(measure(
        "fits of the Helten protocol: 2 per-frame + joint (F1, broad, 20 components fitted with 100, 1 thread)",
        reps,
        || {
            on_pool(&one, &mut || {
                std::hint::black_box(reconstruct(&model, &sf, &sb, &o).ok());
            })
        },
    ));
    fit_stage_cases(reps, results, &model, (&sf, &sb), &o, &one);
    results.push(measure(
        "whole Helten protocol: 2 segmentations + fits (F1, 1 thread)",
        reps,
        || {
            on_pool(&one, &mut || {
                let a = segment_frame(&p, &f, &k).ok();
                let c = segment_frame(&dir.join("back.png"), &b, &k).ok();
                if let (Some(a), Some(c)) = (a, c) {
                    std::hint::black_box(reconstruct(&model, &a, &c, &o).ok());
                }
            })
        },
    ));
    Some((model, sf))
}

/// The protocol's fit stages alone: one per-frame fit, the joint fit.
fn fit_stage_cases(
    reps: usize,
    results: &mut Vec<BenchResult>,
    model: &SScape,
    (sf, sb): (
        &crate::fit::segment::Segmented,
        &crate::fit::segment::Segmented,
    ),
    o: &crate::fit::reconstruct::ReconstructOptions,
    one: &Option<rayon::ThreadPool>,
) {
    use crate::fit::reconstruct::{fit_frame, initial_pose, reconstruct, target, Side};
    if let Ok(tf) = target(sf, true, o.smooth_neighbours) {
        let init = initial_pose(model, sf, Side::Front);
        results.push(measure(
            "per-frame fit: rigid, pose, shape (F1 front, 1 thread)",
            reps,
            || {
                on_pool(one, &mut || {
                    std::hint::black_box(fit_frame(model, &tf, init.clone(), None, o).ok());
                })
            },
        ));
    }
    let Ok(r) = reconstruct(model, sf, sb, o) else {
        return;
    };
    let (Ok(tf), Ok(tb)) = (
        target(sf, true, o.smooth_neighbours),
        target(sb, true, o.smooth_neighbours),
    ) else {
        return;
    };
    let frames = [tf, tb];
    let jo = crate::fit::engine::FitOptions {
        iterations: o.joint_iterations,
        gate_start_mm: 60.0,
        gate_end_mm: o.fit.gate_end_mm,
        ..o.fit.clone()
    };
    let start = crate::fit::engine::FitState {
        shape: r
            .front
            .shape
            .iter()
            .zip(&r.back.shape)
            .map(|(a, b)| 0.5 * (a + b))
            .collect(),
        scale: 1.0,
        poses: vec![r.front.poses[0].clone(), r.back.poses[0].clone()],
    };
    results.push(measure(
        "joint fit: shared shape, a pose per frame (F1, 1 thread)",
        reps,
        || {
            on_pool(one, &mut || {
                let mut st = start.clone();
                std::hint::black_box(
                    crate::fit::engine::fit(
                        model,
                        &frames,
                        &mut st,
                        &jo,
                        crate::fit::engine::Free::All,
                    )
                    .ok(),
                );
            })
        },
    ));
}

/// Building the k-d tree over a frame's points, and a nearest-one query per model vertex.
fn kd_tree_cases(reps: usize, results: &mut Vec<BenchResult>, model: &SScape, pts: &[Vec3]) {
    results.push(measure(
        &format!("k-d tree build over {} points", pts.len()),
        reps.max(5),
        || {
            std::hint::black_box(crate::geometry::nearest::PointIndex::new(pts).ok());
        },
    ));
    if let Ok(index) = crate::geometry::nearest::PointIndex::new(pts) {
        let q: Vec<Vec3> = model
            .mean
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        results.push(measure(
            &format!("k-d tree, {} nearest-one queries", q.len()),
            reps.max(5),
            || {
                for v in &q {
                    std::hint::black_box(index.nearest(v));
                }
            },
        ));
    }
}

/// Generalization and specificity on N = 300 shapes drawn from the model (20 components).
fn statistics_cases(results: &mut Vec<BenchResult>, model: &SScape) {
    let mut rng = crate::rng::Rng::new(5);
    let shapes: Vec<Vec<Vec3>> = (0..300)
        .map(|_| {
            let c: Vec<f64> = (0..20)
                .map(|q| rng.normal() * model.eigenvalues[q].sqrt())
                .collect();
            model
                .shaped(&c)
                .chunks_exact(3)
                .map(|v| Vec3::new(v[0], v[1], v[2]))
                .collect()
        })
        .collect();
    results.push(measure(
        "leave-one-out generalization, N = 300, 50 components (all threads)",
        1,
        || {
            std::hint::black_box(crate::learn::statistics::generalization(&shapes, 50).ok());
        },
    ));
    results.push(measure(
        "specificity, 1,000 samples against N = 300, 50 components (all threads)",
        1,
        || {
            std::hint::black_box(
                crate::learn::statistics::specificity(model, &shapes, 50, 1000, 1).ok(),
            );
        },
    ));
}

/// The viewer's 3D view: the software renderer drawing the broad model's 6,500-vertex mesh
/// and a 200,000-point cloud at 1280 x 800 pixels, on one thread and on all cores.
fn viewer_render_cases(reps: usize, results: &mut Vec<BenchResult>, skipped: &mut Vec<String>) {
    use crate::render::scene::{OrbitCamera, RenderTarget, View};
    use crate::view::content::{benchmark_scene, LayerKind};
    let model =
        match crate::model::read_model(std::path::Path::new(crate::model::file::DEFAULT_MODEL)) {
            Ok(m) => m,
            Err(e) => {
                skipped.push(format!(
                    "viewer cases skipped ({e}; run from the repository root)"
                ));
                return;
            }
        };
    let mut scene = benchmark_scene(&model, 200_000, 1);
    let unordered = scene.layers[1].clone();
    scene.order_for_drawing(); // as the viewer does
    let (w, h) = (1280, 800);
    let pts: Vec<_> = scene
        .layers
        .iter()
        .flat_map(|l| l.positions.iter().copied())
        .collect();
    let mut cam = OrbitCamera::fit(View::Front, &pts, w, h);
    let mut target = RenderTarget::new(w, h, [0, 0, 0]);
    let draw = |target: &mut RenderTarget, cam: &mut OrbitCamera| {
        cam.orbit(0.03, 0.0);
        target.clear([0, 0, 0]);
        for l in &scene.layers {
            l.draw(target, cam, 2, |_| [255, 255, 255]);
        }
    };
    let name = "viewer 3D view: 6.5k-vertex mesh + 200k points, 1280x800";
    if let Ok(one) = rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        results.push(one.install(|| {
            measure(&format!("{name}, 1 thread"), reps, || {
                draw(&mut target, &mut cam)
            })
        }));
    }
    let n = rayon::current_num_threads();
    results.push(measure(&format!("{name}, {n} threads"), reps, || {
        draw(&mut target, &mut cam)
    }));
    for l in &scene.layers {
        let what = match &l.kind {
            LayerKind::Mesh(_) => "mesh",
            LayerKind::Points => "points",
        };
        results.push(measure(
            &format!("  of which the {what} only, {n} threads"),
            reps,
            || {
                cam.orbit(0.03, 0.0);
                target.clear([0, 0, 0]);
                l.draw(&mut target, &cam, 2, |_| [255, 255, 255]);
            },
        ));
    }
    let c = unordered.colors.clone().unwrap_or_default();
    results.push(measure(
        &format!("  the points in sampling (random) order instead, {n} threads"),
        reps,
        || {
            cam.orbit(0.03, 0.0);
            target.clear([0, 0, 0]);
            target.draw_points(&cam, &unordered.positions, &c, 2)
        },
    ));
    results.push(measure("  of which clearing the buffers", reps, || {
        target.clear([0, 0, 0]);
    }));
}
