//! Bodies from phenotype parameters (MakeHuman's macro formula), local modifiers, and the
//! MakeHuman rig reduced to the S-SCAPE skeleton.

use super::assets::{Assets, JointRef, Param, N_BODY};
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::humanshape::{release_skeleton, RELEASE_JOINT_NAMES};
use crate::model::skeleton::{Skeleton, SkinWeights};

/// Phenotype parameters, each in [0, 1] (values outside are clamped to the anchors):
/// gender (male 0, female 1), age (baby 0, child 1/3, young 2/3, old 1), muscle and weight
/// (min 0, average 0.5, max 1), height (min 0, max 1), proportions (ideal 0, uncommon 1),
/// race (african, asian, caucasian; non-negative, normalised to sum 1).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Phenotype {
    pub gender: f64,
    pub age: f64,
    pub muscle: f64,
    pub weight: f64,
    pub height: f64,
    pub proportions: f64,
    pub race: [f64; 3],
}

impl Default for Phenotype {
    fn default() -> Self {
        Phenotype {
            gender: 0.5,
            age: 0.5,
            muscle: 0.5,
            weight: 0.5,
            height: 0.5,
            proportions: 0.5,
            race: [1.0 / 3.0; 3],
        }
    }
}

/// Linear "hat" interpolation weights of `x` over `anchors` (ascending), `x` clamped.
pub fn hat_weights(x: f64, anchors: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; anchors.len()];
    let x = x.clamp(anchors[0], anchors[anchors.len() - 1]);
    for i in 0..anchors.len() - 1 {
        if x <= anchors[i + 1] {
            let t = (x - anchors[i]) / (anchors[i + 1] - anchors[i]);
            w[i] = 1.0 - t;
            w[i + 1] = t;
            return w;
        }
    }
    w[anchors.len() - 1] = 1.0;
    w
}

/// Age in years -> age parameter, by MakeHuman's nominal anchors (1 y -> 0, 11 y -> 1/3,
/// 25 y -> 2/3, 90 y -> 1), piecewise linear. 18 y -> 0.5, 40 y -> 0.744, 65 y -> 0.872.
pub fn age_parameter(years: f64) -> f64 {
    let ys = [1.0, 11.0, 25.0, 90.0];
    let ps = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
    let y = years.clamp(ys[0], ys[3]);
    let k = (0..3).find(|&k| y <= ys[k + 1]).unwrap_or(2);
    ps[k] + (y - ys[k]) / (ys[k + 1] - ys[k]) * (ps[k + 1] - ps[k])
}

impl Phenotype {
    fn weights(&self, p: Param) -> Vec<f64> {
        match p {
            Param::Gender => hat_weights(self.gender, &[0.0, 1.0]),
            // Newborn (-1/3) is not generated: the age range starts at baby (0).
            Param::Age => {
                let mut w = vec![0.0];
                w.extend(hat_weights(self.age, &[0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]));
                w
            }
            Param::Muscle => hat_weights(self.muscle, &[0.0, 0.5, 1.0]),
            Param::Weight => hat_weights(self.weight, &[0.0, 0.5, 1.0]),
            Param::Height => hat_weights(self.height, &[0.0, 1.0]),
            Param::Proportions => hat_weights(self.proportions, &[0.0, 1.0]),
            Param::Race => {
                let r = self.race.map(|x| x.max(0.0));
                let s: f64 = r.iter().sum();
                if s > 0.0 {
                    r.iter().map(|x| x / s).collect()
                } else {
                    vec![1.0 / 3.0; 3]
                }
            }
        }
    }

    /// Check every value is finite.
    pub fn validate(&self) -> Result<()> {
        let all = [
            self.gender,
            self.age,
            self.muscle,
            self.weight,
            self.height,
            self.proportions,
        ];
        if all.iter().chain(&self.race).any(|x| !x.is_finite()) {
            return Err(Error::invalid(format!(
                "phenotype has a non-finite value: {self:?}"
            )));
        }
        Ok(())
    }
}

