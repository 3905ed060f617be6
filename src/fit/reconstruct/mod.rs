//! The main job, after Helten et al. (2013): fit shape and pose to a front and a back depth
//! frame independently, then fit one shared shape with a pose per frame, initialised from
//! the two independent fits.

use super::engine::{fit, fit_space, FitOptions, FitReport, FitState, FrameTarget, Free};
pub use super::landmarks::{landmark_pairs, pose_from_landmarks};
use super::segment::{estimate_normals, smooth_points, smooth_points_along_rays, Segmented};
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::{Pose, Region, SScape};
use crate::sensor::camera::Intrinsics;
use crate::sensor::lnd::Landmarks;
use nalgebra::{Matrix3, Rotation3};

mod hands;
mod start;

pub use super::segment::lowest_cluster;
use hands::absorbing;
pub use hands::{free_hands, HAND_TOUCH_MM};
pub use start::{faces_sensor, initial_pose, initial_pose_with};

/// Which side of the person a frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Front,
    Back,
}

/// Settings of the protocol.
/// Shape components a reconstruction's fits run with by default: all of the built-in broad
/// space's 100 (clamped to a model's own count; measured: BENCHMARKS.md, "Reconstruction
/// defaults").
pub const FIT_COMPONENTS: usize = 100;

#[derive(Clone, Debug, serde::Serialize)]
pub struct ReconstructOptions {
    /// Shape components of the result.
    pub components: usize,
    /// Shape components the fits run with (at least `components`, at most the model's). The
    /// result keeps the first `components` coefficients: the orthogonal projection of the
    /// richer fit onto them. In the richer space the body's shape beyond `components` is
    /// fitted as shape instead of being taken up by the joint angles, so pose and the
    /// projected shape both come out closer to the truth (measured: BENCHMARKS.md,
    /// "Reconstruction defaults").
    pub fit_components: usize,
    /// Pose-only iterations, then pose-and-shape iterations, of each independent fit.
    pub pose_iterations: usize,
    pub shape_iterations: usize,
    /// Iterations of the joint fit. Its correspondences slide slowly along the valley where
    /// shape and the two poses trade off (energy changes under 1e-4 per iteration while the
    /// body still moves), so it runs a fixed count, about 12 ms an iteration (the count's
    /// measurements: BENCHMARKS.md, "Reconstruction defaults").
    pub joint_iterations: usize,
    /// The last this many of the joint fit's iterations match the hands too, each hand that
    /// touches neither the trunk nor a leg in the fits (see [`free_hands`]). Without the
    /// hands, a hand's points pull the end of the forearm and nothing places the hand, and
    /// the hands were the worst-fitted tenth of the body (wrists 33 mm off on average); in
    /// every iteration, a back frame's arm the coupling had not yet brought to the front
    /// frame's could hold on to the wrong points by its hand (BENCHMARKS.md, "The
    /// hands"). A hand that touches the body stays out and takes its own data points in the
    /// whole joint fit and in each frame's shape stage ([`FitOptions::held_hands_absorb`]).
    pub joint_hand_iterations: usize,
    /// Point-to-point share of the joint fit's pairs (both directions; the independent fits
    /// keep `fit.point_to_point`). Nearest-point pairs pull the surface inwards; once the
    /// independent fits have placed both frames, the joint fit needs less of their sliding
    /// resistance (BENCHMARKS.md's history).
    pub joint_point_to_point: f64,
    /// The joint fit's shape prior s.d., as a multiple of each component's (the independent
    /// fits keep `fit.shape_sd_factor`): the joint fit sees both sides of the person and
    /// needs less of the prior that holds a half view's shape.
    pub joint_shape_sd_factor: f64,
    /// Data points per frame in the joint fit's data-to-model pairs (the independent fits
    /// keep `fit.max_data_points`).
    pub joint_max_data_points: usize,
    /// Weight of a landmark residual (per mm²; a model-to-data pair weighs about 1) in the
    /// rigid and pose stages, when landmarks are given; a tenth of it in the shape stages.
    pub landmark_weight: f64,
    /// Noise-adaptive priors: a frame whose noise ([`frame_noise_mm`]) exceeds this (mm) is
    /// fitted with `fit.data_sigma_mm` times (noise / this)², so noisier data lean more on
    /// the shape and pose priors; the joint fit uses the two frames' mean noise. 0 (the
    /// default) turns it off: on honest Kinect v1 frames (depths on the lattice, 7-10 mm of
    /// noise at 3-3.5 m) raising the priors made the bodies worse against the truth
    /// (BENCHMARKS.md, "Reconstruction defaults").
    pub noise_reference_mm: f64,
    /// Each frame's points are smoothed over this many nearest neighbours before the fits
    /// ([`smooth_points_along_rays`]: each moved along its ray onto its local plane; below 3
    /// off). Nearest-point pairs on a noisy cloud stick to the noise, so the shape prior wins
    /// over a thick shell of evidence; smoothed, the shell is thinner. A Kinect v1's depths
    /// beyond 3 m lie 26-35 mm apart and 8 neighbours (about 15 mm across) mostly lie on one
    /// step: 16 (the neighbour count's and the rays' measurements: BENCHMARKS.md,
    /// "Reconstruction defaults"). The frame's surface spread ([`frame_noise_mm`]) is
    /// measured on the smoothed points.
    pub smooth_neighbours: usize,
    /// Postures the pose stage of each independent fit starts from when a frame has no
    /// landmarks (see [`fit_frame`]); one or none: the starting pose as it is.
    pub posture_starts: Vec<crate::population::posture::Posture>,
    /// S.d. (radians) of each joint angle's change between the two frames in the joint fit
    /// ([`FitOptions::pose_coupling_sd`]): the person turns on the spot holding one posture,
    /// so an arm the back frame cannot see (held in front) follows the front frame instead
    /// of hanging anywhere behind the body. The independent fits stay uncoupled (the
    /// protocol fits each frame on its own first). None: uncoupled.
    pub pose_coupling_sd: Option<f64>,
    pub fit: FitOptions,
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        ReconstructOptions {
            components: 20,
            fit_components: FIT_COMPONENTS,
            pose_iterations: 12,
            shape_iterations: 20,
            joint_iterations: 40,
            joint_hand_iterations: 15,
            joint_point_to_point: 0.03,
            // Chosen with the 100-component space on both validation seeds
            // (BENCHMARKS.md, "The joint fit's prior"; BENCHMARKS.md).
            joint_shape_sd_factor: 1.2,
            joint_max_data_points: 8000,
            landmark_weight: 1.0,
            noise_reference_mm: 0.0,
            smooth_neighbours: 16,
            // The A-pose start reaches arms-down and arms-forward postures; hands on hips
            // needs its own (BENCHMARKS.md, "Reconstruction defaults").
            posture_starts: vec![
                crate::population::posture::Posture::APose,
                crate::population::posture::Posture::HandsOnHips,
            ],
            // About the change a person makes between two frames (a few degrees at the
            // shoulders and elbows); measured: BENCHMARKS.md's history.
            pose_coupling_sd: Some(0.05),
            // Data-to-model pairs weigh 3 (they are what a partial view has: every data
            // point must lie on the model, while model vertices may see data only where the
            // view covers them); a gate that ends at 60 mm and a wider robust loss keep the
            // pairs at the silhouettes, which fix the body's width and depth. The soles are
            // held on the floor (weight 0.3 per sole vertex): without it stature drifts
            // short; knees and ankles keep near their rest angles (a person standing).
            // Measurements: BENCHMARKS.md, "Reconstruction defaults".
            fit: FitOptions {
                data_to_model: 3.0,
                gate_end_mm: 60.0,
                robust_mm: 40.0,
                floor_weight: 0.3,
                standing_sd: Some(0.1),
                // The depth image around the person: where the model may not be (free
                // space) and the outline it must reach; BENCHMARKS.md, "The
                // silhouette" and "The joints" (0.1 since the model's joints are learned).
                free_space_weight: 0.1,
                outline_weight: 0.1,
                // The shape prior's s.d., 0.7 of each component's (FitOptions' 0.5 was set
                // before the silhouette terms and the learned joints; 0.7 gains on both
                // validation seeds, 1.0 no more: BENCHMARKS.md, "The shape prior").
                shape_sd_factor: 0.7,
                ..FitOptions::default()
            },
        }
    }
}

