//! The fitting engine: Levenberg-Marquardt on the model's analytic Jacobians, inside an
//! iterative-closest-point loop.
//!
//! Energy, for frames f with poses θ_f, a shared shape φ (K components) and scale s:
//!
//! `E = Σ_f Σ_pairs ρ(|v_i(φ, s, θ_f) - q|²) + w_φ Σ_k φ_k² / λ_k + w_θ Σ angles² +
//!      ((s - 1) / σ_s)² + w_l Σ_landmarks |v_k - l|²`
//!
//! Pairs are model-to-data (each usable model vertex and its nearest data point) and
//! data-to-model (each data point and its nearest usable model vertex; this matters for
//! partial views); a pair counts only within the current distance gate and when normals
//! agree within 60 degrees. Usable vertices: a subsample of the template without the hands;
//! for a sensor frame also only those facing the sensor and not occluded (a splatted depth
//! buffer of the model's own vertices). ρ is a Geman-McClure-like reweighting (IRLS).
//! Pairs sharing a vertex are merged into one weighted residual (exact for the quadratic).

use crate::error::{Error, Result};
use crate::geometry::mesh::{Adjacency, VertexFaces};
use crate::geometry::nearest::PointIndex;
use crate::geometry::Vec3;
use crate::model::{Jacobian, Pose, Region, SScape};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Data for one frame (a depth view or a full scan), in that frame's coordinates (mm).
pub struct FrameTarget {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    index: PointIndex,
    /// True for a sensor view in camera coordinates (sensor at the origin, looking along +z):
    /// then only model vertices the sensor can see are matched.
    pub sensor_view: bool,
    /// Landmarks: (model vertex, position mm).
    pub landmarks: Vec<(u32, Vec3)>,
    /// The floor the person stands on, `(n, d)`: height above it `n·p - d` (mm, `n` unit,
    /// pointing up). With `FitOptions::floor_weight` the model's soles are held on it.
    pub floor: Option<(Vec3, f64)>,
    /// The depth image the points came from, when they came from one: what the sensor saw
    /// around the person, for the silhouette terms (`FitOptions::free_space_weight`,
    /// `FitOptions::outline_weight`). None for a point cloud.
    pub image: Option<PixelGrid>,
}

/// A depth image around a frame's data points (the person's pixels): which point each
/// pixel holds, the depth the sensor read there, for each pixel where it read something
/// other than the person (free space up to that depth) the nearest pixel that is the
/// person's or has no reading, and the person's silhouette pixels.
pub struct PixelGrid {
    pub intrinsics: crate::sensor::camera::Intrinsics,
    /// Per pixel (row-major), the index of its data point, `u32::MAX` for none.
    point_of: Vec<u32>,
    /// Per pixel, its depth (mm; 0 without a reading).
    depth_mm: Vec<f32>,
    /// Per pixel, the nearest pixel that is not free (itself when it is not), within
    /// [`FREE_SPACE_REACH_PX`]; `u32::MAX` beyond.
    nearest_held: Vec<u32>,
    /// Pixels of the person's points with a 4-neighbour in the image that is not the
    /// person's: the silhouette the data reach.
    boundary: Vec<u32>,
}

/// How far (pixels) the free-space term looks for the person's silhouette: a model vertex
/// farther outside it is left to the data pairs (an arm fitted somewhere else entirely).
pub const FREE_SPACE_REACH_PX: usize = 10;

/// How far (mm) in front of what the sensor read a model vertex may lie before the
/// free-space term acts: about three times Kinect v1's depth step at 3 m, so a vertex
/// in the noise of the person's own surface is left to the data pairs.
pub const FREE_SPACE_MARGIN_MM: f64 = 20.0;

/// How far (pixels) beyond the centre of the silhouette's pixel the free-space term puts a
/// vertex over the background: the pixel's outer edge. The outermost person pixel's centre
/// lies on average half a pixel inside the true outline; pulled to the centre, the head's
/// top and the body's sides came in by that much (docs/true-body.md, "The floor and the
/// free space's half pixel").
pub const FREE_SPACE_EDGE_PX: f64 = 0.5;

/// How far (pixels) from a silhouette pixel of the person the outline term looks for the
/// model's outline.
pub const OUTLINE_GATE_PX: f64 = 4.0;

/// How far (pixels) beyond the centre of a silhouette pixel the outline term puts a trunk,
/// head or leg vertex it pulls out, along the vertex's normal in the image: where the true
/// outline lies on average. On Kinect v1 frames the trunk's true outline lies 0.95 px
/// beyond the centre of its outermost person pixel (the pixels beyond read nothing at the
/// sensor's grazing limit, or the jittered rays missed), on v2 frames 0.65-0.82 px; half a
/// pixel would hold if the outline were only quantised (docs/true-body.md, "The outline's
/// 0.8 pixel"). At the centre, the trunks whose sides the frames show (arms held away) came
/// out 6-10 mm too narrow at the chest and waist. An arm's or a hand's target stays at the
/// centre: the Kinect v1 arms already lie about 2 mm outside the truth where they face the
/// camera, and moved out too the v1 bodies came out 2% too large. So does a body vertex's
/// where an arm's or a hand's outline lies within [`OUTLINE_GATE_PX`] of the pixel, which
/// may then be the arm's: with the hands on the hips the waist's silhouette is mostly the
/// forearms' (docs/true-body.md, "The outline's outer half pixel").
pub const OUTLINE_EDGE_PX: f64 = 0.8;

/// How far (pixels) inside a silhouette pixel's centre the model's outline must lie before
/// the outline term pulls it out, for the trunk clear of the arms: none, the pixel's centre
/// read the person (its ray met the body), so an outline inside it is wrong. The rest wait
/// for half a pixel ([`OUTLINE_SLACK_PX`]).
pub const OUTLINE_TRUNK_SLACK_PX: f64 = 0.0;

/// [`OUTLINE_TRUNK_SLACK_PX`] for the head, the legs, the arms and the hands, and for the
/// trunk where an arm's outline is near: half a pixel.
/// The legs' and arms' surfaces facing a Kinect v1 already lie about 1 mm outside the truth,
/// and pulled out from the pixel's centre the legs grew further and the bodies came out
/// 1.5% too large (docs/true-body.md, "The outline's 0.8 pixel").
pub const OUTLINE_SLACK_PX: f64 = 0.5;

/// What the outline term does with a model vertex's outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OutlineKind {
    /// The trunk: pulled out to [`OUTLINE_EDGE_PX`] beyond the pixel's centre (or to the
    /// centre with an arm's outline near) once inside it by [`OUTLINE_TRUNK_SLACK_PX`].
    Trunk,
    /// The head and the legs: as the trunk, once inside by [`OUTLINE_SLACK_PX`].
    HeadOrLeg,
    /// An arm or a matched hand: pulled out to the pixel's centre.
    Limb,
    /// A hand the fit does not match ([`PairAids::held_hands`]): takes the pixels its
    /// outline is nearest (so they do not pull the forearm or the hip out) without being
    /// moved.
    Held,
}

impl OutlineKind {
    /// The trunk, the head or a leg (pulled out beyond the pixel's centre).
    fn is_body(self) -> bool {
        matches!(self, OutlineKind::Trunk | OutlineKind::HeadOrLeg)
    }
}

/// The vertices the silhouette terms move, chosen once per fit.
struct Silhouette {
    /// Free space: the trunk, head and legs (vertices whose dominant joint is not a
    /// shoulder, elbow or wrist, hands excluded). An arm's or a hand's vertices outside
    /// the silhouette were mostly the fingers and the forearm held a little off, and
    /// pulling them in shortened the arms by 15-25 mm.
    trunk: Vec<u32>,
    /// The outline: the usable vertices and the hands. A hand's outline takes the hand's
    /// silhouette pixels (so they do not pull the forearm or the hip out).
    outline: Vec<u32>,
    /// Per vertex, what its outline does. Held: the vertices of a hand the fit does not
    /// match. A matched hand (in a reconstruction, each hand clear of the body in the joint
    /// fit's last iterations) is moved to its own silhouette like an arm: its place across
    /// the image is what the frame shows best (docs/true-body.md, "The hands' outline").
    kinds: Vec<OutlineKind>,
}

/// What the pairs of one fit use besides the model and the frame, built once per fit.
struct PairAids {
    /// With `FitOptions::surface_pairs`.
    rings: Option<Rings>,
    /// With a silhouette weight, in a shape stage, for frames with a depth image.
    silhouette: Option<Silhouette>,
    /// The vertices (the fit's stride) of the hands it does not match (`FitOptions::hands`)
    /// on the sides `FitOptions::held_hands_absorb` names: they take their own data points.
    sinks: Vec<u32>,
    /// Per vertex (empty when no side absorbs): the end of an absorbing side's forearm
    /// ([`wrist_band`]), which takes no data-to-model pairs.
    wrist_band: Vec<bool>,
}

impl PairAids {
    /// For a fit of `frames` with `opts` freeing `free`, whose vertices are `usable`. The
    /// silhouette terms only if one is on, the stage fits the shape and some frame has its
    /// depth image.
    fn new(
        model: &SScape,
        frames: &[FrameTarget],
        usable: &[u32],
        opts: &FitOptions,
        free: Free,
    ) -> PairAids {
        // Every hand's vertices at the fit's stride; those not usable are the held hands'.
        let outline = usable_vertices(model, opts.vertex_stride, [true; 2]);
        let held_hands: Vec<u32> = outline
            .iter()
            .copied()
            .filter(|i| usable.binary_search(i).is_err())
            .collect();
        let on = opts.free_space_weight > 0.0 || opts.outline_weight > 0.0;
        let silhouette = (on && free == Free::All && frames.iter().any(|f| f.image.is_some()))
            .then(|| Silhouette::new(model, usable, outline, &held_hands));
        let sinks: Vec<u32> = held_hands
            .iter()
            .copied()
            .filter(|&i| opts.held_hands_absorb[hand_side(model, i as usize)])
            .collect();
        let wrist_band = if sinks.is_empty() {
            Vec::new()
        } else {
            wrist_band(model, opts.held_hands_absorb)
        };
        PairAids {
            rings: opts.surface_pairs.then(|| Rings::new(model)),
            silhouette,
            sinks,
            wrist_band,
        }
    }
}

/// How far (mm, in the mean shape) from a held hand's wrist the forearm's end takes no
/// data-to-model pairs (see [`FitOptions::held_hands_absorb`]).
pub const WRIST_BAND_MM: f64 = 60.0;

