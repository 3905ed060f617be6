//! A fit's settings and their defaults.

use super::*;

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
    /// (BENCHMARKS.md's history).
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
    /// depth fits thinner (BENCHMARKS.md's history).
    pub point_to_point: f64,
    /// Point-to-point share of the data-to-model pairs (see `point_to_point`).
    pub point_to_point_data: f64,
    /// Model-to-data pairs measure along the data point's normal (true) or along the model
    /// vertex's (false). A depth frame's normals are estimated from noisy neighbours, and
    /// the plane distance along a noisy normal is partly a point distance, which pulls the
    /// surface inwards as point-to-point pairs do (BENCHMARKS.md's history).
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
    /// too narrow and too thin (BENCHMARKS.md, "The silhouette"). 0: off.
    pub outline_weight: f64,
    /// Per side (`[left, right]`): a hand the fit does not match (`hands`) still takes its
    /// own data points: a data point nearer to one of its visible vertices than to any
    /// matched vertex pairs with nothing (in the data-to-model pairs), and the forearm's end
    /// ([`wrist_band`]) takes none, so a hand's points do not pull the forearm's end or the
    /// hip under it (without the band the forearm's end reached over the hand's points and
    /// pushed the model's hand on). Off by default: early in a fit the model's hand can lie
    /// where the forearm's points are. A reconstruction turns it on for a hand that touches
    /// the body, on the hip (BENCHMARKS.md, "Hands on the hips").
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