/// The result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Reconstruction {
    pub front: FitState,
    pub back: FitState,
    /// The joint fit: `poses[0]` front, `poses[1]` back.
    pub joint: FitState,
    pub reports: Vec<(String, FitReport)>,
    /// Noise of the front and back data (mm, [`frame_noise_mm`]).
    pub surface_noise_mm: [f64; 2],
    /// Data noise σ the front, back and joint fits ran with (mm, see
    /// [`ReconstructOptions::noise_reference_mm`]).
    pub data_sigma_mm: [f64; 3],
    /// Mean distance (mm) between the front and the back frame's own fits, each in the
    /// standard posture: how far the two frames disagree on the body.
    pub frames_disagree_mm: f64,
    /// What the fits found implausible (frames that look swapped, or of two people).
    pub warnings: Vec<String>,
}

/// Neighbours a point cloud's points (a frame given as a PLY or OBJ, without a depth image)
/// are smoothed over, along their planes' normals ([`smooth_points`]), at most: a cloud's
/// spacing is unknown (a mesh's vertices 15 mm apart, where 16 neighbours span 60 mm), and
/// the rays and the 16 were measured on depth frames.
pub const CLOUD_SMOOTH_NEIGHBOURS: usize = 8;

/// A fit target from a segmented frame, its points smoothed over `smooth` neighbours first
/// (a depth frame's sensor view: [`smooth_points_along_rays`]; else [`smooth_points`] over
/// at most [`CLOUD_SMOOTH_NEIGHBOURS`]; either gives their normals too); below 3 the points
/// as segmented, with
/// the input's normals or, without them, normals from 3D neighbourhoods
/// ([`estimate_normals`]: pixel differences are too noisy at Kinect depths).
pub fn target(s: &Segmented, sensor_view: bool, smooth: usize) -> Result<FrameTarget> {
    let (points, normals) = if smooth >= 3 && sensor_view && s.intrinsics.is_some() {
        smooth_points_along_rays(&s.points, smooth)?
    } else if smooth >= 3 {
        smooth_points(&s.points, smooth.min(CLOUD_SMOOTH_NEIGHBOURS))?
    } else {
        let normals = match &s.normals {
            Some(n) => n.clone(),
            None => estimate_normals(&s.points)?,
        };
        (s.points.clone(), normals)
    };
    let mut t = FrameTarget::new(points, normals, sensor_view)?;
    t.floor = s.floor;
    // A frame segmented from a depth image keeps the image, for the silhouette terms.
    let whole =
        |k: &Intrinsics| s.pixels.len() == t.points.len() && s.depth_mm.len() == k.width * k.height;
    if let Some(k) = s.intrinsics.filter(whole) {
        t.image = Some(super::engine::PixelGrid::new(k, &s.pixels, &s.depth_mm));
    }
    Ok(t)
}