/// Per vertex: the arm vertices outside the hands within [`WRIST_BAND_MM`] of the wrist
/// (the joint most of the side's hand vertices follow, at its rest position) of each side
/// `sides` names (`[left, right]`), in the mean shape.
pub fn wrist_band(model: &SScape, sides: [bool; 2]) -> Vec<bool> {
    use crate::measure::Part;
    let n = model.n_vertices();
    let parts: Vec<Part> = (0..n).map(|i| Part::of_vertex(model, i)).collect();
    let mut band = vec![false; n];
    for (side, part) in [Part::LeftArm, Part::RightArm].into_iter().enumerate() {
        if !sides[side] {
            continue;
        }
        let mut votes = vec![0usize; model.n_joints()];
        for i in (0..n).filter(|&i| parts[i] == part && model.regions[i] == Region::Hands) {
            votes[model.weights.dominant(i)] += 1;
        }
        let Some((wrist, _)) = votes.iter().enumerate().max_by_key(|v| *v.1) else {
            continue;
        };
        if votes[wrist] == 0 {
            continue;
        }
        let w = model.skeleton.joints[wrist].rest;
        for i in (0..n).filter(|&i| parts[i] == part && model.regions[i] != Region::Hands) {
            let p = Vec3::new(
                model.mean[3 * i],
                model.mean[3 * i + 1],
                model.mean[3 * i + 2],
            );
            band[i] = (p - w).norm() < WRIST_BAND_MM;
        }
    }
    band
}

/// The vertices of `list` that `vis` (per vertex, if any) says are visible.
fn visible_of(list: &[u32], vis: Option<&[bool]>) -> Vec<u32> {
    list.iter()
        .copied()
        .filter(|&i| vis.is_none_or(|v| v[i as usize]))
        .collect()
}

impl Silhouette {
    /// `usable`: the fit's vertices ([`usable_vertices`] with its stride and the hands it
    /// matches); `outline`: the same with every hand; `held_hands`: those of `outline` not
    /// usable.
    fn new(model: &SScape, usable: &[u32], outline: Vec<u32>, held_hands: &[u32]) -> Silhouette {
        let mut kinds: Vec<OutlineKind> = (0..model.n_vertices())
            .map(|i| match crate::measure::Part::of_vertex(model, i) {
                p if p.is_arm() => OutlineKind::Limb,
                crate::measure::Part::Trunk if model.regions[i] != Region::Head => {
                    OutlineKind::Trunk
                }
                _ => OutlineKind::HeadOrLeg,
            })
            .collect();
        for &i in held_hands {
            kinds[i as usize] = OutlineKind::Held;
        }
        // The free space's vertices: the usable ones outside the arms and hands.
        let trunk = usable
            .iter()
            .copied()
            .filter(|&i| kinds[i as usize].is_body())
            .collect();
        Silhouette {
            trunk,
            outline,
            kinds,
        }
    }
}

impl PixelGrid {
    /// The grid of `pixels` (each data point's pixel index, row-major) in the depth image
    /// `depth_mm` (mm, 0 without a reading; row-major, `k.width * k.height`, missing values
    /// read as no reading).
    pub fn new(
        k: crate::sensor::camera::Intrinsics,
        pixels: &[usize],
        depth_mm: &[f32],
    ) -> PixelGrid {
        let (w, h) = (k.width, k.height);
        let mut point_of = vec![u32::MAX; w * h];
        for (j, &p) in pixels.iter().enumerate() {
            if p < point_of.len() {
                point_of[p] = j as u32;
            }
        }
        // Multi-source breadth-first search from the held pixels (the person's, or no
        // reading), 8-neighbours, each pixel taking its first-reached source.
        let mut nearest_held = vec![u32::MAX; w * h];
        let mut dist = vec![u16::MAX; w * h];
        let mut queue = std::collections::VecDeque::new();
        for i in 0..w * h {
            if point_of[i] != u32::MAX || depth_mm.get(i).is_none_or(|&d| d <= 0.0) {
                nearest_held[i] = i as u32;
                dist[i] = 0;
                queue.push_back(i);
            }
        }
        while let Some(i) = queue.pop_front() {
            if dist[i] as usize >= FREE_SPACE_REACH_PX {
                continue;
            }
            let (u, v) = ((i % w) as isize, (i / w) as isize);
            for (du, dv) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, 1),
                (-1, 1),
                (1, -1),
            ] {
                let (uu, vv) = (u + du, v + dv);
                if uu < 0 || vv < 0 || uu >= w as isize || vv >= h as isize {
                    continue;
                }
                let j = vv as usize * w + uu as usize;
                if dist[j] == u16::MAX {
                    dist[j] = dist[i] + 1;
                    nearest_held[j] = nearest_held[i];
                    queue.push_back(j);
                }
            }
        }
        let mut boundary = Vec::new();
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                if point_of[i] == u32::MAX {
                    continue;
                }
                // Beyond the image's edge is not known to be free: a body cut off by the
                // frame has no silhouette there.
                let out = |uu: isize, vv: isize| {
                    uu >= 0
                        && vv >= 0
                        && uu < w as isize
                        && vv < h as isize
                        && point_of[vv as usize * w + uu as usize] == u32::MAX
                };
                let (ui, vi) = (u as isize, v as isize);
                if out(ui - 1, vi) || out(ui + 1, vi) || out(ui, vi - 1) || out(ui, vi + 1) {
                    boundary.push(i as u32);
                }
            }
        }
        PixelGrid {
            intrinsics: k,
            point_of,
            depth_mm: (0..w * h)
                .map(|i| depth_mm.get(i).copied().unwrap_or(0.0))
                .collect(),
            nearest_held,
            boundary,
        }
    }

    /// The pixel `p` (camera frame, mm) projects to, if inside the image.
    fn pixel(&self, p: &Vec3) -> Option<usize> {
        let k = &self.intrinsics;
        let (u, v) = k.project(p)?;
        let (u, v) = (u.round(), v.round());
        if u < 0.0 || v < 0.0 || u >= k.width as f64 || v >= k.height as f64 {
            return None;
        }
        Some(v as usize * k.width + u as usize)
    }
}

impl FrameTarget {
    /// A frame from points and normals (same length, at least 100 points).
    pub fn new(points: Vec<Vec3>, normals: Vec<Vec3>, sensor_view: bool) -> Result<FrameTarget> {
        if points.len() < 100 || normals.len() != points.len() {
            return Err(Error::invalid(format!(
                "a fit needs at least 100 points with normals, got {}",
                points.len()
            )));
        }
        if points.iter().any(|p| !crate::geometry::mesh::all_finite(p)) {
            return Err(Error::invalid("fit target has non-finite points"));
        }
        let index = PointIndex::new(&points)?;
        Ok(FrameTarget {
            points,
            normals,
            index,
            sensor_view,
            landmarks: Vec::new(),
            floor: None,
            image: None,
        })
    }

    /// The data point nearest to `q`: its index and distance (mm).
    pub fn nearest(&self, q: &Vec3) -> (usize, f64) {
        self.index.nearest(q)
    }

    /// The data's surface noise (mm): the median, over every 7th point, of the RMS distance
    /// of its 32 nearest neighbours from their best-fitting plane. Close below the s.d. of
    /// noise along the normal while that is small against the neighbourhood (3 mm on a 4 mm
    /// grid: 2.6), growing more slowly beyond (8 mm: 5.0); figures on Kinect frames in
    /// BENCHMARKS.md, "Reconstruction defaults".
    pub fn surface_noise_mm(&self) -> f64 {
        let mut r: Vec<f64> = self
            .points
            .iter()
            .step_by(7)
            .map(|p| {
                let nb: Vec<Vec3> = self
                    .index
                    .nearest_n(p, 32)
                    .into_iter()
                    .map(|(i, _)| self.points[i])
                    .collect();
                let (_, e) = super::segment::principal_axes(&nb, 1);
                e.eigenvalues.min().max(0.0).sqrt()
            })
            .collect();
        r.sort_by(f64::total_cmp);
        r[r.len() / 2]
    }
}

/// The noise a depth lattice adds (mm): a sensor that reads depths only on a lattice (a
/// Kinect v1: raw disparity in integer units, depths 18 mm apart at 2.5 m, 26 mm at 3 m)
/// errs uniformly within a step, s.d. step / sqrt(12). The step is the median gap between
/// consecutive lattice depths: the distinct depths (`z`, mm, to 0.01 mm) of `points` that at
/// least 3 of them and 1 in 2,000 share (a flying pixel's depth between two surfaces is its
/// own). 0 for depths that are not quantised (an EXR frame's, a cloud's); a 16-bit PNG's mm
/// steps read 0.29. A neighbourhood's plane spread ([`FrameTarget::surface_noise_mm`])
/// misses the lattice wherever the neighbourhood lies within one step: on Kinect v1 frames
/// beyond 3 m it reads 0.
pub fn depth_lattice_noise_mm(points: &[Vec3]) -> f64 {
    let mut z: Vec<i64> = points
        .iter()
        .filter(|p| p.z.is_finite())
        .map(|p| (p.z * 100.0).round() as i64)
        .collect();
    z.sort_unstable();
    let least = (z.len() / 2000).max(3);
    let levels: Vec<i64> = z
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() >= least)
        .map(|run| run[0])
        .collect();
    let mut gaps: Vec<i64> = levels.windows(2).map(|w| w[1] - w[0]).collect();
    if gaps.is_empty() {
        return 0.0;
    }
    gaps.sort_unstable();
    gaps[gaps.len() / 2] as f64 / 100.0 / 12f64.sqrt()
}

