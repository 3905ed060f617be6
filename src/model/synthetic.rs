//! A procedural test model: a humanoid made of one closed tube per bone, with the reference
//! release's 25-joint skeleton, smooth blended skinning weights, a few CAESAR landmarks and
//! an orthonormal random shape basis.
//!
//! It is not a body model: it exists so that the core (forward pass, Jacobians, file
//! formats, benchmarks) can be tested and timed without any data. Models learned from the
//! MakeHuman population replace it for everything that needs real shapes.

use super::humanshape::RELEASE_JOINT_NAMES;
use super::skeleton::{Joint, Skeleton, SkinWeights};
use super::sscape::{ModelInfo, Region, SScape, SScapeParts};
use crate::geometry::mesh::normalize_or_zero;
use crate::geometry::Vec3;
use crate::rng::Rng;

struct Bone {
    joint: usize,
    a: Vec3,
    b: Vec3,
    radius: f64,
    parent_bone: Option<usize>,
    child_bone: Option<usize>,
    region: Region,
}

fn v(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

/// Joint positions (mm) of the synthetic A-pose, by joint index (release ids - 1).
fn joint_table() -> Vec<(usize, Option<usize>, Vec3, Vec3)> {
    // (index, parent, axis, position)
    let x = v(1.0, 0.0, 0.0);
    let y = v(0.0, 1.0, 0.0);
    let z = v(0.0, 0.0, 1.0);
    let arm = |s: f64| normalize_or_zero(v(s * 110.0, 0.0, -270.0));
    let flex = |s: f64| normalize_or_zero(arm(s).cross(&v(0.0, -1.0, 0.0)));
    let hip = |s: f64| v(s * 90.0, 0.0, 930.0);
    let sh = |s: f64| v(s * 190.0, 0.0, 1420.0);
    let el = |s: f64| sh(s) + arm(s) * 290.0;
    let wr = |s: f64| el(s) + arm(s) * 250.0;
    vec![
        (0, None, Vec3::zeros(), v(0.0, 0.0, 1000.0)),
        (1, Some(0), x, hip(1.0)),
        (2, Some(1), y, hip(1.0)),
        (3, Some(23), x, v(100.0, 0.0, 520.0)),
        (4, Some(3), x, v(105.0, 0.0, 90.0)),
        (5, Some(0), x, hip(-1.0)),
        (6, Some(5), y, hip(-1.0)),
        (7, Some(22), x, v(-100.0, 0.0, 520.0)),
        (8, Some(7), x, v(-105.0, 0.0, 90.0)),
        (9, Some(0), x, v(0.0, 0.0, 1100.0)),
        (10, Some(24), z, v(0.0, 0.0, 1100.0)),
        (11, Some(10), x, v(0.0, 0.0, 1480.0)),
        (12, Some(10), x, sh(1.0)),
        (13, Some(12), y, sh(1.0)),
        (14, Some(13), z, sh(1.0)),
        (15, Some(14), flex(1.0), el(1.0)),
        (16, Some(15), flex(1.0), wr(1.0)),
        (17, Some(10), x, sh(-1.0)),
        (18, Some(17), y, sh(-1.0)),
        (19, Some(18), z, sh(-1.0)),
        (20, Some(19), flex(-1.0), el(-1.0)),
        (21, Some(20), flex(-1.0), wr(-1.0)),
        (22, Some(6), z, hip(-1.0)),
        (23, Some(2), z, hip(1.0)),
        (24, Some(9), y, v(0.0, 0.0, 1100.0)),
    ]
}

/// The synthetic test model with `n_components` shape components (at most 90), seeded.
/// About 6,800 vertices and 13,500 triangles, stature about 1.75 m.
pub fn synthetic_model(n_components: usize, seed: u64) -> SScape {
    let table = joint_table();
    let pos = |j: usize| table[j].3;
    let arm = |s: f64| normalize_or_zero(v(s * 110.0, 0.0, -270.0));
    // Bones: 0 pelvis, 1 torso, 2 head, 3/4 thighs, 5/6 shanks, 7/8 feet, 9/10 upper arms,
    // 11/12 forearms, 13/14 hands.
    let bones = vec![
        Bone {
            joint: 0,
            a: v(0.0, 0.0, 870.0),
            b: pos(9),
            radius: 135.0,
            parent_bone: None,
            child_bone: Some(1),
            region: Region::Body,
        },
        Bone {
            joint: 10,
            a: pos(9),
            b: pos(11),
            radius: 140.0,
            parent_bone: Some(0),
            child_bone: Some(2),
            region: Region::Body,
        },
        Bone {
            joint: 11,
            a: pos(11),
            b: v(0.0, 0.0, 1750.0),
            radius: 85.0,
            parent_bone: Some(1),
            child_bone: None,
            region: Region::Head,
        },
        Bone {
            joint: 23,
            a: pos(1),
            b: pos(3),
            radius: 75.0,
            parent_bone: Some(0),
            child_bone: Some(5),
            region: Region::Body,
        },
        Bone {
            joint: 22,
            a: pos(5),
            b: pos(7),
            radius: 75.0,
            parent_bone: Some(0),
            child_bone: Some(6),
            region: Region::Body,
        },
        Bone {
            joint: 3,
            a: pos(3),
            b: pos(4),
            radius: 52.0,
            parent_bone: Some(3),
            child_bone: Some(7),
            region: Region::Body,
        },
        Bone {
            joint: 7,
            a: pos(7),
            b: pos(8),
            radius: 52.0,
            parent_bone: Some(4),
            child_bone: Some(8),
            region: Region::Body,
        },
        Bone {
            joint: 4,
            a: pos(4),
            b: pos(4) + v(0.0, -170.0, -60.0),
            radius: 38.0,
            parent_bone: Some(5),
            child_bone: None,
            region: Region::Feet,
        },
        Bone {
            joint: 8,
            a: pos(8),
            b: pos(8) + v(0.0, -170.0, -60.0),
            radius: 38.0,
            parent_bone: Some(6),
            child_bone: None,
            region: Region::Feet,
        },
        Bone {
            joint: 14,
            a: pos(14),
            b: pos(15),
            radius: 44.0,
            parent_bone: Some(1),
            child_bone: Some(11),
            region: Region::Body,
        },
        Bone {
            joint: 19,
            a: pos(19),
            b: pos(20),
            radius: 44.0,
            parent_bone: Some(1),
            child_bone: Some(12),
            region: Region::Body,
        },
        Bone {
            joint: 15,
            a: pos(15),
            b: pos(16),
            radius: 36.0,
            parent_bone: Some(9),
            child_bone: Some(13),
            region: Region::Body,
        },
        Bone {
            joint: 20,
            a: pos(20),
            b: pos(21),
            radius: 36.0,
            parent_bone: Some(10),
            child_bone: Some(14),
            region: Region::Body,
        },
        Bone {
            joint: 16,
            a: pos(16),
            b: pos(16) + arm(1.0) * 180.0,
            radius: 28.0,
            parent_bone: Some(11),
            child_bone: None,
            region: Region::Hands,
        },
        Bone {
            joint: 21,
            a: pos(21),
            b: pos(21) + arm(-1.0) * 180.0,
            radius: 28.0,
            parent_bone: Some(12),
            child_bone: None,
            region: Region::Hands,
        },
    ];
    let ns = 24usize;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut weights: Vec<Vec<(u32, f64)>> = Vec::new();
    let mut regions = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    // Per vertex (bone, t, radial direction) for the shape fields.
    let mut param: Vec<(usize, f64, f64, Vec3)> = Vec::new();
    for (bi, bone) in bones.iter().enumerate() {
        let dir = normalize_or_zero(bone.b - bone.a);
        let reference = if dir.x.abs() < 0.9 {
            v(1.0, 0.0, 0.0)
        } else {
            v(0.0, 1.0, 0.0)
        };
        let u = normalize_or_zero(dir.cross(&reference));
        let w = dir.cross(&u);
        let len = (bone.b - bone.a).norm();
        let nr = ((len / 16.0).round() as usize).max(4);
        let weight_at = |t: f64| -> Vec<(u32, f64)> {
            let mut l = Vec::new();
            let mut own = 1.0;
            if let (Some(p), true) = (bone.parent_bone, t < 0.25) {
                let wp = 0.5 * (1.0 - t / 0.25);
                l.push((bones[p].joint as u32, wp));
                own -= wp;
            }
            if let (Some(c), true) = (bone.child_bone, t > 0.75) {
                let wc = 0.5 * ((t - 0.75) / 0.25);
                l.push((bones[c].joint as u32, wc));
                own -= wc;
            }
            l.push((bone.joint as u32, own));
            l
        };
        let base = positions.len() as u32;
        for k in 0..nr {
            let t = k as f64 / (nr - 1) as f64;
            let r = bone.radius * (0.85 + 0.25 * (std::f64::consts::PI * t).sin());
            let c = bone.a + (bone.b - bone.a) * t;
            for s in 0..ns {
                let th = 2.0 * std::f64::consts::PI * s as f64 / ns as f64;
                let radial = u * th.cos() + w * th.sin();
                positions.push(c + radial * r);
                weights.push(weight_at(t));
                regions.push(bone.region);
                param.push((bi, t, th, radial));
            }
        }
        let cap_a = positions.len() as u32;
        positions.push(bone.a - dir * (0.3 * bone.radius));
        weights.push(weight_at(0.0));
        regions.push(bone.region);
        param.push((bi, 0.0, 0.0, -dir));
        let cap_b = positions.len() as u32;
        positions.push(bone.b + dir * (0.3 * bone.radius));
        weights.push(weight_at(1.0));
        regions.push(bone.region);
        param.push((bi, 1.0, 0.0, dir));
        let idx = |k: usize, s: usize| base + (k * ns + s % ns) as u32;
        for k in 0..nr - 1 {
            for s in 0..ns {
                let (a, b, c, d) = (idx(k, s), idx(k, s + 1), idx(k + 1, s + 1), idx(k + 1, s));
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            }
        }
        for s in 0..ns {
            faces.push([cap_a, idx(0, s + 1), idx(0, s)]);
            faces.push([cap_b, idx(nr - 1, s), idx(nr - 1, s + 1)]);
        }
    }
    let n = positions.len();
    // Shape fields: per bone, radial displacement times {1, t - 1/2, cos, sin, cos 2θ, (t - 1/2)²}.
    let n_fields = bones.len() * 6;
    let field = |f: usize, i: usize| -> Vec3 {
        let (b, t, th, radial) = param[i];
        if f / 6 != b {
            return Vec3::zeros();
        }
        let s = match f % 6 {
            0 => 1.0,
            1 => t - 0.5,
            2 => th.cos(),
            3 => th.sin(),
            4 => (2.0 * th).cos(),
            _ => (t - 0.5) * (t - 0.5) * 4.0,
        };
        radial * s
    };
    let d = n_components.min(n_fields);
    let mut rng = Rng::new(seed);
    let mut basis_rows: Vec<Vec<f64>> = Vec::with_capacity(d);
    while basis_rows.len() < d {
        let coef: Vec<f64> = (0..n_fields).map(|_| rng.normal()).collect();
        let mut row = vec![0.0; 3 * n];
        for i in 0..n {
            let (b, ..) = param[i];
            let mut dv = Vec3::zeros();
            for k in 0..6 {
                dv += field(b * 6 + k, i) * coef[b * 6 + k];
            }
            row[3 * i..3 * i + 3].copy_from_slice(dv.as_slice());
        }
        for q in &basis_rows {
            let dot: f64 = row.iter().zip(q).map(|(a, b)| a * b).sum();
            row.iter_mut().zip(q).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-6 {
            row.iter_mut().for_each(|x| *x /= norm);
            basis_rows.push(row);
        }
    }
    let mut basis = vec![0f32; 3 * n * d];
    for (k, row) in basis_rows.iter().enumerate() {
        for r in 0..3 * n {
            basis[k * 3 * n + r] = row[r] as f32;
        }
    }
    let eigenvalues: Vec<f64> = (0..d)
        .map(|k| (3000.0 * 0.85f64.powi(k as i32)).powi(2))
        .collect();
    let targets = [
        ("Sellion", v(0.0, -90.0, 1650.0)),
        ("Suprasternale", v(0.0, -140.0, 1440.0)),
        ("Cervicale", v(0.0, 140.0, 1470.0)),
        ("Rt. Acromion", v(-190.0, 0.0, 1470.0)),
        ("Lt. Acromion", v(190.0, 0.0, 1470.0)),
        ("Rt. Radial Styloid", pos(21) + v(0.0, -40.0, 0.0)),
        ("Lt. Radial Styloid", pos(16) + v(0.0, -40.0, 0.0)),
        ("Rt. Olecranon", pos(20) + v(0.0, 45.0, 0.0)),
        ("Lt. Olecranon", pos(15) + v(0.0, 45.0, 0.0)),
        ("Rt. ASIS", v(-110.0, -130.0, 1000.0)),
        ("Lt. ASIS", v(110.0, -130.0, 1000.0)),
        ("Rt. Femoral Lateral Epicn", pos(7) + v(-60.0, 0.0, 0.0)),
        ("Lt. Femoral Lateral Epicn", pos(3) + v(60.0, 0.0, 0.0)),
        ("Rt. Lateral Malleolus", pos(8) + v(-45.0, 0.0, 0.0)),
        ("Lt. Lateral Malleolus", pos(4) + v(45.0, 0.0, 0.0)),
        ("Crotch", v(0.0, 0.0, 860.0)),
    ];
    let landmarks: Vec<(String, u32)> = targets
        .iter()
        .map(|(name, p)| {
            let best = (0..n)
                .min_by(|&a, &b| {
                    (positions[a] - p)
                        .norm()
                        .total_cmp(&(positions[b] - p).norm())
                })
                .unwrap_or(0);
            (name.to_string(), best as u32)
        })
        .collect();
    let joints: Vec<Joint> = table
        .iter()
        .map(|&(j, parent, axis, rest)| Joint {
            name: RELEASE_JOINT_NAMES[j].into(),
            parent,
            axis,
            rest,
        })
        .collect();
    let skeleton = Skeleton::new(joints).expect("synthetic skeleton is valid");
    let weights =
        SkinWeights::from_lists(&weights, skeleton.len()).expect("synthetic weights are valid");
    let mean: Vec<f64> = positions.iter().flat_map(|p| p.iter().copied()).collect();
    let parts = |skeleton: Skeleton| SScapeParts {
        mean: mean.clone(),
        basis: basis.clone(),
        eigenvalues: eigenvalues.clone(),
        faces: faces.clone(),
        skeleton,
        weights: weights.clone(),
        landmarks: landmarks.clone(),
        regions: regions.clone(),
        info: ModelInfo {
            source: format!("bodyfit synthetic test model (tubes, seed {seed}); not a body model"),
            licence: "CC0-1.0".into(),
            notes: "for tests and benchmarks of the core only".into(),
        },
        regressor: None,
    };
    let first = SScape::new(parts(skeleton.clone())).expect("synthetic model is valid");
    // Store the regressed joint centres as the rest positions.
    let centres = first.joints(&[]);
    let mut skeleton = skeleton;
    for (j, c) in skeleton.joints.iter_mut().zip(centres) {
        j.rest = c;
    }
    SScape::new(parts(skeleton)).expect("synthetic model is valid")
}