/// How much of a frame a posed model (in the frame's camera coordinates) leaves unexplained
/// (mm²): the mean squared distance, capped at 60 mm, from every 4th data point to the
/// nearest model vertex plus that from each model vertex the sensor would see to the nearest
/// data point. Unlike a fit's energy it does not let a limb escape its data through the
/// distance gate.
pub fn unexplained_mm2(posed: &[Vec3], faces: &[[u32; 3]], t: &FrameTarget) -> Result<f64> {
    const CAP: f64 = 60.0;
    let normals = crate::geometry::mesh::vertex_normals(posed, faces);
    let index = crate::geometry::nearest::PointIndex::new(posed)?;
    let data = t.points.iter().step_by(4);
    let n_data = t.points.len().div_ceil(4).max(1) as f64;
    let d2m: f64 = data
        .map(|q| index.nearest(q).1.min(CAP).powi(2))
        .sum::<f64>()
        / n_data;
    let seen = super::engine::visible_from_origin(posed, &normals);
    let facing: Vec<&Vec3> = posed
        .iter()
        .zip(&seen)
        .filter(|(_, &v)| v)
        .map(|(p, _)| p)
        .collect();
    let m2d = facing
        .iter()
        .map(|p| t.nearest(p).1.min(CAP).powi(2))
        .sum::<f64>()
        / facing.len().max(1) as f64;
    Ok(d2m + m2d)
}