/// Settings of a fit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FitOptions {
    /// Outer (correspondence) iterations.
    pub iterations: usize,
    /// Distance gate, from `gate_start_mm` to `gate_end_mm` over the iterations.
    pub gate_start_mm: f64,
    pub gate_end_mm: f64,
    /// Largest angle between model and data normals of a pair (degrees).
    pub max_normal_deg: f64,
    /// Scale of the robust loss (mm).
    pub robust_mm: f64,
    /// Weight of the data-to-model pairs relative to model-to-data.
    pub data_to_model: f64,
    /// The priors, as in a Gaussian model with data noise `data_sigma_mm` per pair: shape
    /// coefficients with s.d. `shape_sd_factor` times their eigenvalue's, joint angles with
    /// s.d. `angle_sd` (radians) about the rest posture, scale with s.d. `scale_sd` about 1.
    pub data_sigma_mm: f64,
    pub shape_sd_factor: f64,
    pub angle_sd: f64,
    /// S.d. (radians) of the knees' and ankles' angles about the rest posture instead of
    /// `angle_sd`, for a person standing: knees straight, feet flat. A depth frame hardly
    /// tells a slight crouch from a taller body standing straight (the head and the soles
    /// stay where they are), so without it the fit bent knees and ankles and made the
    /// body's standard posture 15-60 mm too tall or too short on some subjects
    /// (docs/true-body.md).
    pub standing_sd: Option<f64>,
    /// S.d. (radians) of each joint angle's change from one frame to the next, when given:
    /// one person turning on the spot holds one posture, and what a frame cannot see (arms
    /// held in front, seen from behind) follows the frame that sees it.
    pub pose_coupling_sd: Option<f64>,
    pub scale_sd: f64,
    /// Weight of a landmark residual (per mm²).
    pub landmark_weight: f64,
    /// Use every `vertex_stride`-th template vertex.
    pub vertex_stride: usize,
    /// Data points used for data-to-model pairs (a stride over the data).
    pub max_data_points: usize,
    /// Stop when the energy changes by less than this fraction between iterations.
    pub tolerance: f64,
    /// Largest |angle| of any joint (radians).
    pub angle_limit: f64,
    /// Each frame's data term is normalised to this many pairs (dense samples of one surface
    /// are not independent evidence; this fixes the balance of data and priors whatever the
    /// point count).
    pub effective_pairs: f64,
    /// Fit the global scale too. Off by default: the shape space already spans body size,
    /// and a free scale trades off against the first components (a flat valley the priors
    /// resolve only slowly).
    pub free_scale: bool,
    /// Match the model's left and right hand vertices too (off: the paper's release
    /// excludes hands, whose scans are poor; on for clean synthetic scans, and for each hand
    /// clear of the body in the last iterations of a reconstruction's joint fit).
    pub hands: [bool; 2],
    /// Weight (per mm², as one data pair) of each floor-contact pair: the model's lowest
    /// foot vertices (within [`FLOOR_BAND_MM`] of the lowest) are pulled together until the
    /// lowest is on the frame's floor plane, from above or below, when the frame has one. 0:
    /// no floor term.
    pub floor_weight: f64,
    /// Share of point-to-point in each pair's residual (the rest is point-to-plane, along
    /// the normal `data_normals` chooses). More point-to-point makes
    /// depth fits thinner (docs/true-body.md).
    pub point_to_point: f64,
    /// Point-to-point share of the data-to-model pairs (see `point_to_point`).
    pub point_to_point_data: f64,
    /// Model-to-data pairs measure along the data point's normal (true) or along the model
    /// vertex's (false). A depth frame's normals are estimated from noisy neighbours, and
    /// the plane distance along a noisy normal is partly a point distance, which pulls the
    /// surface inwards as point-to-point pairs do (docs/true-body.md).
    pub data_normals: bool,
    /// Data-to-model pairs aim at the model's surface, not at the vertex's tangent plane.
    /// A data point paired with a vertex some way off lies below that vertex's tangent
    /// plane on a convex surface (by about r²/2R at a distance r on a radius R), so plane
    /// pairs pull the surface inwards; with this on, each pair's target is moved along the
    /// vertex normal by the model surface's offset from the tangent plane at the point's
    /// foot (the closest point of the triangles around the vertex).
    pub surface_pairs: bool,
    /// Model-to-data pairs by projection, for frames with a depth image: a visible vertex
    /// pairs with the data point the sensor read at the vertex's own pixel (projective
    /// association, as depth-image trackers pair), the nearest data point only where that
    /// pixel holds none of the person's. A depth sensor's error lies along the pixel's
    /// ray; which point of a noisy cloud (a Kinect v1's readings 18-26 mm apart in depth)
    /// lies nearest a vertex depends on that error, the point at its pixel does not.
    pub projective_pairs: bool,
    /// Weight (per vertex, beside the data term's [`FitOptions::effective_pairs`]) of the
    /// free-space term, in stages that fit the shape, for frames with a depth image: a
    /// visible trunk, head or leg vertex over a pixel where the sensor read a surface more
    /// than [`FREE_SPACE_MARGIN_MM`] behind it cannot be there. In front of the person's
    /// own surface it is pulled back along its ray; over the background (the wall, the
    /// floor) it is pulled sideways, at its depth, to the ray through the outer edge
    /// ([`FREE_SPACE_EDGE_PX`]) of the nearest pixel that is the person's or has no reading,
    /// within [`FREE_SPACE_REACH_PX`]. 0: off.
    pub free_space_weight: f64,
    /// Weight (per silhouette pixel) of the outline term, in stages that fit the shape, for
    /// frames with a depth image: each pixel of the person's silhouette (a person pixel
    /// beside one that is not) lies inside the model's outline. Where it lies outside,
    /// the nearest model outline vertex (normal across the ray) within [`OUTLINE_GATE_PX`]
    /// is pulled out to the pixel's ray at its depth. The data stop at the sensor's grazing
    /// limit, short of the silhouette, and without this the fitted trunk came out 4-11 mm
    /// too narrow and too thin (docs/true-body.md, "The silhouette"). 0: off.
    pub outline_weight: f64,
    /// Per side (`[left, right]`): a hand the fit does not match (`hands`) still takes its
    /// own data points: a data point nearer to one of its visible vertices than to any
    /// matched vertex pairs with nothing (in the data-to-model pairs), and the forearm's end
    /// ([`wrist_band`]) takes none, so a hand's points do not pull the forearm's end or the
    /// hip under it (without the band the forearm's end reached over the hand's points and
    /// pushed the model's hand on). Off by default: early in a fit the model's hand can lie
    /// where the forearm's points are. A reconstruction turns it on for a hand that touches
    /// the body, on the hip (docs/true-body.md, "Hands on the hips").
    pub held_hands_absorb: [bool; 2],
}

/// Foot vertices this close (mm) above the model's lowest one are its soles on the floor.
pub const FLOOR_BAND_MM: f64 = 10.0;

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            iterations: 30,
            gate_start_mm: 150.0,
            gate_end_mm: 40.0,
            max_normal_deg: 60.0,
            robust_mm: 25.0,
            data_to_model: 1.0,
            data_sigma_mm: 10.0,
            shape_sd_factor: 0.5,
            angle_sd: 0.3,
            standing_sd: None,
            pose_coupling_sd: None,
            scale_sd: 0.02,
            landmark_weight: 0.0,
            vertex_stride: 2,
            max_data_points: 4000,
            tolerance: 1e-4,
            angle_limit: 1.6,
            free_scale: false,
            effective_pairs: 1000.0,
            hands: [false; 2],
            floor_weight: 0.0,
            point_to_point: 0.1,
            point_to_point_data: 0.1,
            data_normals: false,
            surface_pairs: true,
            projective_pairs: true,
            free_space_weight: 0.0,
            outline_weight: 0.0,
            held_hands_absorb: [false; 2],
        }
    }
}

/// Shape components a fit runs with when the result keeps `components` and the fit may use
/// up to `fit_components` (a richer space whose result is truncated; see
/// `ReconstructOptions::fit_components`): at least the kept ones, at most the model's.
pub fn fit_space(components: usize, fit_components: usize, model: &SScape) -> usize {
    fit_components.max(components).min(model.n_components())
}

/// What is being fitted: which parameter blocks are free.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Free {
    /// Global rotation and translation of each frame only.
    Rigid,
    /// Poses only (shape and scale fixed).
    Pose,
    /// Poses, shape and scale.
    All,
}

/// The parameters: a shared shape (K) and scale, one pose per frame.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FitState {
    pub shape: Vec<f64>,
    pub scale: f64,
    pub poses: Vec<Pose>,
}

impl FitState {
    fn pose_with_scale(&self, f: usize) -> Pose {
        Pose {
            scale: self.scale,
            ..self.poses[f].clone()
        }
    }
}

/// Summary of a fit.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    pub iterations: usize,
    pub energy: Vec<f64>,
    /// Mean distance (mm) of the matched model-to-data pairs at the end, per frame.
    pub mean_pair_mm: Vec<f64>,
    /// Matched pairs at the end, per frame.
    pub pairs: Vec<usize>,
    pub converged: bool,
    pub seconds: f64,
}

impl FitReport {
    /// `next`, a fit that went on from where this one stopped, appended: iterations, energies
    /// and times add up; the pairs and convergence are the last fit's.
    pub fn append(&mut self, next: FitReport) {
        self.iterations += next.iterations;
        self.energy.extend(next.energy);
        self.mean_pair_mm = next.mean_pair_mm;
        self.pairs = next.pairs;
        self.converged = next.converged;
        self.seconds += next.seconds;
    }
}

/// The data term of one vertex as a quadratic form: `E_i(v) = vᵀ A v - 2 bᵀ v + c`, the sum
/// of its pairs' `w ((1 - α) (n · (v - q))² + α |v - q|²)` (point-to-plane with a little
/// point-to-point).
#[derive(Clone, Copy)]
struct Quad {
    a: nalgebra::Matrix3<f64>,
    b: Vec3,
    c: f64,
    /// The summed weight of its pairs.
    w: f64,
}

impl Quad {
    fn zero() -> Quad {
        Quad {
            a: nalgebra::Matrix3::zeros(),
            b: Vec3::zeros(),
            c: 0.0,
            w: 0.0,
        }
    }
    fn add(&mut self, w: f64, q: &Vec3, n: &Vec3, alpha: f64) {
        let m = (nalgebra::Matrix3::identity() * alpha + n * n.transpose() * (1.0 - alpha)) * w;
        let mq = m * q;
        self.a += m;
        self.b += mq;
        self.c += q.dot(&mq);
        self.w += w;
    }
    fn eval(&self, v: &Vec3) -> f64 {
        v.dot(&(self.a * v)) - 2.0 * self.b.dot(v) + self.c
    }
}

struct Pairs {
    /// Per used vertex: its quadratic data term.
    targets: Vec<(u32, Quad)>,
    mean_mm: f64,
    count: usize,
}

/// Which template vertices take part: a stride over the template, the left and right hands
/// only where `hands` says (`[left, right]`).
pub fn usable_vertices(model: &SScape, stride: usize, hands: [bool; 2]) -> Vec<u32> {
    (0..model.n_vertices())
        .step_by(stride.max(1))
        .filter(|&i| model.regions[i] != Region::Hands || hands[hand_side(model, i)])
        .map(|i| i as u32)
        .collect()
}

/// The side of hand vertex `i`, as the per-side options index it: 0 left, 1 right.
fn hand_side(model: &SScape, i: usize) -> usize {
    match crate::measure::Part::of_vertex(model, i) {
        crate::measure::Part::LeftArm => 0,
        _ => 1,
    }
}

/// A multiply-rotate hasher (FxHash's) for small integer keys: the default SipHash was a
/// twentieth of a reconstruction in the visibility test. Lookups only; no order depends on it.
#[derive(Clone, Copy, Default)]
struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }
}

type FastHash = std::hash::BuildHasherDefault<Fx>;

/// Visibility of posed vertices from a sensor at the origin looking along +z: facing the
/// sensor and within 25 mm of the nearest vertex depth in their cell of an angular grid.
pub fn visible_from_origin(pos: &[Vec3], normals: &[Vec3]) -> Vec<bool> {
    const CELL: f64 = 1.0 / 150.0; // about 4 pixels of a Kinect v1 at 2.5 m
    let key = |p: &Vec3| {
        (
            (p.x / p.z / CELL).floor() as i64,
            (p.y / p.z / CELL).floor() as i64,
        )
    };
    let mut zbuf: std::collections::HashMap<(i64, i64), f64, FastHash> =
        std::collections::HashMap::with_capacity_and_hasher(pos.len(), FastHash::default());
    for p in pos {
        if p.z > 0.0 {
            let e = zbuf.entry(key(p)).or_insert(f64::INFINITY);
            *e = e.min(p.z);
        }
    }
    pos.iter()
        .zip(normals)
        .map(|(p, n)| p.z > 0.0 && n.dot(p) < 0.0 && p.z <= zbuf[&key(p)] + 25.0)
        .collect()
}