/// The full-resolution shaped mesh (N_FULL vertices, dm, OBJ frame): base + the macro
/// targets weighted by the phenotype + local modifiers `(index into assets.locals, value in
/// [-1, 1])` (negative values use the pair's decrease target).
pub fn full_body(a: &Assets, ph: &Phenotype, locals: &[(usize, f64)]) -> Result<Vec<Vec3>> {
    ph.validate()?;
    let mut v = a.base.clone();
    for (m, c) in a.macros.iter().zip(macro_coefficients(a, ph)) {
        if c != 0.0 {
            add(&mut v, &m.target.deltas, c);
        }
    }
    for &(i, x) in locals {
        let pair = a
            .locals
            .get(i)
            .ok_or_else(|| Error::invalid(format!("no local modifier {i}")))?;
        let t = if x < 0.0 {
            &pair.negative
        } else {
            &pair.positive
        };
        if let Some(t) = t {
            add(&mut v, &t.deltas, x.abs());
        }
    }
    Ok(v)
}

/// Each macro target's coefficient for `ph`: the product, over the parts of the target's
/// name, of the phenotype's interpolation weights (in the order of `a.macros`).
pub fn macro_coefficients(a: &Assets, ph: &Phenotype) -> Vec<f64> {
    let cache: Vec<(Param, Vec<f64>)> = [
        Param::Gender,
        Param::Age,
        Param::Muscle,
        Param::Weight,
        Param::Height,
        Param::Proportions,
        Param::Race,
    ]
    .iter()
    .map(|&p| (p, ph.weights(p)))
    .collect();
    let w = |p: Param, k: usize| {
        cache
            .iter()
            .find(|c| c.0 == p)
            .map(|c| c.1[k])
            .unwrap_or(0.0)
    };
    a.macros
        .iter()
        .map(|m| m.factors.iter().map(|&(p, k)| w(p, k)).product())
        .collect()
}

fn add(v: &mut [Vec3], deltas: &[(u32, [f32; 3])], c: f64) {
    for &(i, d) in deltas {
        let p = &mut v[i as usize];
        p.x += c * d[0] as f64;
        p.y += c * d[1] as f64;
        p.z += c * d[2] as f64;
    }
}

/// OBJ frame (dm, +Y up, +Z forward) -> model frame (mm, z up, facing -y).
pub fn obj_to_model(p: &Vec3) -> Vec3 {
    Vec3::new(100.0 * p.x, -100.0 * p.z, 100.0 * p.y)
}

/// The MakeHuman default rig reduced to the reference release's 25-joint skeleton: each
/// rig bone's weights are merged into its nearest kept ancestor (15 skinned bones), joint
/// centres come from the rig's joint cubes.
#[derive(Clone, Debug)]
pub struct ReducedRig {
    /// Skinning weights of the N_BODY body vertices over the 25 joints.
    pub weights: SkinWeights,
    /// Where each of the 25 joints sits (a rig bone's head).
    pub joint_refs: Vec<JointRef>,
}

/// Rig bone whose head places each of the 25 joints (by joint index).
const JOINT_BONES: [&str; 25] = [
    "spine05",
    "upperleg01.L",
    "upperleg01.L",
    "lowerleg01.L",
    "foot.L",
    "upperleg01.R",
    "upperleg01.R",
    "lowerleg01.R",
    "foot.R",
    "spine04",
    "spine04",
    "neck01",
    "upperarm01.L",
    "upperarm01.L",
    "upperarm01.L",
    "lowerarm01.L",
    "wrist.L",
    "upperarm01.R",
    "upperarm01.R",
    "upperarm01.R",
    "lowerarm01.R",
    "wrist.R",
    "upperleg01.R",
    "upperleg01.L",
    "spine04",
];