/// An alternative starting posture is kept when it leaves at most this fraction of the
/// first start's unexplained data ([`unexplained_mm2`]).
pub const ALTERNATIVE_START_GAIN: f64 = 0.8;
/// The start facing the other way must explain a frame this much better: on the six
/// fixtures with front and back swapped it reads 0.26-0.76 of the labelled start's
/// unexplained area, on frames given the right way round 1.46 and above (0.99 and above on
/// the 60 validation subjects of `bodyfit validate` and `--seed 31337`).
pub const TURNED_START_GAIN: f64 = 0.85;

/// The front and back frames' own fits differ by more than this (mm per vertex, standard
/// posture): a warning that they may show two people. The fixtures' pairs read 8-23 mm,
/// the validation sets' (seeds 20261217, 31337) at most 27 and 30; a fixture's front with
/// another's back 24-80 mm (so people of a size pass unnoticed).
pub const FRAMES_DISAGREE_MM: f64 = 35.0;

/// Alternative starting postures are tried only when the first start leaves more than this
/// unexplained (mm²; [`unexplained_mm2`]). On the 30 validation subjects every frame whose
/// alternative won read above 740 after the first start; well-fitted frames read 440-700.
pub const ALTERNATIVE_START_ABOVE_MM2: f64 = 700.0;

/// A frame's fit ([`fit_frame`]): the state, the pose and shape stages' reports, and
/// whether the start facing the other way ([`FrameFit::turned`]) won.
pub struct FrameFit {
    pub state: FitState,
    pub pose_report: FitReport,
    pub shape_report: FitReport,
    /// The person faces the other way than the frame's label says (a front frame showing
    /// the back): the turned start explained the frame clearly better.
    pub turned: bool,
}