fn correspondences(
    model: &SScape,
    pos: &[Vec3],
    frame: &FrameTarget,
    usable: &[u32],
    gate: f64,
    opts: &FitOptions,
    aids: &PairAids,
) -> Pairs {
    let normals = crate::geometry::mesh::vertex_normals(pos, &model.faces);
    let vis = frame
        .sensor_view
        .then(|| visible_from_origin(pos, &normals));
    let cand = visible_of(usable, vis.as_deref());
    let cos_max = opts.max_normal_deg.to_radians().cos();
    let robust = |d: f64| {
        let x = d / opts.robust_mm;
        1.0 / (1.0 + x * x)
    };
    // Per-vertex sums, dense (a vertex's pairs are added in the same order as before; the
    // vertices come out in index order).
    let mut acc: Vec<Option<Quad>> = vec![None; pos.len()];
    let mut sum_d = 0.0;
    let mut count = 0usize;
    for &i in &cand {
        let v = pos[i as usize];
        let (j, d) = data_point_for(frame, &v, opts.projective_pairs);
        if d < gate && normals[i as usize].dot(&frame.normals[j]) > cos_max {
            let n = if opts.data_normals {
                frame.normals[j]
            } else {
                normals[i as usize]
            };
            acc[i as usize].get_or_insert_with(Quad::zero).add(
                robust(d),
                &frame.points[j],
                &n,
                opts.point_to_point,
            );
            sum_d += d;
            count += 1;
        }
    }
    if opts.data_to_model > 0.0 && !cand.is_empty() {
        let sinks = visible_of(&aids.sinks, vis.as_deref());
        data_to_model_pairs(
            model,
            pos,
            &normals,
            frame,
            (&cand, &sinks, &aids.wrist_band),
            gate,
            opts,
            aids.rings.as_ref(),
            &mut acc,
        );
    }
    // Ordered by vertex.
    let mut targets: Vec<(u32, Quad)> = acc
        .into_iter()
        .enumerate()
        .filter_map(|(i, q)| q.map(|q| (i as u32, q)))
        .collect();
    let total: f64 = targets.iter().map(|t| t.1.w).sum();
    if total > 0.0 {
        let f = opts.effective_pairs / total;
        for (_, q) in targets.iter_mut() {
            q.a *= f;
            q.b *= f;
            q.c *= f;
            q.w *= f;
        }
    }
    if let (Some(floor), true) = (frame.floor, opts.floor_weight > 0.0) {
        add_floor_pairs(model, pos, usable, floor, opts, &mut targets);
    }
    if let (Some(grid), Some(sil)) = (&frame.image, &aids.silhouette) {
        if opts.free_space_weight > 0.0 {
            let held = visible_of(&sil.trunk, vis.as_deref());
            add_free_space_pairs(
                frame,
                grid,
                pos,
                &normals,
                &held,
                opts.free_space_weight,
                &mut targets,
            );
        }
        if opts.outline_weight > 0.0 {
            add_outline_pairs(
                &sil.kinds,
                frame,
                grid,
                pos,
                &normals,
                &sil.outline,
                opts.outline_weight,
                &mut targets,
            );
        }
    }
    Pairs {
        targets,
        mean_mm: if count > 0 {
            sum_d / count as f64
        } else {
            f64::NAN
        },
        count,
    }
}

/// The data point model vertex position `v` pairs with, and its distance (mm): with
/// `projective` and a depth image, the person's point the sensor read at `v`'s pixel, else
/// (or where that pixel holds none) the nearest data point (see
/// [`FitOptions::projective_pairs`]).
fn data_point_for(frame: &FrameTarget, v: &Vec3, projective: bool) -> (usize, f64) {
    let at_pixel = frame
        .image
        .as_ref()
        .filter(|_| projective)
        .and_then(|g| g.pixel(v).map(|px| g.point_of[px]))
        .filter(|&j| j != u32::MAX);
    match at_pixel {
        Some(j) => (j as usize, (frame.points[j as usize] - v).norm()),
        None => frame.index.nearest(v),
    }
}

/// The data-to-model pairs: every `step`-th data point (at most `max_data_points`) to its
/// nearest candidate vertex, within the gate and the normal angle, added to that vertex's
/// sum in `acc` (with `rings`, the target is the surface under the data point). A data
/// point nearest one of `sinks` pairs with nothing, one nearest a vertex `band` marks
/// neither.
#[allow(clippy::too_many_arguments)]
fn data_to_model_pairs(
    model: &SScape,
    pos: &[Vec3],
    normals: &[Vec3],
    frame: &FrameTarget,
    (cand, sinks, band): (&[u32], &[u32], &[bool]),
    gate: f64,
    opts: &FitOptions,
    rings: Option<&Rings>,
    acc: &mut [Option<Quad>],
) {
    let cos_max = opts.max_normal_deg.to_radians().cos();
    let robust = |d: f64| {
        let x = d / opts.robust_mm;
        1.0 / (1.0 + x * x)
    };
    let cpos: Vec<Vec3> = cand.iter().chain(sinks).map(|&i| pos[i as usize]).collect();
    let Ok(mi) = PointIndex::new(&cpos) else {
        return;
    };
    let step = (frame.points.len() / opts.max_data_points.max(1)).max(1);
    for j in (0..frame.points.len()).step_by(step) {
        let (k, d) = mi.nearest(&frame.points[j]);
        if k >= cand.len() {
            continue;
        }
        let i = cand[k];
        if band.get(i as usize) == Some(&true) {
            continue;
        }
        let n = normals[i as usize];
        if d < gate && n.dot(&frame.normals[j]) > cos_max {
            let w = opts.data_to_model * robust(d) * step as f64 * 0.5;
            let q = frame.points[j];
            let target = match rings {
                Some(r) => q - n * r.below_tangent_plane(pos, &model.faces, i as usize, &n, &q),
                None => q,
            };
            acc[i as usize].get_or_insert_with(Quad::zero).add(
                w,
                &target,
                &n,
                opts.point_to_point_data,
            );
        }
    }
}

/// The person stands on the floor (`n·p = d`): the soles touch it. Depth frames see little
/// of the feet near the floor (the segmentation cuts the floor band), so without this the
/// fit leaves the body's lower end free and stature drifts. The lowest feet vertices (within
/// [`FLOOR_BAND_MM`]) get a pair each, into `targets` (ordered by vertex): the band moved
/// along the floor's normal until its lowest vertex is on the floor, so the sole keeps its
/// shape and only its lowest point touches. (Each vertex pulled onto the floor put the band's
/// mean there and the lowest sole 4-7 mm under it: statures 5 mm too tall.)
fn add_floor_pairs(
    model: &SScape,
    pos: &[Vec3],
    usable: &[u32],
    (n, d): (Vec3, f64),
    opts: &FitOptions,
    targets: &mut Vec<(u32, Quad)>,
) {
    let feet: Vec<(u32, f64)> = usable
        .iter()
        .filter(|&&i| model.regions[i as usize] == Region::Feet)
        .map(|&i| (i, n.dot(&pos[i as usize]) - d))
        .collect();
    let low = feet.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    for &(i, _) in feet.iter().filter(|f| f.1 < low + FLOOR_BAND_MM) {
        let on_floor = pos[i as usize] - n * low;
        quad_of(targets, i).add(opts.floor_weight, &on_floor, &n, opts.point_to_point);
    }
}

/// Vertex `i`'s term in `targets` (ordered by vertex), inserted empty if it has none.
fn quad_of(targets: &mut Vec<(u32, Quad)>, i: u32) -> &mut Quad {
    let k = match targets.binary_search_by_key(&i, |t| t.0) {
        Ok(k) => k,
        Err(k) => {
            targets.insert(k, (i, Quad::zero()));
            k
        }
    };
    &mut targets[k].1
}

/// The free-space term: where the sensor saw through a model vertex in `cand` (its pixel
/// reads a surface more than [`FREE_SPACE_MARGIN_MM`] behind it), the vertex is pulled out
/// of that ray. Over the person's own surface (a front-facing vertex), back along its ray
/// to the margin in front of that surface; over the background (the wall, the floor),
/// sideways at its depth to the ray through the outer edge ([`FREE_SPACE_EDGE_PX`], towards
/// the vertex) of the nearest pixel that is the person's or has no reading (the
/// silhouette), when one is within [`FREE_SPACE_REACH_PX`]. Each pull weighs
/// `weight / (1 + (d / 100 mm)²)` at a distance `d` (a vertex far out is more likely
/// fitted to something else). Into `targets`, ordered by vertex.
#[allow(clippy::too_many_arguments)]
fn add_free_space_pairs(
    frame: &FrameTarget,
    grid: &PixelGrid,
    pos: &[Vec3],
    normals: &[Vec3],
    cand: &[u32],
    weight: f64,
    targets: &mut Vec<(u32, Quad)>,
) {
    let (k, margin) = (&grid.intrinsics, FREE_SPACE_MARGIN_MM);
    for &i in cand {
        let p = pos[i as usize];
        let Some(px) = grid.pixel(&p) else {
            continue;
        };
        let seen = grid.depth_mm[px] as f64;
        if seen <= 0.0 || seen <= p.z + margin {
            continue;
        }
        let (target, dir) = match grid.point_of[px] {
            u32::MAX => {
                let held = grid.nearest_held[px];
                if held == u32::MAX {
                    continue;
                }
                let (u, v) = (
                    (held as usize % k.width) as f64,
                    (held as usize / k.width) as f64,
                );
                let (u, v) = pixel_edge_towards((u, v), k.project(&p));
                let t = k.ray(u, v) * p.z;
                let d = t - p;
                if d.norm() < 1e-9 {
                    continue;
                }
                (t, d.normalize())
            }
            j => {
                let ray = p.normalize();
                if -normals[i as usize].dot(&ray) < 0.5 {
                    continue;
                }
                let s = frame.points[j as usize].z - margin;
                if p.z >= s {
                    continue;
                }
                (p * (s / p.z), ray)
            }
        };
        let d = (target - p).norm();
        let w = weight / (1.0 + (d / 100.0).powi(2));
        quad_of(targets, i).add(w, &target, &dir, 0.03);
    }
}

/// The point [`FREE_SPACE_EDGE_PX`] from pixel centre `c` towards `to` (both in pixels),
/// or `to` itself if nearer; `c` when `to` is none.
fn pixel_edge_towards(c: (f64, f64), to: Option<(f64, f64)>) -> (f64, f64) {
    let Some((tu, tv)) = to else {
        return c;
    };
    let (du, dv) = (tu - c.0, tv - c.1);
    let l = (du * du + dv * dv).sqrt();
    if l < 1e-9 {
        return c;
    }
    let s = (FREE_SPACE_EDGE_PX / l).min(1.0);
    (c.0 + du * s, c.1 + dv * s)
}

/// An outline vertex in the image: `(vertex, u, v, normal's u, normal's v)` (pixels; the
/// normal unit in the image).
type OutlinePoint = (u32, f64, f64, f64, f64);

