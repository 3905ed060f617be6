//! The registration template: the MakeHuman body simplified to about 6,500 vertices with
//! meshoptimizer, whose vertices are a subset of the body's, so the barycentric map onto the
//! full-resolution body is exact (each template vertex has weights (1, 0, 0) on one body
//! vertex) and every generated body has an exactly registered template-topology version.

use crate::error::{Error, Result};
use crate::geometry::mesh::check_closed_manifold;
use crate::geometry::Vec3;
use crate::makehuman::assets::{Assets, N_BODY};
use crate::makehuman::body::{generate, Body, Phenotype, ReducedRig};
use crate::model::skeleton::SkinWeights;
use crate::model::Region;

/// The template.
#[derive(Clone, Debug)]
pub struct Template {
    /// For each of the T template vertices, the body vertex it is (the barycentric map).
    pub vertex_ids: Vec<u32>,
    /// Triangles over template vertices, counter-clockwise from outside.
    pub faces: Vec<[u32; 3]>,
    /// Skinning weights over the 25 joints (the body's, restricted).
    pub weights: SkinWeights,
    /// Region labels (from the dominant bone: head, hands, feet, body).
    pub regions: Vec<Region>,
    /// CAESAR landmarks as template vertices (see [`landmark_rules`]).
    pub landmarks: Vec<(String, u32)>,
}

impl Template {
    /// Simplify the default body to about `target_vertices` vertices and fix the landmarks.
    pub fn build(a: &Assets, rig: &ReducedRig, target_vertices: usize) -> Result<Template> {
        let body = generate(a, rig, &Phenotype::default(), &[])?;
        let pos: Vec<f32> = body
            .positions
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect();
        let bytes: &[u8] = unsafe_cast(&pos);
        let adapter = meshopt::VertexDataAdapter::new(bytes, 12, 0)
            .map_err(|e| Error::invalid(format!("meshopt: {e:?}")))?;
        let indices: Vec<u32> = a.body_faces.iter().flatten().copied().collect();
        // A closed genus-0 triangle mesh has F = 2V - 4.
        let mut target = 3 * (2 * target_vertices).saturating_sub(4);
        let mut simplified = Vec::new();
        for _ in 0..6 {
            simplified = meshopt::simplify(
                &indices,
                &adapter,
                target,
                0.05,
                meshopt::SimplifyOptions::Regularize,
                None,
            );
            let nv = count_unique(&simplified);
            if nv.abs_diff(target_vertices) * 200 < target_vertices {
                break;
            }
            target = (target as f64 * target_vertices as f64 / nv.max(1) as f64) as usize / 3 * 3;
        }
        let mut vertex_ids: Vec<u32> = simplified.clone();
        vertex_ids.sort_unstable();
        vertex_ids.dedup();
        let mut remap = vec![u32::MAX; N_BODY];
        for (t, &v) in vertex_ids.iter().enumerate() {
            remap[v as usize] = t as u32;
        }
        let faces: Vec<[u32; 3]> = simplified
            .chunks_exact(3)
            .map(|t| {
                [
                    remap[t[0] as usize],
                    remap[t[1] as usize],
                    remap[t[2] as usize],
                ]
            })
            .collect();
        check_closed_manifold(&faces).map_err(|e| {
            Error::invalid(format!("simplified template is not a closed manifold: {e}"))
        })?;
        let lists: Vec<Vec<(u32, f64)>> = vertex_ids
            .iter()
            .map(|&v| {
                rig.weights
                    .of(v as usize)
                    .map(|(j, w)| (j as u32, w))
                    .collect()
            })
            .collect();
        let weights = SkinWeights::from_lists(&lists, 25)?;
        let regions = (0..vertex_ids.len())
            .map(|i| match weights.dominant(i) {
                11 => Region::Head,
                16 | 21 => Region::Hands,
                4 | 8 => Region::Feet,
                _ => Region::Body,
            })
            .collect();
        let mut t = Template {
            vertex_ids,
            faces,
            weights,
            regions,
            landmarks: Vec::new(),
        };
        let tpos = t.restrict(&body.positions);
        t.landmarks = landmark_rules(&tpos, &body, &t.regions, &t.weights, &t.faces);
        Ok(t)
    }

    /// Number of template vertices.
    pub fn len(&self) -> usize {
        self.vertex_ids.len()
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.vertex_ids.is_empty()
    }