/// Fit one frame: pose first, then pose, shape and scale. Without landmarks, when the pose
/// stage from the starting pose leaves much of the frame unexplained, it is tried again from
/// each other posture of `opts.posture_starts` (arms and legs set to that posture, a shorter
/// pose stage) and from `turned` (the start facing the other way, when given), and the one
/// that explains the frame clearly better ([`unexplained_mm2`]) is refined and kept.
pub fn fit_frame(
    model: &SScape,
    t: &FrameTarget,
    init: Pose,
    turned: Option<Pose>,
    opts: &ReconstructOptions,
) -> Result<FrameFit> {
    let (mut st, mut r1) = fit_frame_pose(model, t, init.clone(), opts, opts.pose_iterations)?;
    let mut is_turned = false;
    let alternatives =
        t.landmarks.len() < 4 && opts.posture_starts.len() > 1 && model.n_joints() == 25;
    if alternatives {
        let first = unexplained_mm2(&posed_frame(model, &st, 0), &model.faces, t)?;
        if first > ALTERNATIVE_START_ABOVE_MM2 {
            let mut best = first;
            let mut starts: Vec<(Pose, bool)> = opts.posture_starts[1..]
                .iter()
                .map(|&p| {
                    let mut q = init.clone();
                    let a = crate::population::posture::apply(
                        p,
                        &[0.0; 25],
                        &mut crate::rng::Rng::new(0),
                    );
                    q.angles.copy_from_slice(&a[1..]);
                    (q, false)
                })
                .collect();
            starts.extend(turned.map(|q| (q, true)));
            for (q, turn) in starts {
                let (alt, _) = fit_frame_pose(model, t, q, opts, opts.pose_iterations / 2)?;
                let score = unexplained_mm2(&posed_frame(model, &alt, 0), &model.faces, t)?;
                // A limb the frame does not show (arms behind the body in a back view) is no
                // evidence: another posture must explain the frame clearly better.
                let gain = if turn {
                    TURNED_START_GAIN
                } else {
                    ALTERNATIVE_START_GAIN
                };
                if score < gain * best {
                    best = score;
                    st = alt;
                    is_turned = turn;
                }
            }
            if best < first {
                let po = FitOptions {
                    iterations: opts.pose_iterations - opts.pose_iterations / 2,
                    gate_start_mm: 60.0,
                    gate_end_mm: 60.0,
                    landmark_weight: opts.landmark_weight,
                    ..opts.fit.clone()
                };
                r1 = fit(model, std::slice::from_ref(t), &mut st, &po, Free::Pose)?;
            }
        }
    }
    // A hand the pose stage left on the hip takes its own points from here on (the
    // forearm's end would reach over them otherwise).
    let free = free_hands(model, &st);
    let so = FitOptions {
        iterations: opts.shape_iterations,
        gate_start_mm: 60.0,
        gate_end_mm: opts.fit.gate_end_mm,
        landmark_weight: 0.1 * opts.landmark_weight,
        held_hands_absorb: absorbing(opts.fit.held_hands_absorb, free),
        ..opts.fit.clone()
    };
    let r2 = fit(model, std::slice::from_ref(t), &mut st, &so, Free::All)?;
    Ok(FrameFit {
        state: st,
        pose_report: r1,
        shape_report: r2,
        turned: is_turned,
    })
}

/// The frame fitted again ([`fit_frame`], one start) from `other`'s posture (its joint
/// angles on `own`'s rigid placement), or None to keep `own`: kept when `own` leaves more
/// than [`ALTERNATIVE_START_ABOVE_MM2`] of the frame unexplained and the new fit at most
/// [`ALTERNATIVE_START_GAIN`] of that ([`unexplained_mm2`]). A frame's own starts can put a
/// leg over the other leg's points (seen from a side, the feet apart: the true leg's points
/// left unexplained) where the other frame's fit has the legs right.
pub fn from_the_other_posture(
    model: &SScape,
    t: &FrameTarget,
    own: &FrameFit,
    other: &FitState,
    opts: &ReconstructOptions,
) -> Result<Option<FrameFit>> {
    let first = unexplained_mm2(&posed_frame(model, &own.state, 0), &model.faces, t)?;
    if first <= ALTERNATIVE_START_ABOVE_MM2 {
        return Ok(None);
    }
    let mut start = own.state.poses[0].clone();
    start.angles.clone_from(&other.poses[0].angles);
    let one = ReconstructOptions {
        posture_starts: Vec::new(),
        ..opts.clone()
    };
    let alt = fit_frame(model, t, start, None, &one)?;
    let score = unexplained_mm2(&posed_frame(model, &alt.state, 0), &model.faces, t)?;
    Ok(
        (score < ALTERNATIVE_START_GAIN * first).then_some(FrameFit {
            turned: own.turned,
            ..alt
        }),
    )
}