/// The outline term: each pixel of the person's silhouette (a person pixel beside one
/// that is not) lies inside the model's outline. The model's outline vertices in `cand`
/// (normal within 17 degrees of across the ray) are projected into the image; a silhouette
/// pixel whose nearest one (within [`OUTLINE_GATE_PX`]) leaves it outside, along the
/// vertex's normal in the image, by [`OUTLINE_TRUNK_SLACK_PX`] or more (a trunk vertex with
/// no arm's or hand's outline near) or [`OUTLINE_SLACK_PX`] (the rest) pulls that vertex
/// out, at its depth, to the ray through the pixel's centre (an arm or a matched hand) or
/// [`OUTLINE_EDGE_PX`] beyond it along that normal (the trunk, head and legs, unless an
/// arm's or a hand's outline lies within [`OUTLINE_GATE_PX`] of the pixel too), unless the
/// vertex is held (a hand the fit does not match: it takes its own pixels without being
/// moved) or the pixel's point lies more than 150 mm from it in depth (another part of the
/// body in front or behind). `kinds`: per vertex. Each pixel weighs `weight`. Into
/// `targets`, ordered by vertex.
#[allow(clippy::too_many_arguments)]
fn add_outline_pairs(
    kinds: &[OutlineKind],
    frame: &FrameTarget,
    grid: &PixelGrid,
    pos: &[Vec3],
    normals: &[Vec3],
    cand: &[u32],
    weight: f64,
    targets: &mut Vec<(u32, Quad)>,
) {
    let (k, gate_px) = (&grid.intrinsics, OUTLINE_GATE_PX);
    let cell = gate_px.max(1.0);
    let (gw, gh) = (
        (k.width as f64 / cell).ceil() as usize + 1,
        (k.height as f64 / cell).ceil() as usize + 1,
    );
    let mut buckets: Vec<Vec<OutlinePoint>> = vec![Vec::new(); gw * gh];
    for &i in cand {
        let p = pos[i as usize];
        let n = normals[i as usize];
        if p.z <= 0.0 || n.dot(&p.normalize()).abs() > 0.3 {
            continue;
        }
        let (Some((u, v)), Some((u2, v2))) = (k.project(&p), k.project(&(p + n * 20.0))) else {
            continue;
        };
        let (mu, mv) = (u2 - u, v2 - v);
        let l = (mu * mu + mv * mv).sqrt();
        if l < 1e-6 || u < 0.0 || v < 0.0 {
            continue;
        }
        let (cu, cv) = ((u / cell) as usize, (v / cell) as usize);
        if cu < gw && cv < gh {
            buckets[cv * gw + cu].push((i, u, v, mu / l, mv / l));
        }
    }
    for &b in &grid.boundary {
        let (bu, bv) = ((b as usize % k.width) as f64, (b as usize / k.width) as f64);
        let (cu, cv) = ((bu / cell) as isize, (bv / cell) as isize);
        let mut best: Option<(f64, OutlinePoint)> = None;
        // The squared distance (px²) of the nearest arm's or hand's outline vertex.
        let mut limb_d2 = f64::INFINITY;
        for dv in -1..=1 {
            for du in -1..=1 {
                let (x, y) = (cu + du, cv + dv);
                if x < 0 || y < 0 || x >= gw as isize || y >= gh as isize {
                    continue;
                }
                for c in &buckets[y as usize * gw + x as usize] {
                    let d2 = (c.1 - bu).powi(2) + (c.2 - bv).powi(2);
                    if !kinds[c.0 as usize].is_body() {
                        limb_d2 = limb_d2.min(d2);
                    }
                    if best.is_none_or(|b| d2 < b.0) {
                        best = Some((d2, *c));
                    }
                }
            }
        }
        let Some((d2, (i, u, v, mu, mv))) = best else {
            continue;
        };
        if d2 > gate_px * gate_px || kinds[i as usize] == OutlineKind::Held {
            continue;
        }
        let e = (bu - u) * mu + (bv - v) * mv;
        let clear = limb_d2 > gate_px * gate_px;
        let s = if kinds[i as usize].is_body() && clear {
            OUTLINE_EDGE_PX
        } else {
            0.0
        };
        let slack = if kinds[i as usize] == OutlineKind::Trunk && clear {
            OUTLINE_TRUNK_SLACK_PX
        } else {
            OUTLINE_SLACK_PX
        };
        if e < slack {
            continue;
        }
        let p = pos[i as usize];
        let j = grid.point_of[b as usize] as usize;
        if (frame.points[j].z - p.z).abs() > 150.0 {
            continue;
        }
        let t = k.ray(bu + mu * s, bv + mv * s) * p.z;
        let d = t - p;
        if d.norm() < 1e-9 {
            continue;
        }
        quad_of(targets, i).add(weight, &t, &d.normalize(), 0.03);
    }
}

/// The model's triangles around each vertex and its one-ring neighbours, for finding
/// the surface under a data point (see [`FitOptions::surface_pairs`]).
struct Rings {
    faces: VertexFaces,
    neighbours: Adjacency,
}

impl Rings {
    fn new(model: &SScape) -> Rings {
        Rings {
            faces: VertexFaces::from_faces(model.n_vertices(), &model.faces),
            neighbours: Adjacency::from_faces(model.n_vertices(), &model.faces),
        }
    }