/// The rig bones that start each of the 15 skinned S-SCAPE bones, with the joint index that
/// carries its weights.
const BONE_STARTS: [(&str, usize); 15] = [
    ("root", 0),
    ("spine04", 10),
    ("neck01", 11),
    ("upperleg01.L", 23),
    ("lowerleg01.L", 3),
    ("foot.L", 4),
    ("upperleg01.R", 22),
    ("lowerleg01.R", 7),
    ("foot.R", 8),
    ("upperarm01.L", 14),
    ("lowerarm01.L", 15),
    ("wrist.L", 16),
    ("upperarm01.R", 19),
    ("lowerarm01.R", 20),
    ("wrist.R", 21),
];

impl ReducedRig {
    /// Reduce the assets' default rig.
    pub fn new(a: &Assets) -> Result<ReducedRig> {
        let target_of = |bone: &str| -> Result<usize> {
            let mut b = bone.to_string();
            for _ in 0..200 {
                if let Some(&(_, j)) = BONE_STARTS.iter().find(|(n, _)| *n == b) {
                    return Ok(j);
                }
                match a.rig.get(&b).and_then(|r| r.parent.clone()) {
                    Some(p) => b = p,
                    None => {
                        return Err(Error::invalid(format!(
                            "rig bone {bone} has no kept ancestor"
                        )))
                    }
                }
            }
            Err(Error::invalid(format!(
                "rig bone {bone}: parent chain too long"
            )))
        };
        let mut lists: Vec<Vec<(u32, f64)>> = vec![Vec::new(); N_BODY];
        for (bone, ws) in &a.bone_weights {
            let j = target_of(bone)? as u32;
            for &(i, w) in ws {
                if (i as usize) < N_BODY && w > 0.0 {
                    lists[i as usize].push((j, w));
                }
            }
        }
        if let Some(i) = lists.iter().position(|l| l.is_empty()) {
            return Err(Error::invalid(format!(
                "body vertex {i} has no skinning weight in the default rig"
            )));
        }
        let weights = SkinWeights::from_lists(&lists, 25)?;
        let joint_refs = JOINT_BONES
            .iter()
            .map(|b| {
                a.rig
                    .get(*b)
                    .map(|r| r.head.clone())
                    .ok_or_else(|| Error::invalid(format!("the default rig has no bone {b}")))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(ReducedRig {
            weights,
            joint_refs,
        })
    }
}

/// A generated body in the model frame.
#[derive(Clone, Debug)]
pub struct Body {
    /// N_BODY vertices (mm, z up, feet on z = 0, facing -y), rest (A) posture.
    pub positions: Vec<Vec3>,
    /// The 25 joint centres (mm), from the rig's joint cubes.
    pub joints: Vec<Vec3>,
}

impl Body {
    /// Stature: vertical extent (mm).
    pub fn stature(&self) -> f64 {
        let (lo, hi) = crate::geometry::mesh::bounds(&self.positions).unwrap_or_default();
        hi.z - lo.z
    }

    /// The skeleton of this body (joint centres as rest positions).
    pub fn skeleton(&self) -> Skeleton {
        release_skeleton(&self.joints)
    }
}

/// Generate a body: phenotype + local modifiers -> model frame, with its joints.
pub fn generate(
    a: &Assets,
    rig: &ReducedRig,
    ph: &Phenotype,
    locals: &[(usize, f64)],
) -> Result<Body> {
    let full = full_body(a, ph, locals)?;
    let floor = full[..N_BODY]
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    let to_model = |p: &Vec3| obj_to_model(&Vec3::new(p.x, p.y - floor, p.z));
    let positions = full[..N_BODY].iter().map(to_model).collect();
    let joints = rig
        .joint_refs
        .iter()
        .map(|r| a.joint_position(r, &full).map(|p| to_model(&p)))
        .collect::<Result<Vec<_>>>()?;
    debug_assert_eq!(RELEASE_JOINT_NAMES.len(), 25);
    Ok(Body { positions, joints })
}