/// The rigid and pose stages of [`fit_frame`] from one start, `pose_iterations` of the pose
/// stage.
fn fit_frame_pose(
    model: &SScape,
    t: &FrameTarget,
    init: Pose,
    opts: &ReconstructOptions,
    pose_iterations: usize,
) -> Result<(FitState, FitReport)> {
    let mut st = FitState {
        shape: vec![0.0; opts.components.min(model.n_components())],
        scale: 1.0,
        poses: vec![init],
    };
    let frames = std::slice::from_ref(t);
    let ro = FitOptions {
        iterations: 8,
        gate_start_mm: 300.0,
        gate_end_mm: 150.0,
        landmark_weight: opts.landmark_weight,
        ..opts.fit.clone()
    };
    fit(model, frames, &mut st, &ro, Free::Rigid)?;
    let po = FitOptions {
        iterations: pose_iterations,
        gate_start_mm: 150.0,
        gate_end_mm: 60.0,
        landmark_weight: opts.landmark_weight,
        ..opts.fit.clone()
    };
    let r1 = fit(model, frames, &mut st, &po, Free::Pose)?;
    Ok((st, r1))
}

/// The whole protocol on two segmented frames (no landmarks).
pub fn reconstruct(
    model: &SScape,
    front: &Segmented,
    back: &Segmented,
    opts: &ReconstructOptions,
) -> Result<Reconstruction> {
    reconstruct_with_landmarks(model, front, back, [&Vec::new(), &Vec::new()], opts)
}

/// The whole protocol on two segmented frames with landmarks placed on each (front, back;
/// each frame's camera coordinates, mm; names the model does not know are ignored, fewer
/// than 4 known ones are not used for the starting pose). Landmarks give the starting pose
/// and a landmark term in every stage (weight `opts.landmark_weight`).
pub fn reconstruct_with_landmarks(
    model: &SScape,
    front: &Segmented,
    back: &Segmented,
    landmarks: [&Landmarks; 2],
    opts: &ReconstructOptions,
) -> Result<Reconstruction> {
    if opts.components > model.n_components() {
        return Err(Error::invalid(format!(
            "{} components asked, the model has {}",
            opts.components,
            model.n_components()
        )));
    }
    // The fits run with `fit_components`; the result keeps the first `components`.
    let k_out = opts.components;
    let run = ReconstructOptions {
        components: fit_space(k_out, opts.fit_components, model),
        ..opts.clone()
    };
    let opts = &run;
    let mut tf = target(front, true, opts.smooth_neighbours)?;
    let mut tb = target(back, true, opts.smooth_neighbours)?;
    tf.landmarks = landmark_pairs(model, landmarks[0]);
    tb.landmarks = landmark_pairs(model, landmarks[1]);
    let init_f = initial_pose_with(model, front, Side::Front, &tf.landmarks)?;
    let init_b = initial_pose_with(model, back, Side::Back, &tb.landmarks)?;
    let landmark_warnings = swapped_landmarks(&tf, &tb, front, back, &init_f, &init_b);
    let noise = [frame_noise_mm(&tf, front), frame_noise_mm(&tb, back)];
    let sigmas = data_sigmas(noise, opts);
    let with_sigma = |s: f64| ReconstructOptions {
        fit: FitOptions {
            data_sigma_mm: s,
            ..opts.fit.clone()
        },
        ..opts.clone()
    };
    // Without landmarks each frame may also start facing the other way: a front and a back
    // given in the wrong order are fitted as what they show, and said to be swapped.
    let turned = |s: &Segmented, side: Side, lm: &[(u32, Vec3)]| {
        (lm.len() < 4).then(|| initial_pose(model, s, side))
    };
    // The two frames' fits are independent: on two threads when there are two (each fit
    // runs as it would alone, so the result does not depend on the thread count).
    let (turned_f, turned_b) = (
        turned(front, Side::Back, &tf.landmarks),
        turned(back, Side::Front, &tb.landmarks),
    );
    let (opts_f, opts_b) = (with_sigma(sigmas[0]), with_sigma(sigmas[1]));
    let (ff, fb) = rayon::join(
        || fit_frame(model, &tf, init_f, turned_f, &opts_f),
        || fit_frame(model, &tb, init_b, turned_b, &opts_b),
    );
    let (ff, fb) = (ff?, fb?);
    // A frame its own fit leaves poorly explained starts once more from the other frame's
    // posture (one person turning on the spot holds one).
    let (ff, fb) = if tf.landmarks.len() < 4 && tb.landmarks.len() < 4 {
        let (a, b) = rayon::join(
            || from_the_other_posture(model, &tf, &ff, &fb.state, &opts_f),
            || from_the_other_posture(model, &tb, &fb, &ff.state, &opts_b),
        );
        (a?.unwrap_or(ff), b?.unwrap_or(fb))
    } else {
        (ff, fb)
    };
    let mut warnings = turned_warnings(ff.turned, fb.turned);
    let (mut sf, f1, f2) = (ff.state, ff.pose_report, ff.shape_report);
    let (mut sb, b1, b2) = (fb.state, fb.pose_report, fb.shape_report);
    let (a, b) = (standard_posture(model, &sf), standard_posture(model, &sb));
    let disagree = a.iter().zip(&b).map(|(p, q)| (p - q).norm()).sum::<f64>() / a.len() as f64;
    warnings.extend(landmark_warnings);
    if disagree > FRAMES_DISAGREE_MM {
        warnings.push(format!(
            "the front and back frames' own fits differ by {disagree:.0} mm per vertex (one person's two frames: 8-23 mm on the fixtures): are they one person, in one posture?"
        ));
    }
    let (mut joint, jo) = joint_start(&sf, &sb, sigmas[2], opts);
    let j = joint_fit(
        model,
        &[tf, tb],
        &mut joint,
        &jo,
        opts.joint_hand_iterations,
    )?;
    for st in [&mut sf, &mut sb, &mut joint] {
        st.shape.truncate(k_out);
    }
    Ok(Reconstruction {
        front: sf,
        back: sb,
        joint,
        reports: vec![
            ("front_pose".into(), f1),
            ("front_shape".into(), f2),
            ("back_pose".into(), b1),
            ("back_shape".into(), b2),
            ("joint".into(), j),
        ],
        surface_noise_mm: noise,
        data_sigma_mm: sigmas,
        frames_disagree_mm: disagree,
        warnings,
    })
}