    /// Signed offset (mm) along `n` of the surface point under `q` from vertex `v`'s
    /// tangent plane, `n · (p - pos[v])`; negative where the surface curves away from the
    /// plane. `p` is the closest point to `q` on the triangles around the mesh vertex
    /// nearest `q`, found by walking from `v` to ever closer neighbours (`v` is the nearest
    /// of a subset of the vertices, so a step or two).
    fn below_tangent_plane(
        &self,
        pos: &[Vec3],
        faces: &[[u32; 3]],
        v: usize,
        n: &Vec3,
        q: &Vec3,
    ) -> f64 {
        let mut c = v;
        let mut dc = (pos[c] - q).norm_squared();
        for _ in 0..8 {
            let step = self
                .neighbours
                .of(c)
                .iter()
                .map(|&j| (j as usize, (pos[j as usize] - q).norm_squared()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match step {
                Some((j, d)) if d < dc => (c, dc) = (j, d),
                _ => break,
            }
        }
        let mut best = (f64::INFINITY, pos[v]);
        for &f in self.faces.of(c) {
            let t = faces[f as usize];
            let p = crate::geometry::nearest::closest_point_on_triangle(
                q,
                &pos[t[0] as usize],
                &pos[t[1] as usize],
                &pos[t[2] as usize],
            );
            let d = (p - q).norm_squared();
            if d < best.0 {
                best = (d, p);
            }
        }
        n.dot(&(best.1 - pos[v]))
    }
}

/// The shaped mesh and joints of the last shape asked for ([`SScape::shaped`],
/// [`SScape::joints`]): a pose stage keeps its shape for every iteration and trial step,
/// and shaping 50 components over 6,500 vertices was an eighth of a reconstruction.
struct Shaped {
    shape: Vec<f64>,
    v: Vec<f64>,
    joints: Vec<Vec3>,
}

impl Shaped {
    fn new() -> Shaped {
        Shaped {
            shape: Vec::new(),
            v: Vec::new(),
            joints: Vec::new(),
        }
    }

    /// Bring the cache to `shape`.
    fn at(&mut self, model: &SScape, shape: &[f64]) -> &Shaped {
        if self.v.is_empty() || self.shape != shape {
            self.shape = shape.to_vec();
            self.v = model.shaped(shape);
            self.joints = model.joints(shape);
        }
        self
    }
}

/// The parameter vector: `[shape (k) | scale | frame 0's pose (np) | frame 1's pose | ...]`,
/// each pose `[rotation (3) | translation (3) | angles]`.
struct Layout {
    k: usize,
    np: usize,
    frames: usize,
}

impl Layout {
    fn len(&self) -> usize {
        self.k + 1 + self.frames * self.np
    }
    /// Index of the scale.
    fn scale(&self) -> usize {
        self.k
    }
    /// Index of the first value of frame `f`'s pose (its rotation).
    fn pose(&self, f: usize) -> usize {
        self.k + 1 + f * self.np
    }
    /// Index of angle `a` of frame `f`'s pose.
    fn angle(&self, f: usize, a: usize) -> usize {
        self.pose(f) + 6 + a
    }
    /// Whether index `i` is a rotation or translation of some frame (the rigid part).
    fn is_rigid(&self, i: usize) -> bool {
        i > self.k && (i - self.pose(0)) % self.np < 6
    }
    /// Global index of local Jacobian column `c` of frame `f` (local: shape K | pose | scale).
    fn global(&self, f: usize, c: usize) -> usize {
        if c < self.k {
            c
        } else if c < self.k + self.np {
            self.pose(f) + (c - self.k)
        } else {
            self.scale()
        }
    }
}

/// Fit `state` to `frames` (one pose per frame, shared shape) in place.
pub fn fit(
    model: &SScape,
    frames: &[FrameTarget],
    state: &mut FitState,
    opts: &FitOptions,
    free: Free,
) -> Result<FitReport> {
    let t0 = std::time::Instant::now();
    if frames.len() != state.poses.len() {
        return Err(Error::invalid("one pose per frame is needed"));
    }
    let k = state.shape.len().min(model.n_components());
    state.shape.truncate(k);
    let np = model.n_pose();
    let lay = Layout {
        k,
        np,
        frames: frames.len(),
    };
    let usable = usable_vertices(model, opts.vertex_stride, opts.hands);
    let aids = PairAids::new(model, frames, &usable, opts, free);
    let pw = prior_weights(model, k, opts);
    let limits = angle_limits(model, opts);
    let mut report = FitReport::default();
    let mut mu = 1e-3;
    let mut last = f64::INFINITY;
    let mut shaped = Shaped::new();
    let mut buffers: Vec<FrameBuffers> = frames.iter().map(|_| FrameBuffers::default()).collect();
    for it in 0..opts.iterations.max(1) {
        let a = if opts.iterations > 1 {
            it as f64 / (opts.iterations - 1) as f64
        } else {
            1.0
        };
        let gate = opts.gate_start_mm + (opts.gate_end_mm - opts.gate_start_mm) * a;
        // 1. Correspondences for every frame at the current parameters.
        let c = shaped.at(model, &state.shape);
        let pairs: Vec<Pairs> = frames
            .par_iter()
            .enumerate()
            .map(|(f, fr)| {
                let pos = model.posed_from(&c.v, &c.joints, &state.pose_with_scale(f));
                correspondences(model, &pos, fr, &usable, gate, opts, &aids)
            })
            .collect();
        if pairs.iter().any(|p| p.targets.len() < 30) {
            return Err(Error::invalid(format!(
                "fit diverged or the data does not overlap the model: only {} matched vertices at iteration {it} (gate {gate:.0} mm)",
                pairs.iter().map(|p| p.targets.len()).min().unwrap_or(0)
            )));
        }
        // 2. Normal equations, the fixed parameters held.
        let (mut h, mut g) = normal_equations(
            model,
            frames,
            &pairs,
            state,
            &lay,
            opts,
            &mut shaped,
            &mut buffers,
            free == Free::All,
        );
        add_priors(&pw, state, &lay, &mut h, &mut g);
        hold_fixed(&mut h, &mut g, &lay, free, opts.free_scale);
        // 3. Levenberg-Marquardt step with the correspondences held fixed.
        let e0 = energy(model, &mut shaped, frames, &pairs, state, &lay, opts, &pw);
        let settings = crate::fit::lm::LmSettings {
            tries: 6,
            min_diag: 1e-6,
            ridge: 1e-9,
            min_mu: 1e-7,
            accept_equal: true,
        };
        let step = crate::fit::lm::lm_step(&h, &g, e0, &mut mu, &settings, |delta| {
            let trial = apply(state, delta, &lay, &limits);
            let e1 = energy(model, &mut shaped, frames, &pairs, &trial, &lay, opts, &pw);
            (trial, e1)
        });
        let accepted = step.is_some();
        if let Some((trial, e1)) = step {
            *state = trial;
            report.energy.push(e1);
        }
        report.iterations = it + 1;
        report.mean_pair_mm = pairs.iter().map(|p| p.mean_mm).collect();
        report.pairs = pairs.iter().map(|p| p.count).collect();
        let e = *report.energy.last().unwrap_or(&e0);
        if !accepted {
            report.energy.push(e0);
        }
        if it > 3 && (last - e).abs() < opts.tolerance * e.abs().max(1.0) && a >= 0.999 {
            report.converged = true;
            break;
        }
        last = e;
    }
    if !state
        .shape
        .iter()
        .chain(std::iter::once(&state.scale))
        .all(|x| x.is_finite())
    {
        return Err(Error::invalid("fit diverged: non-finite parameters"));
    }
    report.seconds = t0.elapsed().as_secs_f64();
    Ok(report)
}

/// Per frame, the memory [`normal_equations`] keeps across iterations: the Jacobian (a
/// 6.5k-vertex, 100-component one is 12 MB), the stacked rows M and the frame's MᵀM.
#[derive(Default)]
struct FrameBuffers {
    jac: Option<Jacobian>,
    m: Vec<f64>,
    hf: Vec<f64>,
    /// The frame's gradient, by its Jacobian's columns.
    g: Vec<f64>,
}

/// The Gauss-Newton matrix and gradient of the data and landmark terms of every frame at
/// `state`, with the correspondences `pairs` held fixed (`lay.len()` square). The frames'
/// terms are formed in parallel and added in frame order (the same sums on any number of
/// threads).
#[allow(clippy::too_many_arguments)]
fn normal_equations(
    model: &SScape,
    frames: &[FrameTarget],
    pairs: &[Pairs],
    state: &FitState,
    lay: &Layout,
    opts: &FitOptions,
    shaped: &mut Shaped,
    buffers: &mut [FrameBuffers],
    shape_free: bool,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = lay.len();
    // A stage that holds the shape needs no shape columns (hold_fixed would overwrite them):
    // the Jacobian is then taken against no coefficients and its columns start at the pose.
    let ks = if shape_free { state.shape.len() } else { 0 };
    let c = shaped.at(model, &state.shape);
    buffers
        .par_iter_mut()
        .zip(frames.par_iter().zip(pairs))
        .enumerate()
        .for_each(|(f, (buf, (fr, pr)))| {
            frame_normal_equations(model, fr, pr, state, f, opts, c, ks, buf);
        });
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for (f, buf) in buffers.iter().enumerate() {
        let cols = buf.g.len();
        let map: Vec<usize> = (0..cols).map(|c| lay.global(f, c + lay.k - ks)).collect();
        for (c, &x) in buf.g.iter().enumerate() {
            g[map[c]] += x;
        }
        for a in 0..cols {
            for b in 0..cols {
                h[(map[a], map[b])] += buf.hf[a + b * cols];
            }
        }
    }
    (h, g)
}

/// Frame `f`'s part of [`normal_equations`], by its Jacobian's columns (the first `ks`
/// shape coefficients, then the scale and the frame's pose): MᵀM into `buf.hf`, the
/// gradient into `buf.g`.
#[allow(clippy::too_many_arguments)]
fn frame_normal_equations(
    model: &SScape,
    fr: &FrameTarget,
    pr: &Pairs,
    state: &FitState,
    f: usize,
    opts: &FitOptions,
    c: &Shaped,
    ks: usize,
    buf: &mut FrameBuffers,
) {
    let mut rows: Vec<u32> = pr.targets.iter().map(|t| t.0).collect();
    let mut quads: Vec<Quad> = pr.targets.iter().map(|t| t.1).collect();
    for &(v, l) in &fr.landmarks {
        rows.push(v);
        let mut q = Quad::zero();
        q.add(opts.landmark_weight, &l, &Vec3::zeros(), 1.0);
        quads.push(q);
    }
    let jac = buf.jac.get_or_insert_with(|| Jacobian {
        rows: 0,
        cols: 0,
        data: Vec::new(),
        n_shape: 0,
    });
    let pos = model.posed_with_jacobian_subset_from(
        &state.shape[..ks],
        &c.v,
        &c.joints,
        &state.pose_with_scale(f),
        Some(&rows),
        jac,
    );
    let cols = jac.cols;
    buf.g.clear();
    buf.g.resize(cols, 0.0);
    let g = &mut buf.g;
    // Each pair's term is |Lᵀ (v - A⁻¹b)|² with A = L Lᵀ (A is positive definite: every
    // pair has a point-to-point share), so the frame's Gauss-Newton matrix is MᵀM with M the
    // stacked rows Lᵀ J (3 per vertex): one matrix product.
    let rows3 = 3 * quads.len();
    // M column-major in a buffer kept across iterations (no fresh 10 MB each time); the loop
    // writes every entry, so the buffer is only sized, not cleared.
    let m = &mut buf.m;
    m.resize(rows3 * cols, 0.0);
    for (e, q) in quads.iter().enumerate() {
        let block = &jac.data[3 * e * cols..3 * (e + 1) * cols];
        let grad = q.a * pos[e] - q.b;
        let l =
            q.a.cholesky()
                .map(|c| c.l())
                .unwrap_or_else(nalgebra::Matrix3::zeros);
        for c in 0..cols {
            let (j0, j1, j2) = (block[c], block[cols + c], block[2 * cols + c]);
            let col = &mut m[c * rows3 + 3 * e..c * rows3 + 3 * e + 3];
            if j0 == 0.0 && j1 == 0.0 && j2 == 0.0 {
                col.fill(0.0);
                continue;
            }
            g[c] += j0 * grad.x + j1 * grad.y + j2 * grad.z;
            for (r, x) in col.iter_mut().enumerate() {
                *x = l[(0, r)] * j0 + l[(1, r)] * j1 + l[(2, r)] * j2;
            }
        }
    }
    gram(m, rows3, cols, &mut buf.hf);
}

/// `out` = MᵀM (`cols` square, column-major) of the column-major `rows` x `cols` matrix `m`.
/// The product is symmetric: only the blocks on and above the diagonal are multiplied
/// (matrixmultiply's dgemm on strided views), the rest is mirrored.
fn gram(m: &[f64], rows: usize, cols: usize, out: &mut Vec<f64>) {
    const BLOCK: usize = 48;
    assert_eq!(m.len(), rows * cols);
    out.clear();
    out.resize(cols * cols, 0.0);
    for b0 in (0..cols).step_by(BLOCK) {
        let nb = BLOCK.min(cols - b0);
        for a0 in (0..=b0).step_by(BLOCK) {
            let na = BLOCK.min(cols - a0);
            // SAFETY: the views stay inside `m` (columns a0..a0+na and b0..b0+nb of `rows`
            // entries each) and `out` (rows a0.., columns b0.. of a cols x cols matrix).
            unsafe {
                matrixmultiply::dgemm(
                    na,
                    rows,
                    nb,
                    1.0,
                    m.as_ptr().add(a0 * rows),
                    rows as isize,
                    1,
                    m.as_ptr().add(b0 * rows),
                    1,
                    rows as isize,
                    0.0,
                    out.as_mut_ptr().add(a0 + b0 * cols),
                    1,
                    cols as isize,
                );
            }
        }
    }
    for b in 0..cols {
        for a in b + 1..cols {
            out[a + b * cols] = out[b + a * cols];
        }
    }
}

/// Hold the parameters that `free` (and `free_scale`) leave fixed: their rows and columns
/// of `h` become the identity's, their gradient 0, so the step leaves them.
fn hold_fixed(
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
    lay: &Layout,
    free: Free,
    free_scale: bool,
) {
    let n = lay.len();
    let fixed: Vec<bool> = (0..n)
        .map(|i| match free {
            Free::All => i == lay.scale() && !free_scale,
            Free::Pose => i <= lay.scale(),
            Free::Rigid => !lay.is_rigid(i),
        })
        .collect();
    for i in 0..n {
        if fixed[i] {
            for j in 0..n {
                h[(i, j)] = 0.0;
                h[(j, i)] = 0.0;
            }
            h[(i, i)] = 1.0;
            g[i] = 0.0;
        }
    }
}

/// Prior weights (per unit² of shape coefficient, angle, scale) in the data's units (mm²).
struct PriorWeights {
    shape: Vec<f64>,
    /// Per angle of a pose (the model's joint order without the root).
    angle: Vec<f64>,
    /// Of the difference of an angle between consecutive frames (0: none).
    coupling: f64,
    scale: f64,
}

fn prior_weights(model: &SScape, k: usize, opts: &FitOptions) -> PriorWeights {
    let s2 = opts.data_sigma_mm * opts.data_sigma_mm;
    PriorWeights {
        shape: (0..k)
            .map(|q| s2 / (opts.shape_sd_factor.powi(2) * model.eigenvalues[q].max(1e-9)))
            .collect(),
        angle: angle_sds(model, opts)
            .iter()
            .map(|sd| s2 / (sd * sd))
            .collect(),
        coupling: opts.pose_coupling_sd.map_or(0.0, |sd| s2 / (sd * sd)),
        scale: s2 / (opts.scale_sd * opts.scale_sd),
    }
}

fn add_priors(
    pw: &PriorWeights,
    state: &FitState,
    lay: &Layout,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    for q in 0..lay.k {
        h[(q, q)] += pw.shape[q];
        g[q] += pw.shape[q] * state.shape[q];
    }
    let sc = lay.scale();
    h[(sc, sc)] += pw.scale;
    g[sc] += pw.scale * (state.scale - 1.0);
    for (f, p) in state.poses.iter().enumerate() {
        for (a, &x) in p.angles.iter().enumerate() {
            let i = lay.angle(f, a);
            h[(i, i)] += pw.angle[a];
            g[i] += pw.angle[a] * x;
        }
    }
    if pw.coupling > 0.0 {
        for f in 1..state.poses.len() {
            let (p, q) = (&state.poses[f - 1], &state.poses[f]);
            for (a, (&x0, &x1)) in p.angles.iter().zip(&q.angles).enumerate() {
                let (i0, i1) = (lay.angle(f - 1, a), lay.angle(f, a));
                let w = pw.coupling;
                h[(i0, i0)] += w;
                h[(i1, i1)] += w;
                h[(i0, i1)] -= w;
                h[(i1, i0)] -= w;
                g[i0] += w * (x0 - x1);
                g[i1] += w * (x1 - x0);
            }
        }
    }
}

/// Largest |angle| per pose angle (radians): `opts.angle_limit`, and for the ankles
/// [`ANKLE_LIMIT_RAD`] (a standing person's feet; without it a foot seen only above the
/// floor cut can fold through the floor).
pub fn angle_limits(model: &SScape, opts: &FitOptions) -> Vec<f64> {
    let mut out = vec![opts.angle_limit; model.n_joints() - 1];
    for a in angles_of(model, |name| name.ends_with("ankle")) {
        out[a] = opts.angle_limit.min(ANKLE_LIMIT_RAD);
    }
    out
}

/// The pose angle indices (the model's joint order without the root) of the joints whose
/// names `is` accepts.
fn angles_of(model: &SScape, is: impl Fn(&str) -> bool) -> Vec<usize> {
    let root = model.skeleton.root;
    (0..model.n_joints())
        .filter(|&j| j != root && is(&model.skeleton.joints[j].name))
        .map(|j| Pose::angle_index(root, j))
        .collect()
}

/// The prior's s.d. of each angle of a pose (radians, the model's joint order without the
/// root): `angle_sd`, and `standing_sd` for the knees and ankles when given.
pub fn angle_sds(model: &SScape, opts: &FitOptions) -> Vec<f64> {
    let mut out = vec![opts.angle_sd; model.n_joints() - 1];
    if let Some(sd) = opts.standing_sd {
        for a in angles_of(model, |name| {
            name.ends_with("knee") || name.ends_with("ankle")
        }) {
            out[a] = sd;
        }
    }
    out
}

/// Range of the ankles' angles, +-radians (about 57 degrees of flexion either way).
pub const ANKLE_LIMIT_RAD: f64 = 1.0;

fn apply(state: &FitState, d: &DVector<f64>, lay: &Layout, limits: &[f64]) -> FitState {
    let mut s = state.clone();
    for q in 0..lay.k {
        s.shape[q] += d[q];
    }
    s.scale += d[lay.scale()];
    for (f, p) in s.poses.iter_mut().enumerate() {
        let b = lay.pose(f);
        p.rotation += Vec3::new(d[b], d[b + 1], d[b + 2]);
        p.translation += Vec3::new(d[b + 3], d[b + 4], d[b + 5]);
        for (a, x) in p.angles.iter_mut().enumerate() {
            let l = limits.get(a).copied().unwrap_or(f64::INFINITY);
            *x = (*x + d[b + 6 + a]).clamp(-l, l);
        }
    }
    s
}

#[allow(clippy::too_many_arguments)]
fn energy(
    model: &SScape,
    shaped: &mut Shaped,
    frames: &[FrameTarget],
    pairs: &[Pairs],
    s: &FitState,
    lay: &Layout,
    opts: &FitOptions,
    pw: &PriorWeights,
) -> f64 {
    let c = shaped.at(model, &s.shape);
    // Each frame's terms in parallel, added in frame order (the same sum on any number of
    // threads).
    let per_frame: Vec<f64> = frames
        .par_iter()
        .zip(pairs)
        .enumerate()
        .map(|(f, (fr, pr))| {
            let mut e = 0.0;
            let pos = model.posed_from(&c.v, &c.joints, &s.pose_with_scale(f));
            for (i, q) in &pr.targets {
                e += q.eval(&pos[*i as usize]);
            }
            for &(v, l) in &fr.landmarks {
                e += opts.landmark_weight * (pos[v as usize] - l).norm_squared();
            }
            for (&x, w) in s.poses[f].angles.iter().zip(&pw.angle) {
                e += w * x * x;
            }
            if f > 0 {
                for (&x0, &x1) in s.poses[f - 1].angles.iter().zip(&s.poses[f].angles) {
                    e += pw.coupling * (x1 - x0).powi(2);
                }
            }
            e
        })
        .collect();
    let mut e = 0.0;
    for x in per_frame {
        e += x;
    }
    for q in 0..lay.k {
        e += pw.shape[q] * s.shape[q] * s.shape[q];
    }
    e + pw.scale * (s.scale - 1.0).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::camera::Intrinsics;

    /// A 40 x 40 camera (f = 40 px) looking at a wall 3 m away, with a person: a 10 x 10
    /// pixel square of points 2 m away (columns and rows 15-24), and one pixel without a
    /// reading at (5, 20).
    fn scene() -> (FrameTarget, PixelGrid) {
        let k = Intrinsics {
            width: 40,
            height: 40,
            fx: 40.0,
            fy: 40.0,
            cx: 19.5,
            cy: 19.5,
        };
        let mut depth = vec![3000.0f32; 40 * 40];
        depth[20 * 40 + 5] = 0.0;
        let (mut points, mut pixels) = (Vec::new(), Vec::new());
        for v in 15..25 {
            for u in 15..25 {
                depth[v * 40 + u] = 2000.0;
                points.push(k.ray(u as f64, v as f64) * 2000.0);
                pixels.push(v * 40 + u);
            }
        }
        let normals = vec![Vec3::new(0.0, 0.0, -1.0); points.len()];
        let grid = PixelGrid::new(k, &pixels, &depth);
        (FrameTarget::new(points, normals, true).unwrap(), grid)
    }

    /// The minimiser of one vertex's quadratic term.
    fn pulled_to(q: &Quad) -> Vec3 {
        q.a.try_inverse().unwrap() * q.b
    }

    #[test]
    fn the_soles_move_together_until_the_lowest_touches_the_floor() {
        // The mean body 3 mm above a floor (z = 0): every foot vertex within the band of
        // the lowest is pulled down by the same 3 mm, so the lowest meets the floor and the
        // others keep their heights above it (the sole keeps its shape).
        let m = crate::model::file::read_model(std::path::Path::new("builtin:broad")).unwrap();
        let mut pos = m.posed(&[], &m.zero_pose());
        let low = (0..pos.len())
            .filter(|&i| m.regions[i] == Region::Feet)
            .map(|i| pos[i].z)
            .fold(f64::INFINITY, f64::min);
        for p in &mut pos {
            p.z += 3.0 - low;
        }
        let usable: Vec<u32> = (0..pos.len() as u32).collect();
        let opts = FitOptions {
            floor_weight: 0.3,
            point_to_point: 0.0,
            ..FitOptions::default()
        };
        let mut targets = Vec::new();
        let up = Vec3::new(0.0, 0.0, 1.0);
        add_floor_pairs(&m, &pos, &usable, (up, 0.0), &opts, &mut targets);
        let band = usable
            .iter()
            .filter(|&&i| m.regions[i as usize] == Region::Feet && pos[i as usize].z < 13.0)
            .count();
        assert!(
            band > 10 && targets.len() == band,
            "{} of {band}",
            targets.len()
        );
        let mut lowest = f64::INFINITY;
        for (i, q) in &targets {
            // A pair along the floor's normal (z) fixes only its target's height: b.z / a_zz.
            let h = q.b.z / q.a[(2, 2)];
            assert!((h - (pos[*i as usize].z - 3.0)).abs() < 1e-9, "{h}");
            lowest = lowest.min(h);
        }
        assert!(lowest.abs() < 1e-9, "{lowest}");
    }

    #[test]
    fn a_vertex_pairs_with_the_point_at_its_pixel() {
        let (mut frame, g) = scene();
        let k = g.intrinsics;
        // A vertex on the ray of pixel (15, 20), 1 m from the camera, in front of the
        // square of points 2 m away: the nearest point is the one at column 17 (the same
        // x, -112.5 mm), the projective one the point read at column 15.
        let v = k.ray(15.0, 20.0) * 1000.0;
        let column = |j: usize| k.project(&frame.points[j]).unwrap().0;
        let (j, d) = data_point_for(&frame, &v, true);
        assert_eq!(
            j,
            data_point_for(&frame, &v, false).0,
            "no image: the nearest"
        );
        assert!((column(j) - 17.0).abs() < 1e-6, "{}", column(j));
        frame.image = Some(g);
        let (j2, d2) = data_point_for(&frame, &v, true);
        assert!((column(j2) - 15.0).abs() < 1e-6, "{}", column(j2));
        assert!((d2 - (frame.points[j2] - v).norm()).abs() < 1e-9 && d2 > d);
        // Without the option, or over a pixel without the person's point: the nearest.
        assert_eq!(data_point_for(&frame, &v, false).0, j);
        let off = k.ray(5.0, 5.0) * 1000.0;
        assert_eq!(
            data_point_for(&frame, &off, true).0,
            frame.index.nearest(&off).0
        );
    }

    #[test]
    fn the_grid_knows_the_silhouette_and_the_nearest_held_pixel() {
        let (_, g) = scene();
        // The square's border: 4 x 10 - 4 pixels.
        assert_eq!(g.boundary.len(), 36);
        assert!(g.boundary.iter().all(|&b| {
            let (u, v) = (b % 40, b / 40);
            u == 15 || u == 24 || v == 15 || v == 24
        }));
        // A wall pixel 3 columns left of the square finds a square pixel 3 away; the
        // pixel beside the unread one finds that; one 12 away from both, none.
        let held = |u: usize, v: usize| g.nearest_held[v * 40 + u];
        let h = held(12, 20) as usize;
        assert_eq!(h % 40, 15);
        assert!((17..=23).contains(&(h / 40)));
        assert_eq!(held(6, 20) as usize, 20 * 40 + 5);
        assert_eq!(held(39, 0), u32::MAX);
        // A person filling the top half of a frame (cut off by its edges) has a silhouette
        // only along row 4.
        let k = Intrinsics {
            width: 10,
            height: 10,
            ..g.intrinsics
        };
        let top: Vec<usize> = (0..50).collect();
        let g = PixelGrid::new(k, &top, &[1000.0; 100]);
        let rows: Vec<u32> = g.boundary.iter().map(|b| b / 10).collect();
        assert_eq!(rows, [4; 10]);
    }

    #[test]
    fn a_vertex_over_the_wall_is_pulled_to_the_silhouette_and_one_in_front_back() {
        let (frame, g) = scene();
        let k = g.intrinsics;
        // Vertex 0 over wall pixel (12, 20), 2 m away: pulled sideways to the ray through
        // the outer edge of its nearest square pixel (column 15), half a pixel towards it.
        // Vertex 1 over the square, 100 mm in front of it: pulled back to 20 mm in front.
        // Vertex 2 over the square, 10 mm in front (within the margin): left alone.
        // Vertex 3 over the wall but 3.05 m away (behind the wall's reading): left alone.
        let pos = vec![
            k.ray(12.0, 20.0) * 2000.0,
            k.ray(20.0, 20.0) * 1900.0,
            k.ray(18.0, 18.0) * 1990.0,
            k.ray(5.0, 5.0) * 3050.0,
        ];
        let normals = vec![Vec3::new(0.0, 0.0, -1.0); 4];
        let mut targets = Vec::new();
        add_free_space_pairs(&frame, &g, &pos, &normals, &[0, 1, 2, 3], 0.1, &mut targets);
        let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
        assert_eq!(ids, [0, 1]);
        let t0 = pulled_to(&targets[0].1);
        let (u, v) = k.project(&t0).unwrap();
        let h = g.nearest_held[20 * 40 + 12] as usize;
        let (hu, hv) = ((h % 40) as f64, (h / 40) as f64);
        assert_eq!(hu, 15.0);
        let edge = ((u - hu).powi(2) + (v - hv).powi(2)).sqrt();
        assert!(
            (edge - FREE_SPACE_EDGE_PX).abs() < 1e-6 && u < hu,
            "pulled to ({u}, {v}), the pixel ({hu}, {hv})"
        );
        assert!((t0.z - 2000.0).abs() < 1e-6);
        let t1 = pulled_to(&targets[1].1);
        assert!((t1.z - 1980.0).abs() < 1e-6, "{t1:?}");
        // Weight falls off with the distance pulled (3 px at 2 m: 150 mm).
        let d = (t0 - pos[0]).norm();
        assert!((targets[0].1.w - 0.1 / (1.0 + (d / 100.0).powi(2))).abs() < 1e-12);
    }

    #[test]
    fn a_silhouette_pixel_outside_the_outline_pulls_the_outline_out() {
        let (frame, g) = scene();
        let k = g.intrinsics;
        // Outline vertices on the square's left side, 2 columns inside it (column 17),
        // normal pointing left: the silhouette pixels of column 15 lie outside by 2 px and
        // pull them out to column 15 at their depth. A vertex on the right side exactly at
        // the silhouette (column 24) is left alone; a hand's vertex on the top row is not
        // moved either.
        let mut pos = Vec::new();
        let mut normals = Vec::new();
        for v in 16..24 {
            pos.push(k.ray(17.0, v as f64) * 2000.0);
            normals.push(Vec3::new(-1.0, 0.0, 0.0));
        }
        pos.push(k.ray(24.0, 20.0) * 2000.0);
        normals.push(Vec3::new(1.0, 0.0, 0.0));
        pos.push(k.ray(20.0, 16.5) * 2000.0);
        normals.push(Vec3::new(0.0, -1.0, 0.0));
        // Every vertex an arm's (pulled to the pixels' centres) but the hand's, held.
        let mut kinds = vec![OutlineKind::Limb; pos.len()];
        kinds[9] = OutlineKind::Held;
        let outline = |kinds: &[OutlineKind], pos: &[Vec3], normals: &[Vec3]| {
            let cand: Vec<u32> = (0..pos.len() as u32).collect();
            let mut targets = Vec::new();
            add_outline_pairs(kinds, &frame, &g, pos, normals, &cand, 0.07, &mut targets);
            targets
        };
        let targets = outline(&kinds, &pos, &normals);
        let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
        assert_eq!(ids, (0..8).collect::<Vec<u32>>());
        // Each of the middle six takes the one pixel beside it, the end ones the corner's
        // pixels of the top and bottom rows too (columns 15 and 16: about column 15).
        for (i, q) in &targets {
            let t = pulled_to(q);
            let (u, v) = k.project(&t).unwrap();
            assert!((t.z - 2000.0).abs() < 1e-6, "{t:?}");
            if (1..=6).contains(i) {
                assert!((u - 15.0).abs() < 1e-6, "vertex {i} pulled to column {u}");
                assert!(
                    (v - (16 + i) as f64).abs() < 1e-6,
                    "vertex {i} pulled to row {v}"
                );
            } else {
                assert!((14.5..16.5).contains(&u), "vertex {i} pulled to column {u}");
            }
        }
        // The same hand matched by the fit (not held) is moved to the top row's pixels.
        kinds[9] = OutlineKind::Limb;
        let targets = outline(&kinds, &pos, &normals);
        let hand = targets
            .iter()
            .find(|t| t.0 == 9)
            .expect("the hand's vertex is moved");
        let (u, v) = k.project(&pulled_to(&hand.1)).unwrap();
        // Up from row 16.5 to about the top row (15), along which its pixels lie.
        assert!(
            (14.0..16.0).contains(&v) && (17.0..24.0).contains(&u),
            "to ({u}, {v})"
        );
        // The left side's vertices the body's (the hand held again): the middle six go to
        // the pixels' outer edge, half a pixel beyond column 15 along their normal; the
        // vertex at the silhouette stays where it is.
        kinds[..9].fill(OutlineKind::HeadOrLeg);
        kinds[9] = OutlineKind::Held;
        let targets = outline(&kinds, &pos, &normals);
        let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
        assert_eq!(ids, (0..8).collect::<Vec<u32>>());
        for (i, q) in targets.iter().filter(|t| (1..=6).contains(&t.0)) {
            let (u, v) = k.project(&pulled_to(q)).unwrap();
            assert!(
                (u - (15.0 - OUTLINE_EDGE_PX)).abs() < 1e-6,
                "vertex {i} pulled to column {u}"
            );
            assert!((v - (16 + i) as f64).abs() < 1e-6, "vertex {i} to row {v}");
        }
        // An arm's outline vertex inside the square at column 18.5 of row 20 (nearest no
        // pixel): a pixel within the gate (4 px) of it may be the arm's, and pulls the
        // body's vertex to its centre only.
        pos.push(k.ray(18.5, 20.0) * 2000.0);
        normals.push(Vec3::new(1.0, 0.0, 0.0));
        kinds.push(OutlineKind::Limb);
        let targets = outline(&kinds, &pos, &normals);
        let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
        assert_eq!(ids, (0..8).collect::<Vec<u32>>());
        let mut near = 0;
        for (i, q) in targets.iter().filter(|t| (1..=6).contains(&t.0)) {
            let (u, _) = k.project(&pulled_to(q)).unwrap();
            let d = ((18.5f64 - 15.0).powi(2) + (20.0 - (16 + i) as f64).powi(2)).sqrt();
            let want = if d <= OUTLINE_GATE_PX {
                near += 1;
                15.0
            } else {
                15.0 - OUTLINE_EDGE_PX
            };
            assert!((u - want).abs() < 1e-6, "vertex {i} pulled to column {u}");
        }
        assert_eq!(near, 3, "rows 19-21 lie within the gate of the arm");
    }

    #[test]
    fn the_trunk_s_outline_must_reach_every_silhouette_pixel_s_centre() {
        let (frame, g) = scene();
        let k = g.intrinsics;
        // Outline vertices a third of a pixel inside the left side's silhouette pixels
        // (column 15): the centres of those pixels read the person, so a trunk's outline
        // there is pulled out to OUTLINE_EDGE_PX beyond them; a leg's is left inside half
        // a pixel's slack.
        let pos: Vec<Vec3> = (16..24).map(|v| k.ray(15.3, v as f64) * 2000.0).collect();
        let normals = vec![Vec3::new(-1.0, 0.0, 0.0); pos.len()];
        let cand: Vec<u32> = (0..pos.len() as u32).collect();
        let pulled = |kind: OutlineKind| {
            let kinds = vec![kind; pos.len()];
            let mut targets = Vec::new();
            add_outline_pairs(
                &kinds,
                &frame,
                &g,
                &pos,
                &normals,
                &cand,
                0.07,
                &mut targets,
            );
            targets
        };
        let trunk = pulled(OutlineKind::Trunk);
        assert_eq!(trunk.len(), pos.len());
        // The end ones take a corner pixel of the top or bottom row too.
        for (i, q) in &trunk {
            let (u, _) = k.project(&pulled_to(q)).unwrap();
            let err = (u - (15.0 - OUTLINE_EDGE_PX)).abs();
            let tol = if (1..=6).contains(i) { 1e-6 } else { 0.5 };
            assert!(err < tol, "vertex {i} pulled to column {u}");
        }
        assert!(pulled(OutlineKind::HeadOrLeg).is_empty());
    }

    #[test]
    fn a_held_hand_takes_its_own_data_points() {
        // Two vertices over the square of points, at columns 16 and 23 of row 20: the first
        // matched, the second a held hand's. Without the hand every point pairs with the
        // first vertex (pulled to the square's centre, column 19.5); with it, only the
        // points nearer the first (columns 15-19, pulled to about column 17).
        let (frame, g) = scene();
        let k = g.intrinsics;
        let model = crate::model::synthetic::synthetic_model(0, 1);
        let pos = vec![k.ray(16.0, 20.0) * 2000.0, k.ray(23.0, 20.0) * 2000.0];
        let normals = vec![Vec3::new(0.0, 0.0, -1.0); 2];
        // Every pair at full weight (one pixel is 50 mm at 2 m here).
        let opts = FitOptions {
            robust_mm: 1e9,
            ..FitOptions::default()
        };
        let pairs = |sinks: &[u32], band: &[bool]| {
            let mut acc = vec![None; 2];
            data_to_model_pairs(
                &model,
                &pos,
                &normals,
                &frame,
                (&[0], sinks, band),
                1000.0,
                &opts,
                None,
                &mut acc,
            );
            acc
        };
        let column = |sinks: &[u32]| {
            let acc = pairs(sinks, &[]);
            assert!(acc[1].is_none(), "the held hand's vertex is not moved");
            let q = acc[0].as_ref().expect("the matched vertex is paired");
            (k.project(&pulled_to(q)).unwrap().0, q.w)
        };
        let (u_all, w_all) = column(&[]);
        let (u_own, w_own) = column(&[1]);
        assert!((u_all - 19.5).abs() < 0.05, "to column {u_all}");
        assert!((u_own - 17.0).abs() < 0.05, "to column {u_own}");
        assert!((w_own / w_all - 0.5).abs() < 1e-9, "{w_own} of {w_all}");
        // The matched vertex as the forearm's end beside the held hand: no pairs at all.
        let acc = pairs(&[1], &[true, false]);
        assert!(acc[0].is_none() && acc[1].is_none());
    }

    #[test]
    fn the_depth_lattice_s_noise_is_its_step_over_root_12() {
        use crate::sensor::kinect::{v1_depth_step, v1_reading};
        // A tilted surface 2.9-3.1 m away read by a Kinect v1 (depths on its lattice, in mm
        // as a 16-bit PNG stores them), and read with 2 mm of noise off any lattice.
        let mut rng = crate::rng::Rng::new(3);
        let (mut lattice, mut exact) = (Vec::new(), Vec::new());
        for i in 0..200 {
            for j in 0..100 {
                let z = 2900.0 + i as f64 + 0.3 * j as f64;
                let read = (1000.0 * v1_reading(z / 1000.0, 0.5 * rng.normal())).round();
                lattice.push(Vec3::new(2.0 * j as f64, 2.0 * i as f64, read));
                exact.push(Vec3::new(
                    2.0 * j as f64,
                    2.0 * i as f64,
                    z + 2.0 * rng.normal(),
                ));
            }
        }
        let want = 1000.0 * v1_depth_step(3.0) / 12f64.sqrt();
        let got = depth_lattice_noise_mm(&lattice);
        assert!((got - want).abs() < 0.05 * want, "{got} vs {want}");
        // Depths that are not quantised: no lattice.
        assert_eq!(depth_lattice_noise_mm(&exact), 0.0);
        assert_eq!(depth_lattice_noise_mm(&[]), 0.0);
    }
}