    /// The template-topology version of a body (N_BODY positions -> T positions).
    pub fn restrict(&self, body: &[Vec3]) -> Vec<Vec3> {
        self.vertex_ids.iter().map(|&v| body[v as usize]).collect()
    }
}

fn count_unique(idx: &[u32]) -> usize {
    let mut v = idx.to_vec();
    v.sort_unstable();
    v.dedup();
    v.len()
}

fn unsafe_cast(v: &[f32]) -> &[u8] {
    // SAFETY: f32 has no invalid bit patterns and u8 has alignment 1; the byte slice covers
    // exactly the same memory.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const u8, std::mem::size_of_val(v)) }
}

/// The landmark definitions, applied once to the template on the default body. Each is a
/// rule "the vertex of a neighbourhood that is extreme in a direction" (model frame: x the
/// body's left, -y forward, z up; "Rt." is the body's right, -x). Table in docs/template.md.
pub fn landmark_rules(
    p: &[Vec3],
    body: &Body,
    regions: &[Region],
    weights: &SkinWeights,
    faces: &[[u32; 3]],
) -> Vec<(String, u32)> {
    let skel = body.skeleton();
    let j = |n: &str| body.joints[skel.find(n).expect("release joint")];
    let head: Vec<usize> = (0..p.len())
        .filter(|&i| regions[i] == Region::Head)
        .collect();
    let top = head
        .iter()
        .map(|&i| p[i].z)
        .fold(f64::NEG_INFINITY, f64::max);
    let best = |filter: &dyn Fn(&Vec3, usize) -> bool, score: &dyn Fn(&Vec3) -> f64| {
        (0..p.len())
            .filter(|&i| filter(&p[i], i))
            .max_by(|&a, &b| score(&p[a]).total_cmp(&score(&p[b])))
    };
    let mut out: Vec<(String, u32)> = Vec::new();
    let mut put =
        |name: &str, filter: &dyn Fn(&Vec3, usize) -> bool, score: &dyn Fn(&Vec3) -> f64| {
            if let Some(b) = best(filter, score) {
                out.push((name.to_string(), b as u32));
            }
        };
    let near = |c: Vec3, r: f64| move |q: &Vec3, _: usize| (q - c).norm() < r;
    // A slab through a joint centre, across the body's depth (for medial/lateral points).
    let slab =
        |c: Vec3, r: f64| move |q: &Vec3, _: usize| (q - c).norm() < r && (q.y - c.y).abs() < 12.0;
    let is_head = |i: usize| regions[i] == Region::Head;
    // Vertices that move with an arm (dominant bone a shoulder, elbow or wrist): kept out of
    // the trunk's lateral-most points, which an arm hanging beside the trunk would win.
    let on_arm = |i: usize| (12..=21).contains(&weights.dominant(i));
    let normals = crate::geometry::mesh::vertex_normals(p, faces);
    let stature = top - p.iter().map(|q| q.z).fold(f64::INFINITY, f64::min);
    // Head.
    put(
        "Sellion",
        &|q, i| is_head(i) && q.x.abs() < 8.0 && (q.z - (top - 115.0)).abs() < 12.0,
        &|q| -q.y,
    );
    for (side, s) in [("Rt.", -1.0), ("Lt.", 1.0)] {
        put(
            &format!("{side} Infraorbitale"),
            &|q, i| is_head(i) && (q.x - s * 32.0).abs() < 8.0 && (q.z - (top - 140.0)).abs() < 8.0,
            &|q| -q.y,
        );
        put(
            &format!("{side} Tragion"),
            &|q, i| is_head(i) && (q.z - (top - 125.0)).abs() < 10.0,
            &|q| s * q.x,
        );
    }
    put(
        "Supramenton",
        &|q, i| is_head(i) && q.x.abs() < 8.0 && (q.z - (top - 200.0)).abs() < 10.0,
        &|q| -q.y,
    );
    put(
        "Nuchale",
        &|q, i| is_head(i) && q.x.abs() < 8.0 && (q.z - (top - 150.0)).abs() < 10.0,
        &|q| q.y,
    );
    // Neck and trunk.
    let sh_l = j("left_shoulder_x");
    let sh_r = j("right_shoulder_x");
    let sh_z = 0.5 * (sh_l.z + sh_r.z);
    let waist = j("torso_x");
    let hip_l = j("left_hip_x");
    let hip_r = j("right_hip_x");
    put(
        "Cervicale",
        &|q, _| q.x.abs() < 8.0 && (q.z - j("neck").z).abs() < 15.0,
        &|q| q.y,
    );
    let supra = |q: &Vec3, _: usize| q.x.abs() < 8.0 && (q.z - (sh_z + 15.0)).abs() < 10.0;
    put("Suprasternale", &supra, &|q| -q.y);
    // The sternum's body ends about 0.105 statures below the notch (adults 150-220 mm).
    let supra_z = best(&supra, &|q| -q.y).map_or(sh_z, |i| p[i].z);
    put(
        "Substernale",
        &|q, _| q.x.abs() < 8.0 && (q.z - (supra_z - 0.105 * stature)).abs() < 10.0,
        &|q| -q.y,
    );
    // The 10th ribs' lowest points: half way from the shoulder joints to the hip joints.
    let rib_z = sh_z - 0.5 * (sh_z - 0.5 * (hip_l.z + hip_r.z));
    put(
        "Waist, Preferred, Post.",
        &|q, _| q.x.abs() < 8.0 && (q.z - waist.z).abs() < 10.0,
        &|q| q.y,
    );
    put("Crotch", &|q, _| q.x.abs() < 10.0 && q.z < hip_l.z, &|q| {
        -q.z
    });
    for (side, s, sh, hip, arm) in [
        ("Rt.", -1.0, sh_r, hip_r, "right"),
        ("Lt.", 1.0, sh_l, hip_l, "left"),
    ] {
        let elbow = j(&format!("{arm}_elbow"));
        let wrist = j(&format!("{arm}_wrist"));
        let knee = j(&format!("{arm}_knee"));
        let ankle = j(&format!("{arm}_ankle"));
        let arm_b = |i: usize| regions[i] != Region::Head;
        put(
            &format!("{side} Clavicale"),
            &|q, i| arm_b(i) && (q - Vec3::new(s * 70.0, sh.y, sh_z + 15.0)).norm() < 40.0,
            &|q| -q.y,
        );
        put(&format!("{side} Acromion"), &near(sh, 90.0), &|q| {
            q.z + 0.6 * s * q.x
        });
        // The most forward point of the breast: on the chest beside the sternum, the most
        // anterior, near-ties (a flat chest) going to the typical 95 mm from the midline.
        put(
            &format!("{side} Thelion/Bustpoint"),
            &|q, i| {
                !on_arm(i)
                    && s * q.x > 60.0
                    && s * q.x < 130.0
                    && q.z < sh_z - 100.0
                    && q.z > sh_z - 210.0
            },
            &|q| -q.y - 0.1 * (s * q.x - 95.0).abs(),
        );
        put(
            &format!("{side} 10th Rib"),
            &|q, i| !on_arm(i) && (q.z - rib_z).abs() < 10.0 && s * q.x > 0.0,
            &|q| s * q.x,
        );
        // The front tip of the hip bone (Bell et al.'s relation to the hip joint centre: 30%
        // of the ASIS breadth above it) at 0.72 of the trunk's half-width there, the most
        // forward point of that column.
        let half_width = |z: f64| {
            best(
                &|q, i| !on_arm(i) && (q.z - z).abs() < 10.0 && s * q.x > 0.0,
                &|q| s * q.x,
            )
            .map_or(s * hip.x * 1.8, |i| s * p[i].x)
        };
        let asis_x = 0.72 * half_width(hip.z + 75.0);
        let asis_z = hip.z + 0.3 * 2.0 * asis_x;
        put(
            &format!("{side} ASIS"),
            &|q, i| !on_arm(i) && (q.z - asis_z).abs() < 15.0 && (s * q.x - asis_x).abs() < 10.0,
            &|q| -q.y,
        );
        // The iliac crest's top, on the side: between the ASIS and the 10th rib.
        let ilio_z = asis_z + 0.45 * (rib_z - asis_z);
        put(
            &format!("{side} PSIS"),
            &near(Vec3::new(hip.x * 0.6, hip.y, hip.z + 80.0), 130.0),
            &|q| q.y,
        );
        put(
            &format!("{side} Iliocristale"),
            &|q, i| !on_arm(i) && (q.z - ilio_z).abs() < 10.0 && s * q.x > 0.0,
            &|q| s * q.x,
        );
        put(
            &format!("{side} Trochanterion"),
            &|q, _| (q.z - hip.z).abs() < 15.0 && s * q.x > 0.0 && s * q.x < s * sh.x * 1.2,
            &|q| s * q.x,
        );
        // The armpit's apex: the highest downward-facing point under the shoulder joint.
        // The folds' lowest points lie 45 mm in front of and behind it (adults: 70-130 mm
        // apart), where the arm meets the chest and the back.
        let apex = (0..p.len())
            .filter(|&i| {
                let q = p[i];
                normals[i].z < -0.5
                    && (q.y - sh.y).abs() < 20.0
                    && (s * (q.x - sh.x)).abs() < 60.0
                    && q.z < sh.z - 30.0
                    && q.z > sh.z - 200.0
            })
            .max_by(|&a, &b| p[a].z.total_cmp(&p[b].z))
            .map(|i| p[i])
            .unwrap_or(sh - Vec3::new(0.0, 0.0, 90.0));
        for (name, dy) in [("Axilla, Ant", -45.0), ("Axilla, Post.", 45.0)] {
            let c = apex + Vec3::new(0.0, dy, -10.0);
            put(&format!("{side} {name}"), &|_, _| true, &|q| {
                -(q - c).norm()
            });
        }
        put(
            &format!("{side} Olecranon"),
            &|q, _| (q - elbow).norm() < 45.0,
            &|q| q.y,
        );
        put(
            &format!("{side} Humeral Lateral Epicn"),
            &slab(elbow, 50.0),
            &|q| s * q.x,
        );
        put(
            &format!("{side} Humeral Medial Epicn"),
            &slab(elbow, 50.0),
            &|q| -s * q.x,
        );
        put(&format!("{side} Radiale"), &near(elbow, 60.0), &|q| {
            s * q.x - q.z
        });
        put(
            &format!("{side} Radial Styloid"),
            &near(wrist, 45.0),
            &|q| -q.y,
        );
        put(&format!("{side} Ulnar Styloid"), &near(wrist, 45.0), &|q| {
            q.y
        });
        let hand = |i: usize| regions[i] == Region::Hands && p[i].x * s > 0.0;
        put(&format!("{side} Dactylion"), &|_, i| hand(i), &|q| {
            (q - wrist).norm()
        });
        put(&format!("{side} Knee Crease"), &near(knee, 80.0), &|q| q.y);
        put(
            &format!("{side} Femoral Lateral Epicn"),
            &slab(knee, 70.0),
            &|q| s * q.x,
        );
        put(
            &format!("{side} Femoral Medial Epicn"),
            &slab(knee, 70.0),
            &|q| -s * q.x,
        );
        put(
            &format!("{side} Lateral Malleolus"),
            &slab(ankle, 50.0),
            &|q| s * q.x,
        );
        put(
            &format!("{side} Medial Malleolus"),
            &slab(ankle, 50.0),
            &|q| -s * q.x,
        );
        put(
            &format!("{side} Sphyrion"),
            &near(ankle - Vec3::new(s * 10.0, 0.0, 35.0), 40.0),
            &|q| -s * q.x - q.y,
        );
        let foot = |i: usize| regions[i] == Region::Feet && p[i].x * s > 0.0;
        put(
            &format!("{side} Calcaneous, Post."),
            &|_, i| foot(i),
            &|q| q.y,
        );
        put(
            &format!("{side} Digit II"),
            &|q, i| foot(i) && (q.x - ankle.x).abs() < 35.0,
            &|q| -q.y,
        );
        put(
            &format!("{side} Metatarsal-Phal. I"),
            &|q, i| foot(i) && q.y < ankle.y - 110.0 && q.y > ankle.y - 150.0,
            &|q| -s * q.x,
        );
        put(
            &format!("{side} Metatarsal-Phal. V"),
            &|q, i| foot(i) && q.y < ankle.y - 80.0 && q.y > ankle.y - 120.0,
            &|q| s * q.x,
        );
    }
    // The back midline at the height of the two 10th Rib points.
    let ribs: Vec<f64> = out
        .iter()
        .filter(|l| l.0.ends_with(" 10th Rib"))
        .map(|l| p[l.1 as usize].z)
        .collect();
    let ribs_z = ribs.iter().sum::<f64>() / ribs.len().max(1) as f64;
    if let Some(b) = best(
        &|q, _| q.x.abs() < 12.0 && (q.z - ribs_z).abs() < 20.0,
        &|q| q.y - 3.0 * (q.z - ribs_z).abs(),
    ) {
        out.push(("10th Rib Midspine".to_string(), b as u32));
    }
    // Order as in CAESAR files.
    let order = |n: &str| {
        crate::landmarks::CAESAR_NAMES
            .iter()
            .position(|c| *c == n)
            .unwrap_or(usize::MAX)
    };
    out.sort_by_key(|(n, _)| order(n));
    out
}
