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

/// One tube of the model: its joint, its ends (`E`: [`At`] in the table, positions once
/// resolved), radius (mm), blend neighbours and region.
struct Bone<E = Vec3> {
    joint: usize,
    a: E,
    b: E,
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

/// Where a bone end or a landmark target lies: a joint's position, a fixed point, a joint's
/// position plus an offset, or a hand's tip (the wrist plus 180 mm along that side's arm).
#[derive(Clone, Copy)]
enum At {
    Joint(usize),
    Point(f64, f64, f64),
    Offset(usize, f64, f64, f64),
    HandTip(usize, f64),
}

/// The bones: 0 pelvis, 1 torso, 2 head, 3/4 thighs, 5/6 shanks, 7/8 feet, 9/10 upper arms,
/// 11/12 forearms, 13/14 hands. Columns: joint, ends, radius (mm), parent and child bone,
/// region.
#[rustfmt::skip]
const BONES: [Bone<At>; 15] = {
    use At::*;
    const fn b(
        joint: usize,
        a: At,
        b: At,
        radius: f64,
        parent_bone: Option<usize>,
        child_bone: Option<usize>,
        region: Region,
    ) -> Bone<At> {
        Bone {
            joint,
            a,
            b,
            radius,
            parent_bone,
            child_bone,
            region,
        }
    }
    const BODY: Region = Region::Body;
    [
        b(0, Point(0.0, 0.0, 870.0), Joint(9), 135.0, None, Some(1), BODY),
        b(10, Joint(9), Joint(11), 140.0, Some(0), Some(2), BODY),
        b(11, Joint(11), Point(0.0, 0.0, 1750.0), 85.0, Some(1), None, Region::Head),
        b(23, Joint(1), Joint(3), 75.0, Some(0), Some(5), BODY),
        b(22, Joint(5), Joint(7), 75.0, Some(0), Some(6), BODY),
        b(3, Joint(3), Joint(4), 52.0, Some(3), Some(7), BODY),
        b(7, Joint(7), Joint(8), 52.0, Some(4), Some(8), BODY),
        b(4, Joint(4), Offset(4, 0.0, -170.0, -60.0), 38.0, Some(5), None, Region::Feet),
        b(8, Joint(8), Offset(8, 0.0, -170.0, -60.0), 38.0, Some(6), None, Region::Feet),
        b(14, Joint(14), Joint(15), 44.0, Some(1), Some(11), BODY),
        b(19, Joint(19), Joint(20), 44.0, Some(1), Some(12), BODY),
        b(15, Joint(15), Joint(16), 36.0, Some(9), Some(13), BODY),
        b(20, Joint(20), Joint(21), 36.0, Some(10), Some(14), BODY),
        b(16, Joint(16), HandTip(16, 1.0), 28.0, Some(11), None, Region::Hands),
        b(21, Joint(21), HandTip(21, -1.0), 28.0, Some(12), None, Region::Hands),
    ]
};

/// The CAESAR landmarks the model carries: each at the vertex nearest its target.
const LANDMARK_TARGETS: [(&str, At); 16] = {
    use At::*;
    [
        ("Sellion", Point(0.0, -90.0, 1650.0)),
        ("Suprasternale", Point(0.0, -140.0, 1440.0)),
        ("Cervicale", Point(0.0, 140.0, 1470.0)),
        ("Rt. Acromion", Point(-190.0, 0.0, 1470.0)),
        ("Lt. Acromion", Point(190.0, 0.0, 1470.0)),
        ("Rt. Radial Styloid", Offset(21, 0.0, -40.0, 0.0)),
        ("Lt. Radial Styloid", Offset(16, 0.0, -40.0, 0.0)),
        ("Rt. Olecranon", Offset(20, 0.0, 45.0, 0.0)),
        ("Lt. Olecranon", Offset(15, 0.0, 45.0, 0.0)),
        ("Rt. ASIS", Point(-110.0, -130.0, 1000.0)),
        ("Lt. ASIS", Point(110.0, -130.0, 1000.0)),
        ("Rt. Femoral Lateral Epicn", Offset(7, -60.0, 0.0, 0.0)),
        ("Lt. Femoral Lateral Epicn", Offset(3, 60.0, 0.0, 0.0)),
        ("Rt. Lateral Malleolus", Offset(8, -45.0, 0.0, 0.0)),
        ("Lt. Lateral Malleolus", Offset(4, 45.0, 0.0, 0.0)),
        ("Crotch", Point(0.0, 0.0, 860.0)),
    ]
};

/// The position of `at` with the joint positions of `table`.
fn resolve(at: At, table: &[(usize, Option<usize>, Vec3, Vec3)]) -> Vec3 {
    let arm = |s: f64| normalize_or_zero(v(s * 110.0, 0.0, -270.0));
    match at {
        At::Joint(j) => table[j].3,
        At::Point(x, y, z) => v(x, y, z),
        At::Offset(j, x, y, z) => table[j].3 + v(x, y, z),
        At::HandTip(j, s) => table[j].3 + arm(s) * 180.0,
    }
}

/// The tubes' mesh: vertices with their skinning weights, regions and shape-field
/// parameters (bone, t along it, angle, radial direction), and triangles.
#[derive(Default)]
struct Tubes {
    positions: Vec<Vec3>,
    weights: Vec<Vec<(u32, f64)>>,
    regions: Vec<Region>,
    faces: Vec<[u32; 3]>,
    param: Vec<(usize, f64, f64, Vec3)>,
}

impl Tubes {
    fn push(
        &mut self,
        p: Vec3,
        w: Vec<(u32, f64)>,
        region: Region,
        param: (usize, f64, f64, Vec3),
    ) {
        self.positions.push(p);
        self.weights.push(w);
        self.regions.push(region);
        self.param.push(param);
    }
}

/// One closed tube per bone, 24 vertices around; weights blend into the parent bone over the
/// first quarter and into the child over the last.
fn tubes(bones: &[Bone]) -> Tubes {
    let ns = 24usize;
    let mut m = Tubes::default();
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
        let base = m.positions.len() as u32;
        for k in 0..nr {
            let t = k as f64 / (nr - 1) as f64;
            let r = bone.radius * (0.85 + 0.25 * (std::f64::consts::PI * t).sin());
            let c = bone.a + (bone.b - bone.a) * t;
            for s in 0..ns {
                let th = 2.0 * std::f64::consts::PI * s as f64 / ns as f64;
                let radial = u * th.cos() + w * th.sin();
                m.push(
                    c + radial * r,
                    weight_at(t),
                    bone.region,
                    (bi, t, th, radial),
                );
            }
        }
        let cap_a = m.positions.len() as u32;
        m.push(
            bone.a - dir * (0.3 * bone.radius),
            weight_at(0.0),
            bone.region,
            (bi, 0.0, 0.0, -dir),
        );
        let cap_b = m.positions.len() as u32;
        m.push(
            bone.b + dir * (0.3 * bone.radius),
            weight_at(1.0),
            bone.region,
            (bi, 1.0, 0.0, dir),
        );
        let idx = |k: usize, s: usize| base + (k * ns + s % ns) as u32;
        for k in 0..nr - 1 {
            for s in 0..ns {
                let (a, b, c, d) = (idx(k, s), idx(k, s + 1), idx(k + 1, s + 1), idx(k + 1, s));
                m.faces.push([a, b, c]);
                m.faces.push([a, c, d]);
            }
        }
        for s in 0..ns {
            m.faces.push([cap_a, idx(0, s + 1), idx(0, s)]);
            m.faces.push([cap_b, idx(nr - 1, s), idx(nr - 1, s + 1)]);
        }
    }
    m
}

