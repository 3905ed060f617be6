//! The virtual Kinect: v1 (structured light: disparity noise and integer disparity, so depths
//! on the device's lattice; projector shadows) and v2 (time of flight: Fankhauser et al.'s axial noise), both with lateral
//! noise, no reading at grazing angles, flying pixels at silhouettes and dropouts.

use super::camera::{CameraPose, Intrinsics};
use super::depth::DepthFrame;
use super::scene::{Scene, Surface};
use crate::geometry::Vec3;
use crate::rng::Rng;

/// Sensor generation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KinectVersion {
    V1,
    V2,
}

impl std::str::FromStr for KinectVersion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "v1" => Ok(KinectVersion::V1),
            "v2" => Ok(KinectVersion::V2),
            _ => Err(format!("unknown Kinect version {s:?} (v1 or v2)")),
        }
    }
}

/// A sensor profile: intrinsics and artefact settings.
#[derive(Clone, Debug, serde::Serialize)]
pub struct KinectProfile {
    pub version: KinectVersion,
    #[serde(skip)]
    pub intrinsics: Intrinsics,
    /// Range of valid readings (m).
    pub min_range_m: f64,
    pub max_range_m: f64,
    /// No reading beyond this angle between the view ray and the surface normal (degrees).
    pub max_incidence_deg: f64,
    /// Projector offset along camera +x (mm), v1 only (0 for v2).
    pub baseline_mm: f64,
    /// Lateral noise, pixels (s.d.).
    pub lateral_px: f64,
    /// Probability that a silhouette pixel becomes a flying pixel.
    pub flying_prob: f64,
    /// Probability of an isolated dropout per valid pixel, and dropout blobs per frame.
    pub dropout_prob: f64,
    pub dropout_blobs: usize,
    /// Depths exact (no axial noise, no lattice): see [`KinectProfile::exact`].
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub exact_depth: bool,
}

impl KinectProfile {
    /// Kinect v1 (640 x 480).
    pub fn v1() -> KinectProfile {
        KinectProfile {
            version: KinectVersion::V1,
            intrinsics: Intrinsics::kinect_v1(),
            min_range_m: 0.5,
            max_range_m: 4.0,
            max_incidence_deg: 75.0,
            baseline_mm: 75.0,
            lateral_px: 0.8,
            flying_prob: 0.3,
            dropout_prob: 0.002,
            dropout_blobs: 3,
            exact_depth: false,
        }
    }

    /// Kinect v2 (512 x 424).
    pub fn v2() -> KinectProfile {
        KinectProfile {
            version: KinectVersion::V2,
            intrinsics: Intrinsics::kinect_v2(),
            min_range_m: 0.5,
            max_range_m: 4.5,
            max_incidence_deg: 80.0,
            baseline_mm: 0.0,
            // Fankhauser et al. (2015) measured 1.6 px at depth edges; jittering every ray by
            // that much would add depth noise on every slanted surface on top of their axial
            // model (which already is the whole depth noise), so rays are jittered less.
            lateral_px: 0.5,
            flying_prob: 0.5,
            dropout_prob: 0.002,
            dropout_blobs: 3,
            exact_depth: false,
        }
    }

    /// The same sensor made exact: every depth the true one (no axial noise, no lattice),
    /// every ray through its pixel's centre (no lateral noise), no flying pixels and no
    /// dropouts; what the device cannot see stays unseen (its range, its grazing limit, the
    /// v1 projector's shadows). For measuring what the sensor's noise costs a fit.
    pub fn exact(self) -> KinectProfile {
        KinectProfile {
            lateral_px: 0.0,
            flying_prob: 0.0,
            dropout_prob: 0.0,
            dropout_blobs: 0,
            exact_depth: true,
            ..self
        }
    }

    /// The profile of a version.
    pub fn of(v: KinectVersion) -> KinectProfile {
        match v {
            KinectVersion::V1 => KinectProfile::v1(),
            KinectVersion::V2 => KinectProfile::v2(),
        }
    }
}

/// v1 disparity model (Khoshelham & Oude Elberink 2012): `1/Z = -2.85e-3 d + 3` (Z in m).
pub fn v1_disparity(z_m: f64) -> f64 {
    (3.0 - 1.0 / z_m) / 2.85e-3
}

/// Inverse of [`v1_disparity`].
pub fn v1_depth(d: f64) -> f64 {
    1.0 / (3.0 - 2.85e-3 * d)
}

/// A v1 reading (m) of a surface at `z_m` (m) with disparity noise `noise` (disparity units,
/// s.d. 0.5 in [`render`]): the device stores the raw disparity as an 11-bit integer (its
/// 1/8-pixel sub-pixel step is already one unit), so every reading lies on the lattice
/// `1 / (3 - 2.85e-3 k)` for integers k, 18 mm apart at 2.5 m and 26 mm at 3 m.
pub fn v1_reading(z_m: f64, noise: f64) -> f64 {
    v1_depth((v1_disparity(z_m) + noise).round())
}

/// The step between two neighbouring v1 lattice depths at `z_m` (m): `2.85e-3 Z²`.
pub fn v1_depth_step(z_m: f64) -> f64 {
    2.85e-3 * z_m * z_m
}

/// The random depth error s.d. of the v1 model at `z_m` (m): `1.425e-3 Z²` (0.5 disparity
/// units).
pub fn v1_sigma_z(z_m: f64) -> f64 {
    0.5 * 2.85e-3 * z_m * z_m
}

