//! The pose vector: global rotation, translation, one angle per non-root joint, and scale.

use crate::error::{Error, Result};
use crate::geometry::Vec3;

/// A pose of a J-joint skeleton.
///
/// - `rotation`: global axis-angle (radians), about the root joint;
/// - `translation`: global translation (mm);
/// - `angles`: J - 1 angles (radians), one per non-root joint in joint order;
/// - `scale`: global scale about the root joint (1 = none).
///
/// As a flat vector (see [`Pose::to_vec`]): `[rotation (3), translation (3), angles (J-1)]`,
/// the reference release's 31-value pose vector without its unused 7th entry (30 values for
/// its 25 joints); the scale is kept apart.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    pub rotation: Vec3,
    pub translation: Vec3,
    pub angles: Vec<f64>,
    pub scale: f64,
}

impl Pose {
    /// All zeros, scale 1.
    pub fn zero(n_joints: usize) -> Pose {
        Pose {
            rotation: Vec3::zeros(),
            translation: Vec3::zeros(),
            angles: vec![0.0; n_joints.saturating_sub(1)],
            scale: 1.0,
        }
    }

    /// `[rotation, translation, angles]` (6 + J - 1 values).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .rotation
            .iter()
            .chain(self.translation.iter())
            .copied()
            .collect();
        v.extend_from_slice(&self.angles);
        v
    }

    /// The inverse of [`Pose::to_vec`], with the given scale.
    pub fn from_vec(v: &[f64], scale: f64) -> Result<Pose> {
        if v.len() < 6 {
            return Err(Error::invalid(format!(
                "pose vector has {} values, needs at least 6",
                v.len()
            )));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(Error::invalid(format!(
                "pose vector has a non-finite value {x}"
            )));
        }
        Ok(Pose {
            rotation: Vec3::new(v[0], v[1], v[2]),
            translation: Vec3::new(v[3], v[4], v[5]),
            angles: v[6..].to_vec(),
            scale,
        })
    }

    /// From the reference release's layout: 31 values (rotation, translation, an unused
    /// root entry, 24 joint angles) and an optional 32nd, the scale.
    pub fn from_release(v: &[f64]) -> Result<Pose> {
        if v.len() != 31 && v.len() != 32 {
            return Err(Error::invalid(format!(
                "a release pose vector has 31 or 32 values, not {}",
                v.len()
            )));
        }
        let mut flat = v[..6].to_vec();
        flat.extend_from_slice(&v[7..31]);
        Pose::from_vec(&flat, v.get(31).copied().unwrap_or(1.0))
    }

    /// The angle of joint `j` (not the root, which has none).
    pub fn angle_index(root: usize, j: usize) -> usize {
        j - usize::from(j > root)
    }
}