/// An orthonormal random shape basis of `n_components` rows (at most 6 per bone) over the
/// tubes' shape fields: per bone, radial displacement times {1, t - 1/2, cos, sin, cos 2θ,
/// (t - 1/2)²}, mixed with seeded normal coefficients and orthonormalized (Gram-Schmidt).
/// Returns the basis (f32, row-major D x 3N) and its eigenvalues (mm²).
fn shape_basis(
    param: &[(usize, f64, f64, Vec3)],
    n_bones: usize,
    n_components: usize,
    seed: u64,
) -> (Vec<f32>, Vec<f64>) {
    let n = param.len();
    let n_fields = n_bones * 6;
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
    (basis, eigenvalues)
}

/// The synthetic test model with `n_components` shape components (at most 90), seeded.
/// About 6,800 vertices and 13,500 triangles, stature about 1.75 m.
pub fn synthetic_model(n_components: usize, seed: u64) -> SScape {
    let table = joint_table();
    let bones: Vec<Bone> = BONES
        .iter()
        .map(|b| Bone {
            joint: b.joint,
            a: resolve(b.a, &table),
            b: resolve(b.b, &table),
            radius: b.radius,
            parent_bone: b.parent_bone,
            child_bone: b.child_bone,
            region: b.region,
        })
        .collect();
    let m = tubes(&bones);
    let positions = &m.positions;
    let n = positions.len();
    let (basis, eigenvalues) = shape_basis(&m.param, bones.len(), n_components, seed);
    let landmarks: Vec<(String, u32)> = LANDMARK_TARGETS
        .iter()
        .map(|(name, at)| {
            let p = resolve(*at, &table);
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
        SkinWeights::from_lists(&m.weights, skeleton.len()).expect("synthetic weights are valid");
    let mean: Vec<f64> = positions.iter().flat_map(|p| p.iter().copied()).collect();
    let parts = |skeleton: Skeleton| SScapeParts {
        mean: mean.clone(),
        basis: basis.clone(),
        eigenvalues: eigenvalues.clone(),
        faces: m.faces.clone(),
        skeleton,
        weights: weights.clone(),
        landmarks: landmarks.clone(),
        regions: m.regions.clone(),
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
