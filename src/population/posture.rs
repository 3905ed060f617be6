//! Standing postures beyond the A-pose, as joint-angle offsets on a subject's own posture:
//! for validation on postures that nothing was tuned on.
//!
//! Angles are radians by joint index of the release skeleton (25 joints, root 0); the model
//! frame has x the body's left, the body facing -y, z up.

use crate::rng::Rng;

/// A standing posture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Posture {
    /// The rest A-pose (the subject's own small variation about it).
    APose,
    /// Arms hanging at the sides.
    ArmsDown,
    /// Hands on the hips, elbows out.
    HandsOnHips,
    /// Arms raised 20-30 degrees forward.
    ArmsForward,
    /// Feet apart (each leg out by 8-12 degrees).
    FeetApart,
}

impl Posture {
    /// Every posture, the A-pose first.
    pub const ALL: [Posture; 5] = [
        Posture::APose,
        Posture::ArmsDown,
        Posture::HandsOnHips,
        Posture::ArmsForward,
        Posture::FeetApart,
    ];

    /// The posture of a name ([`Posture::name`]); None for any other.
    pub fn from_name(name: &str) -> Option<Posture> {
        Posture::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The name (as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Posture::APose => "a-pose",
            Posture::ArmsDown => "arms-down",
            Posture::HandsOnHips => "hands-on-hips",
            Posture::ArmsForward => "arms-forward",
            Posture::FeetApart => "feet-apart",
        }
    }
}

// Joint indices of the release skeleton (see `model::humanshape::RELEASE_JOINT_NAMES`).
const L_HIP_Y: usize = 2;
const R_HIP_Y: usize = 6;
const L_SHOULDER_X: usize = 12;
const L_SHOULDER_Y: usize = 13;
const L_SHOULDER_Z: usize = 14;
const L_ELBOW: usize = 15;
const R_SHOULDER_X: usize = 17;
const R_SHOULDER_Y: usize = 18;
const R_SHOULDER_Z: usize = 19;
const R_ELBOW: usize = 20;

/// Each arm's shoulder x, y, z and elbow joints, and the side's sign (left +1, right -1) for
/// the rotations about y and z, which mirror between the body halves.
const SIDES: [(usize, usize, usize, usize, f64); 2] = [
    (L_SHOULDER_X, L_SHOULDER_Y, L_SHOULDER_Z, L_ELBOW, 1.0),
    (R_SHOULDER_X, R_SHOULDER_Y, R_SHOULDER_Z, R_ELBOW, -1.0),
];

/// `base` (a subject's 25 angles about the A-pose) moved into `posture`, with a little
/// variation drawn from `rng` (a few degrees, so no two subjects stand alike). The rotations
/// were found on a generated body (`tests/population.rs` checks where the wrists, elbows and
/// ankles end up): shoulder_y with the side's sign brings an arm down towards the body,
/// shoulder_x negative raises both arms forward, elbow flexion is positive, hip_y with the
/// side's sign brings a leg in.
pub fn apply(posture: Posture, base: &[f64], rng: &mut Rng) -> Vec<f64> {
    let mut a = base.to_vec();
    let mut deg = |lo: f64, hi: f64| rng.range(lo, hi).to_radians();
    match posture {
        Posture::APose => {}
        Posture::ArmsDown => {
            let down = deg(34.0, 42.0);
            for (_, y, _, _, s) in SIDES {
                a[y] += s * down;
            }
        }
        Posture::HandsOnHips => {
            // The forearm turned inwards by the shoulder's three axes, the wrist at the side
            // of the iliac crest, the elbow out to the side.
            let (x, y, z, e) = (
                deg(40.0, 50.0),
                deg(-25.0, -15.0),
                deg(-65.0, -55.0),
                deg(25.0, 35.0),
            );
            for (sx, sy, sz, se, s) in SIDES {
                a[sx] += x;
                a[sy] += s * y;
                a[sz] += s * z;
                a[se] += e;
            }
        }
        Posture::ArmsForward => {
            let fwd = deg(20.0, 30.0);
            for (x, _, _, _, _) in SIDES {
                a[x] -= fwd;
            }
        }
        Posture::FeetApart => {
            let out = deg(8.0, 12.0);
            a[L_HIP_Y] -= out;
            a[R_HIP_Y] += out;
        }
    }
    a
}