/// v2 axial noise s.d. (Fankhauser et al. 2015) in mm at `z_m` (m) and incidence `theta` (rad).
pub fn v2_sigma_mm(z_m: f64, theta: f64) -> f64 {
    let g = theta * theta / ((std::f64::consts::FRAC_PI_2 - theta).powi(2)).max(1e-6);
    1.5 - 0.5 * z_m + 0.3 * z_m * z_m + 0.1 * z_m.powf(1.5) * g
}

/// A rendered frame and what each pixel saw (0 nothing, 1 person, 2 background, 3 flying).
pub struct Rendered {
    pub depth: DepthFrame,
    pub label: Vec<u8>,
}

/// Render a depth frame of `scene` from `pose`; `noise` false gives exact depths (no
/// artefacts at all), for ground truth.
pub fn render(
    scene: &Scene,
    prof: &KinectProfile,
    pose: &CameraPose,
    noise: bool,
    seed: u64,
) -> Rendered {
    let k = prof.intrinsics;
    let (w, h) = (k.width, k.height);
    let cos_max = prof.max_incidence_deg.to_radians().cos();
    let projector = pose.to_world(&Vec3::new(prof.baseline_mm, 0.0, 0.0));
    use rayon::prelude::*;
    let rows: Vec<(Vec<f32>, Vec<u8>)> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut rng = Rng::new(seed.wrapping_mul(0x9e37_79b9).wrapping_add(v as u64));
            let mut depth = vec![0f32; w];
            let mut label = vec![0u8; w];
            for u in 0..w {
                let (mut pu, mut pv) = (u as f64, v as f64);
                if noise {
                    pu += prof.lateral_px * rng.normal();
                    pv += prof.lateral_px * rng.normal();
                }
                let dir_cam = k.ray(pu, pv).normalize();
                let dir = pose.rotation * dir_cam;
                let Some(hit) = scene.cast(&pose.position, &dir, 1.0, 1e5) else {
                    continue;
                };
                let z_m = pose.to_camera(&hit.point).z / 1000.0;
                label[u] = if hit.surface == Surface::Person { 1 } else { 2 };
                if noise {
                    let cos_t = -hit.normal.dot(&dir);
                    if z_m < prof.min_range_m || z_m > prof.max_range_m || cos_t < cos_max {
                        label[u] = 0;
                        continue;
                    }
                    if prof.baseline_mm > 0.0 {
                        // Projector shadow: the point must also be lit by the projector.
                        let to_p = projector - hit.point;
                        let dist = to_p.norm();
                        let o = hit.point + hit.normal * 0.5;
                        if scene.person.occluded(&o, &(to_p / dist), 0.0, dist) {
                            label[u] = 0;
                            continue;
                        }
                    }
                    let z = match prof.version {
                        _ if prof.exact_depth => z_m,
                        KinectVersion::V1 => v1_reading(z_m, 0.5 * rng.normal()),
                        KinectVersion::V2 => {
                            let theta = cos_t.clamp(-1.0, 1.0).acos();
                            z_m + v2_sigma_mm(z_m, theta) / 1000.0 * rng.normal()
                        }
                    };
                    depth[u] = z as f32;
                } else {
                    depth[u] = z_m as f32;
                }
            }
            (depth, label)
        })
        .collect();
    let mut depth = DepthFrame::new(w, h);
    let mut label = vec![0u8; w * h];
    for (v, (d, l)) in rows.into_iter().enumerate() {
        depth.depth[v * w..(v + 1) * w].copy_from_slice(&d);
        label[v * w..(v + 1) * w].copy_from_slice(&l);
    }
    if noise {
        artefacts(&mut depth, &mut label, prof, seed);
    }
    Rendered { depth, label }
}

/// Flying pixels at depth edges, isolated dropouts, and dropout blobs on the person.
fn artefacts(f: &mut DepthFrame, label: &mut [u8], prof: &KinectProfile, seed: u64) {
    let (w, h) = (f.width, f.height);
    let mut rng = Rng::new(seed ^ 0xa5a5_5a5a);
    let orig = f.depth.clone();
    for v in 1..h - 1 {
        for u in 1..w - 1 {
            let i = v * w + u;
            let d = orig[i];
            if d <= 0.0 {
                continue;
            }
            // A foreground pixel beside a much farther one: mix the two depths.
            let far = [i - 1, i + 1, i - w, i + w]
                .into_iter()
                .map(|j| orig[j])
                .filter(|&e| e > d + 0.1)
                .fold(0f32, f32::max);
            if far > 0.0 && rng.uniform() < prof.flying_prob {
                f.depth[i] = d + (far - d) * rng.uniform() as f32;
                label[i] = 3;
            } else if rng.uniform() < prof.dropout_prob {
                f.depth[i] = 0.0;
                label[i] = 0;
            }
        }
    }
    let person: Vec<usize> = (0..w * h).filter(|&i| label[i] == 1).collect();
    for _ in 0..prof.dropout_blobs {
        if person.is_empty() {
            break;
        }
        let c = person[rng.below(person.len())];
        let (cu, cv) = ((c % w) as f64, (c / w) as f64);
        let r = rng.range(2.0, 6.0);
        for v in (cv - r).max(0.0) as usize..((cv + r) as usize + 1).min(h) {
            for u in (cu - r).max(0.0) as usize..((cu + r) as usize + 1).min(w) {
                if (u as f64 - cu).powi(2) + (v as f64 - cv).powi(2) <= r * r {
                    f.depth[v * w + u] = 0.0;
                    label[v * w + u] = 0;
                }
            }
        }
    }
}