/// Warnings for landmarks that set a start facing the wrong way: a front frame's landmarks
/// that turn the person away from the sensor (or a back frame's towards it) belong to the
/// other frame.
fn swapped_landmarks(
    tf: &FrameTarget,
    tb: &FrameTarget,
    front: &Segmented,
    back: &Segmented,
    init_f: &Pose,
    init_b: &Pose,
) -> Vec<String> {
    let mut warnings = Vec::new();
    for (name, t, s, init, side) in [
        ("front", tf, front, init_f, Side::Front),
        ("back", tb, back, init_b, Side::Back),
    ] {
        if t.landmarks.len() >= 4 && faces_sensor(init, s) != (side == Side::Front) {
            warnings.push(format!(
                "the {name} frame's landmarks turn the person {} the sensor: are the front and back landmark files swapped?",
                if side == Side::Front { "away from" } else { "towards" }
            ));
        }
    }
    warnings
}

/// A frame's noise (mm): the larger of its surface's spread about local planes
/// ([`FrameTarget::surface_noise_mm`], on `t`'s smoothed points) and its depth lattice's
/// noise ([`super::engine::depth_lattice_noise_mm`], on `s`'s points as read).
pub fn frame_noise_mm(t: &FrameTarget, s: &Segmented) -> f64 {
    t.surface_noise_mm()
        .max(super::engine::depth_lattice_noise_mm(&s.points))
}

/// The data σ of the front, back and joint fits: the option's σ, raised with the square of
/// each frame's surface noise above the reference noise (the joint fit: their mean).
fn data_sigmas(noise: [f64; 2], opts: &ReconstructOptions) -> [f64; 3] {
    let sigma = |n: f64| {
        let r = opts.noise_reference_mm;
        let f = if r > 0.0 {
            (n / r).max(1.0).powi(2)
        } else {
            1.0
        };
        opts.fit.data_sigma_mm * f
    };
    [
        sigma(noise[0]),
        sigma(noise[1]),
        sigma(0.5 * (noise[0] + noise[1])),
    ]
}

/// What the frames' own fits say about their order: a frame fitted turned shows the other
/// side.
fn turned_warnings(front_turned: bool, back_turned: bool) -> Vec<String> {
    match (front_turned, back_turned) {
        (true, true) => vec![
            "the front frame shows the person's back and the back frame the front: the two look swapped (fitted as they are)".to_string(),
        ],
        (true, false) => vec![
            "the front frame shows the person's back, as does the back frame: two views of one side do not observe the body's depth".to_string(),
        ],
        (false, true) => vec![
            "the back frame shows the person's front, as does the front frame: two views of one side do not observe the body's depth".to_string(),
        ],
        (false, false) => Vec::new(),
    }
}

/// The joint fit's start (the mean of the frames' shapes and scales, each frame's pose) and
/// options (data σ `sigma`).
fn joint_start(
    sf: &FitState,
    sb: &FitState,
    sigma: f64,
    opts: &ReconstructOptions,
) -> (FitState, FitOptions) {
    let shape: Vec<f64> = sf
        .shape
        .iter()
        .zip(&sb.shape)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let joint = FitState {
        shape,
        scale: 0.5 * (sf.scale + sb.scale),
        poses: vec![sf.poses[0].clone(), sb.poses[0].clone()],
    };
    let jo = FitOptions {
        iterations: opts.joint_iterations,
        gate_start_mm: 60.0,
        gate_end_mm: opts.fit.gate_end_mm,
        landmark_weight: 0.1 * opts.landmark_weight,
        data_sigma_mm: sigma,
        point_to_point: opts.joint_point_to_point,
        point_to_point_data: opts.joint_point_to_point,
        pose_coupling_sd: opts.pose_coupling_sd,
        shape_sd_factor: opts.joint_shape_sd_factor,
        max_data_points: opts.joint_max_data_points,
        ..opts.fit.clone()
    };
    (joint, jo)
}

/// The joint fit: `opts.iterations` in all, the last `hand_iterations` of them with the hands
/// that are clear of the body (see [`ReconstructOptions::joint_hand_iterations`]).
fn joint_fit(
    model: &SScape,
    frames: &[FrameTarget],
    st: &mut FitState,
    opts: &FitOptions,
    hand_iterations: usize,
) -> Result<FitReport> {
    let late = hand_iterations.min(opts.iterations.saturating_sub(1));
    // A hand on the hip is left out and takes its own data points, so that they do not pull
    // the forearm's end over them (BENCHMARKS.md, "Hands on the hips").
    let early = FitOptions {
        iterations: opts.iterations - late,
        held_hands_absorb: absorbing(opts.held_hands_absorb, free_hands(model, st)),
        ..opts.clone()
    };
    let mut report = fit(model, frames, st, &early, Free::All)?;
    if late > 0 {
        // With no hand clear of the body this is the joint fit going on as before.
        let free = free_hands(model, st);
        let with_hands = FitOptions {
            iterations: late,
            hands: [opts.hands[0] || free[0], opts.hands[1] || free[1]],
            held_hands_absorb: absorbing(opts.held_hands_absorb, free),
            ..opts.clone()
        };
        report.append(fit(model, frames, st, &with_hands, Free::All)?);
    }
    Ok(report)
}

/// The standard-posture mesh of a fitted state (zero pose, the fitted scale), N vertices mm.
pub fn standard_posture(model: &SScape, st: &FitState) -> Vec<Vec3> {
    let mut p = model.zero_pose();
    p.scale = st.scale;
    model.posed(&st.shape, &p)
}

/// The posed mesh of frame `f` of a fitted state.
pub fn posed_frame(model: &SScape, st: &FitState, f: usize) -> Vec<Vec3> {
    let p = Pose {
        scale: st.scale,
        ..st.poses[f].clone()
    };
    model.posed(&st.shape, &p)
}
