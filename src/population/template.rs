//! The registration template: the MakeHuman body refined once (every triangle split in four
//! at its edges' midpoints) and simplified with meshoptimizer to about 6,500 vertices, each
//! region (head, hands, feet, body) keeping vertices in proportion to its share of the
//! surface. Every template vertex is a body vertex or the midpoint of a body edge, so the
//! barycentric map onto the full-resolution body is exact (weights (1, 0, 0) or
//! (0.5, 0.5, 0)) and every generated body has an exactly registered template-topology
//! version.

use crate::error::{Error, Result};
use crate::geometry::mesh::{check_closed_manifold, vertex_areas};
use crate::geometry::Vec3;
use crate::makehuman::assets::Assets;
use crate::makehuman::body::{generate, Body, Phenotype, ReducedRig};
use crate::model::skeleton::SkinWeights;
use crate::model::Region;

/// The template.
#[derive(Clone, Debug)]
pub struct Template {
    /// For each of the T template vertices, the two body vertices whose midpoint it is (the
    /// same vertex twice for a body vertex): the barycentric map.
    pub sources: Vec<[u32; 2]>,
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
    /// Simplify the default body to about `target_vertices` vertices, each region (head,
    /// hands, feet, body) given vertices in proportion to its share of the surface, and fix
    /// the landmarks.
    pub fn build(a: &Assets, rig: &ReducedRig, target_vertices: usize) -> Result<Template> {
        let body = generate(a, rig, &Phenotype::default(), &[])?;
        let fine = refine(&body.positions, &a.body_faces);
        let fine_lists: Vec<Vec<(u32, f64)>> = fine
            .sources
            .iter()
            .map(|&[u, v]| mean_weights(&rig.weights, u, v))
            .collect();
        let fine_weights = SkinWeights::from_lists(&fine_lists, 25)?;
        let fine_regions: Vec<Region> = (0..fine_lists.len())
            .map(|i| region_of_bone(fine_weights.dominant(i)))
            .collect();
        let simplified =
            simplify_by_area(&fine.positions, &fine.faces, &fine_regions, target_vertices)?;
        let mut kept: Vec<u32> = simplified.clone();
        kept.sort_unstable();
        kept.dedup();
        let mut remap = vec![u32::MAX; fine.positions.len()];
        for (t, &v) in kept.iter().enumerate() {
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
        let lists: Vec<Vec<(u32, f64)>> = kept
            .iter()
            .map(|&v| fine_lists[v as usize].clone())
            .collect();
        let sources = kept.iter().map(|&v| fine.sources[v as usize]).collect();
        let weights = SkinWeights::from_lists(&lists, 25)?;
        let regions = (0..kept.len())
            .map(|i| region_of_bone(weights.dominant(i)))
            .collect();
        let mut t = Template {
            sources,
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
        self.sources.len()
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    /// The template-topology version of a body (N_BODY positions -> T positions).
    pub fn restrict(&self, body: &[Vec3]) -> Vec<Vec3> {
        self.sources
            .iter()
            .map(|&[u, v]| (body[u as usize] + body[v as usize]) * 0.5)
            .collect()
    }

    /// A full-resolution body refined as the template was made from it (each triangle split
    /// in four at its edges' midpoints): the same surface, every template vertex among its
    /// vertices. Returns its positions, its triangles and each template vertex's index there.
    pub fn refined_body(
        &self,
        body: &[Vec3],
        faces: &[[u32; 3]],
    ) -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<u32>) {
        let r = refine(body, faces);
        let index: std::collections::HashMap<[u32; 2], u32> = r
            .sources
            .iter()
            .enumerate()
            .map(|(i, s)| (*s, i as u32))
            .collect();
        let of_template = self.sources.iter().map(|s| index[s]).collect();
        (r.positions, r.faces, of_template)
    }
}

/// A mesh refined once: each triangle split in four at its edges' midpoints.
struct Refined {
    positions: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
    /// Per vertex, the two original vertices whose midpoint it is (the same twice for an
    /// original vertex).
    sources: Vec<[u32; 2]>,
}

/// Split every triangle of a mesh in four at its edges' midpoints (shared edges once).
fn refine(p: &[Vec3], faces: &[[u32; 3]]) -> Refined {
    let mut positions = p.to_vec();
    let mut sources: Vec<[u32; 2]> = (0..p.len() as u32).map(|i| [i, i]).collect();
    let mut mid = std::collections::HashMap::new();
    let mut midpoint = |a: u32, b: u32| -> u32 {
        let key = (a.min(b), a.max(b));
        *mid.entry(key).or_insert_with(|| {
            positions.push((p[a as usize] + p[b as usize]) * 0.5);
            sources.push([key.0, key.1]);
            (positions.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(4 * faces.len());
    for &[a, b, c] in faces {
        let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Refined {
        positions,
        faces: out,
        sources,
    }
}

/// The skinning weights of the midpoint of body vertices `u` and `v` (their mean).
fn mean_weights(w: &SkinWeights, u: u32, v: u32) -> Vec<(u32, f64)> {
    let mut out: Vec<(u32, f64)> = Vec::new();
    for (j, x) in w.of(u as usize).chain(w.of(v as usize)) {
        match out.iter_mut().find(|e| e.0 == j as u32) {
            Some(e) => e.1 += 0.5 * x,
            None => out.push((j as u32, 0.5 * x)),
        }
    }
    out.sort_by_key(|e| e.0);
    out
}

/// The region of a vertex whose dominant bone is `bone` (of the 25 joints): the neck bone
/// carries the head, the wrists and fingers the hands, the ankles and toes the feet.
pub fn region_of_bone(bone: usize) -> Region {
    match bone {
        11 => Region::Head,
        16 | 21 => Region::Hands,
        4 | 8 => Region::Feet,
        _ => Region::Body,
    }
}

/// Each region's share of a mesh's surface ([`vertex_areas`] summed by the vertices'
/// regions, indexed by `Region as usize`).
pub fn area_shares(p: &[Vec3], faces: &[[u32; 3]], regions: &[Region]) -> [f64; 4] {
    let mut area = [0.0; 4];
    for (a, r) in vertex_areas(p, faces).into_iter().zip(regions) {
        area[*r as usize] += a;
    }
    let total: f64 = area.iter().sum();
    area.map(|x| x / total.max(f64::MIN_POSITIVE))
}

/// Simplify a closed mesh to about `target` vertices (a subset of its own) so that each
/// region keeps vertices in proportion to its share of the surface. meshoptimizer alone keeps
/// vertices where the surface curves (ears, fingers, toes), far beyond those regions' share
/// of the area (docs/template.md); here each of the head, hands and feet is simplified on its
/// own to its share first, everything else locked, then the body with those locked.
fn simplify_by_area(
    p: &[Vec3],
    faces: &[[u32; 3]],
    regions: &[Region],
    target: usize,
) -> Result<Vec<u32>> {
    let pos: Vec<f32> = p
        .iter()
        .flat_map(|q| [q.x as f32, q.y as f32, q.z as f32])
        .collect();
    let bytes: &[u8] = unsafe_cast(&pos);
    let adapter = meshopt::VertexDataAdapter::new(bytes, 12, 0)
        .map_err(|e| Error::invalid(format!("meshopt: {e:?}")))?;
    let shares = area_shares(p, faces, regions);
    let mut indices: Vec<u32> = faces.iter().flatten().copied().collect();
    let count_in = |idx: &[u32], r: Region| -> usize {
        let mut v: Vec<u32> = idx
            .iter()
            .copied()
            .filter(|&i| regions[i as usize] == r)
            .collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    };
    for r in [Region::Head, Region::Hands, Region::Feet] {
        let want = (shares[r as usize] * target as f64).round() as usize;
        let lock: Vec<bool> = regions.iter().map(|&q| q != r).collect();
        let others = count_unique(&indices) - count_in(&indices, r);
        indices = simplify_to(&indices, &adapter, &lock, others + want, |idx| {
            others + count_in(idx, r)
        });
    }
    let lock: Vec<bool> = regions.iter().map(|&q| q != Region::Body).collect();
    Ok(simplify_to(&indices, &adapter, &lock, target, count_unique))
}

/// meshoptimizer's simplification (Regularize, unlocked vertices only) of `indices` until
/// `count` of the result is within 0.5% of `want` (at most six tries).
fn simplify_to(
    indices: &[u32],
    adapter: &meshopt::VertexDataAdapter<'_>,
    lock: &[bool],
    want: usize,
    count: impl Fn(&[u32]) -> usize,
) -> Vec<u32> {
    // A closed genus-0 triangle mesh has F = 2V - 4.
    let mut target = 3 * (2 * want).saturating_sub(4);
    let mut out = indices.to_vec();
    for _ in 0..6 {
        out = meshopt::simplify_with_locks(
            indices,
            adapter,
            lock,
            target.min(indices.len()),
            0.05,
            meshopt::SimplifyOptions::Regularize,
            None,
        );
        let nv = count(&out);
        if nv.abs_diff(want) * 200 < want {
            break;
        }
        target = (target as f64 * want as f64 / nv.max(1) as f64) as usize / 3 * 3;
    }
    out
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
    let joint = |n: &str| body.joints[skel.find(n).expect("release joint")];
    let top = (0..p.len())
        .filter(|&i| regions[i] == Region::Head)
        .map(|i| p[i].z)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut r = Rules {
        p,
        regions,
        weights,
        normals: crate::geometry::mesh::vertex_normals(p, faces),
        top,
        stature: top - p.iter().map(|q| q.z).fold(f64::INFINITY, f64::min),
        out: Vec::new(),
    };
    r.head();
    let levels = r.trunk(&joint);
    for (side, s, arm) in [("Rt.", -1.0, "right"), ("Lt.", 1.0, "left")] {
        let sj = SideJoints {
            side,
            s,
            shoulder: joint(&format!("{arm}_shoulder_x")),
            hip: joint(&format!("{arm}_hip_x")),
            elbow: joint(&format!("{arm}_elbow")),
            wrist: joint(&format!("{arm}_wrist")),
            knee: joint(&format!("{arm}_knee")),
            ankle: joint(&format!("{arm}_ankle")),
        };
        r.trunk_side(&sj, &levels);
        r.arm(&sj);
        r.leg(&sj);
    }
    r.midspine();
    // Order as in CAESAR files.
    let order = |n: &str| {
        crate::landmarks::CAESAR_NAMES
            .iter()
            .position(|c| *c == n)
            .unwrap_or(usize::MAX)
    };
    let mut out = r.out;
    out.sort_by_key(|(n, _)| order(n));
    out
}

/// What the landmark rules look at, and the landmarks found so far.
struct Rules<'a> {
    p: &'a [Vec3],
    regions: &'a [Region],
    weights: &'a SkinWeights,
    normals: Vec<Vec3>,
    /// The top of the head and the stature (mm).
    top: f64,
    stature: f64,
    out: Vec<(String, u32)>,
}

/// The trunk's reference heights (mm).
struct Levels {
    /// The shoulder joints' mean height.
    sh_z: f64,
    /// Half way from the hip joints to the shoulder joints (the iliac crest's reference).
    mid_z: f64,
    /// The 10th ribs' lowest points: [`RIB_LEVEL`] of the way from the hip joints up to the
    /// shoulder joints.
    rib_z: f64,
}

/// Where the 10th ribs' lowest points sit between the hip joints (0) and the shoulder joints
/// (1): set so that the solved ANSUR II people's tenth rib height reads as the survey's.
const RIB_LEVEL: f64 = 0.43;

/// How far below the elbow joint, along the forearm, the radius's head is taken (mm).
const RADIALE_BELOW_ELBOW_MM: f64 = 15.0;

/// One side's joint centres and its name and sign ("Rt.", -1: the body's right, -x).
struct SideJoints {
    side: &'static str,
    s: f64,
    shoulder: Vec3,
    hip: Vec3,
    elbow: Vec3,
    wrist: Vec3,
    knee: Vec3,
    ankle: Vec3,
}

type Filter<'f> = &'f dyn Fn(&Vec3, usize) -> bool;
type Score<'f> = &'f dyn Fn(&Vec3) -> f64;

/// Within `r` mm of `c`.
fn near(c: Vec3, r: f64) -> impl Fn(&Vec3, usize) -> bool {
    move |q: &Vec3, _: usize| (q - c).norm() < r
}

/// A slab through a joint centre, across the body's depth (for medial/lateral points).
fn slab(c: Vec3, r: f64) -> impl Fn(&Vec3, usize) -> bool {
    move |q: &Vec3, _: usize| (q - c).norm() < r && (q.y - c.y).abs() < 12.0
}

impl Rules<'_> {
    /// The vertex passing `filter` with the highest `score`.
    fn best(&self, filter: Filter, score: Score) -> Option<usize> {
        (0..self.p.len())
            .filter(|&i| filter(&self.p[i], i))
            .max_by(|&a, &b| score(&self.p[a]).total_cmp(&score(&self.p[b])))
    }

    /// Place landmark `name` at [`Rules::best`], if any vertex passes.
    fn put(&mut self, name: &str, filter: Filter, score: Score) {
        if let Some(b) = self.best(filter, score) {
            self.out.push((name.to_string(), b as u32));
        }
    }

    fn is_head(&self, i: usize) -> bool {
        self.regions[i] == Region::Head
    }

    /// Vertices that move with an arm (dominant bone a shoulder, elbow or wrist): kept out of
    /// the trunk's lateral-most points, which an arm hanging beside the trunk would win.
    fn on_arm(&self, i: usize) -> bool {
        (12..=21).contains(&self.weights.dominant(i))
    }

    fn head(&mut self) {
        let top = self.top;
        let head = |i: usize| self.regions[i] == Region::Head;
        let mut found = Vec::new();
        let mut put = |name: String, filter: Filter, score: Score| {
            if let Some(b) = self.best(filter, score) {
                found.push((name, b as u32));
            }
        };
        put(
            "Sellion".into(),
            &|q, i| head(i) && q.x.abs() < 8.0 && (q.z - (top - 115.0)).abs() < 12.0,
            &|q| -q.y,
        );
        for (side, s) in [("Rt.", -1.0), ("Lt.", 1.0)] {
            put(
                format!("{side} Infraorbitale"),
                &|q, i| {
                    head(i) && (q.x - s * 32.0).abs() < 8.0 && (q.z - (top - 140.0)).abs() < 8.0
                },
                &|q| -q.y,
            );
            put(
                format!("{side} Tragion"),
                &|q, i| head(i) && (q.z - (top - 125.0)).abs() < 10.0,
                &|q| s * q.x,
            );
        }
        put(
            "Supramenton".into(),
            &|q, i| head(i) && q.x.abs() < 8.0 && (q.z - (top - 200.0)).abs() < 10.0,
            &|q| -q.y,
        );
        put(
            "Nuchale".into(),
            &|q, i| head(i) && q.x.abs() < 8.0 && (q.z - (top - 150.0)).abs() < 10.0,
            &|q| q.y,
        );
        self.out.extend(found);
    }

    /// The neck and the trunk's midline; returns the trunk's reference heights.
    fn trunk(&mut self, joint: &dyn Fn(&str) -> Vec3) -> Levels {
        let (sh_l, sh_r) = (joint("left_shoulder_x"), joint("right_shoulder_x"));
        let sh_z = 0.5 * (sh_l.z + sh_r.z);
        let waist = joint("torso_x");
        let (hip_l, hip_r) = (joint("left_hip_x"), joint("right_hip_x"));
        let neck_z = joint("neck").z;
        self.put(
            "Cervicale",
            &|q, _| q.x.abs() < 8.0 && (q.z - neck_z).abs() < 15.0,
            &|q| q.y,
        );
        // The sternal notch lies at the acromions' height (ANSUR II: suprasternale height
        // 0.818 of stature, acromial height 0.820).
        let acromion_z = [(sh_l, 1.0), (sh_r, -1.0)]
            .iter()
            .filter_map(|&(sh, s)| self.best(&near(sh, 90.0), &|q| q.z + 0.6 * s * q.x))
            .map(|i| self.p[i].z)
            .sum::<f64>()
            / 2.0;
        let supra = |q: &Vec3, _: usize| q.x.abs() < 8.0 && (q.z - acromion_z).abs() < 10.0;
        self.put("Suprasternale", &supra, &|q| -q.y);
        // The sternum's body ends about 0.105 statures below the notch (adults 150-220 mm).
        let supra_z = self.best(&supra, &|q| -q.y).map_or(sh_z, |i| self.p[i].z);
        let sub_z = supra_z - 0.105 * self.stature;
        self.put(
            "Substernale",
            &|q, _| q.x.abs() < 8.0 && (q.z - sub_z).abs() < 10.0,
            &|q| -q.y,
        );
        self.put(
            "Waist, Preferred, Post.",
            &|q, _| q.x.abs() < 8.0 && (q.z - waist.z).abs() < 10.0,
            &|q| q.y,
        );
        self.put("Crotch", &|q, _| q.x.abs() < 10.0 && q.z < hip_l.z, &|q| {
            -q.z
        });
        let hip_z = 0.5 * (hip_l.z + hip_r.z);
        Levels {
            sh_z,
            mid_z: 0.5 * (sh_z + hip_z),
            // Set against ANSUR II's tenth rib height on the solved people (docs/template.md).
            rib_z: hip_z + RIB_LEVEL * (sh_z - hip_z),
        }
    }

    /// One side of the trunk: clavicle to trochanter, the armpit folds.
    fn trunk_side(&mut self, j: &SideJoints, l: &Levels) {
        let (side, s, sh, hip) = (j.side, j.s, j.shoulder, j.hip);
        let (sh_z, rib_z) = (l.sh_z, l.rib_z);
        let not_head = |i: usize| !self.is_head(i);
        let c = self.best(
            &|q, i| not_head(i) && (q - Vec3::new(s * 70.0, sh.y, sh_z + 15.0)).norm() < 40.0,
            &|q| -q.y,
        );
        self.push_found(&format!("{side} Clavicale"), c);
        self.put(&format!("{side} Acromion"), &near(sh, 90.0), &|q| {
            q.z + 0.6 * s * q.x
        });
        // The most forward point of the breast: on the chest beside the sternum, the most
        // anterior, near-ties (a flat chest) going to the typical 95 mm from the midline.
        let b = self.best(
            &|q, i| {
                !self.on_arm(i)
                    && s * q.x > 60.0
                    && s * q.x < 130.0
                    && q.z < sh_z - 100.0
                    && q.z > sh_z - 210.0
            },
            &|q| -q.y - 0.1 * (s * q.x - 95.0).abs(),
        );
        self.push_found(&format!("{side} Thelion/Bustpoint"), b);
        let r = self.best(
            &|q, i| !self.on_arm(i) && (q.z - rib_z).abs() < 10.0 && s * q.x > 0.0,
            &|q| s * q.x,
        );
        self.push_found(&format!("{side} 10th Rib"), r);
        // The front tip of the hip bone (Bell et al.'s relation to the hip joint centre: 30%
        // of the ASIS breadth above it) at 0.72 of the trunk's half-width there, the most
        // forward point of that column.
        let half_width = |z: f64| {
            self.best(
                &|q, i| !self.on_arm(i) && (q.z - z).abs() < 10.0 && s * q.x > 0.0,
                &|q| s * q.x,
            )
            .map_or(s * hip.x * 1.8, |i| s * self.p[i].x)
        };
        let asis_x = 0.72 * half_width(hip.z + 75.0);
        let asis_z = hip.z + 0.3 * 2.0 * asis_x;
        let a = self.best(
            &|q, i| {
                !self.on_arm(i) && (q.z - asis_z).abs() < 15.0 && (s * q.x - asis_x).abs() < 10.0
            },
            &|q| -q.y,
        );
        self.push_found(&format!("{side} ASIS"), a);
        // The iliac crest's top, on the side: 45% of the way from the ASIS up to the trunk's
        // mid level.
        let ilio_z = asis_z + 0.45 * (l.mid_z - asis_z);
        self.put(
            &format!("{side} PSIS"),
            &near(Vec3::new(hip.x * 0.6, hip.y, hip.z + 80.0), 130.0),
            &|q| q.y,
        );
        let ic = self.best(
            &|q, i| !self.on_arm(i) && (q.z - ilio_z).abs() < 10.0 && s * q.x > 0.0,
            &|q| s * q.x,
        );
        self.push_found(&format!("{side} Iliocristale"), ic);
        self.put(
            &format!("{side} Trochanterion"),
            &|q, _| (q.z - hip.z).abs() < 15.0 && s * q.x > 0.0 && s * q.x < s * sh.x * 1.2,
            &|q| s * q.x,
        );
        // The armpit's apex: the highest downward-facing point under the shoulder joint.
        // The folds' lowest points lie 45 mm in front of and behind it (adults: 70-130 mm
        // apart), where the arm meets the chest and the back.
        let p = self.p;
        let apex = (0..p.len())
            .filter(|&i| {
                let q = p[i];
                self.normals[i].z < -0.5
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
            self.put(&format!("{side} {name}"), &|_, _| true, &|q| {
                -(q - c).norm()
            });
        }
    }

    fn push_found(&mut self, name: &str, found: Option<usize>) {
        if let Some(b) = found {
            self.out.push((name.to_string(), b as u32));
        }
    }

    /// One arm: elbow, wrist and hand.
    fn arm(&mut self, j: &SideJoints) {
        let (side, s, elbow, wrist) = (j.side, j.s, j.elbow, j.wrist);
        self.put(
            &format!("{side} Olecranon"),
            &|q, _| (q - elbow).norm() < 45.0,
            &|q| q.y,
        );
        self.put(
            &format!("{side} Humeral Lateral Epicn"),
            &slab(elbow, 50.0),
            &|q| s * q.x,
        );
        self.put(
            &format!("{side} Humeral Medial Epicn"),
            &slab(elbow, 50.0),
            &|q| -s * q.x,
        );
        // Radiale and the styloids at the joints' level across the forearm: the radius's
        // head just below the elbow joint, the styloids' tips at the wrist joint (in a sphere
        // round the joint the extreme point slides along the forearm: docs/template.md).
        let axis = (wrist - elbow).normalize();
        let across = |c: Vec3, r: f64| {
            move |q: &Vec3, _: usize| (q - c).norm() < r && (q - c).dot(&axis).abs() < 10.0
        };
        self.put(
            &format!("{side} Radiale"),
            &across(elbow + axis * RADIALE_BELOW_ELBOW_MM, 60.0),
            &|q| s * q.x,
        );
        self.put(
            &format!("{side} Radial Styloid"),
            &across(wrist, 45.0),
            &|q| -q.y,
        );
        self.put(
            &format!("{side} Ulnar Styloid"),
            &across(wrist, 45.0),
            &|q| q.y,
        );
        let (p, regions) = (self.p, self.regions);
        let hand = |i: usize| regions[i] == Region::Hands && p[i].x * s > 0.0;
        self.put(&format!("{side} Dactylion"), &|_, i| hand(i), &|q| {
            (q - wrist).norm()
        });
    }

    /// One leg: knee, ankle and foot.
    fn leg(&mut self, j: &SideJoints) {
        let (side, s, knee, ankle) = (j.side, j.s, j.knee, j.ankle);
        self.put(&format!("{side} Knee Crease"), &near(knee, 80.0), &|q| q.y);
        // The femur's knobs at the knee joint's height (in a sphere round the joint the
        // lateral-most point slides down to the calf's top: docs/template.md).
        let knee_level = |q: &Vec3, i: usize| slab(knee, 70.0)(q, i) && (q.z - knee.z).abs() < 15.0;
        self.put(
            &format!("{side} Femoral Lateral Epicn"),
            &knee_level,
            &|q| s * q.x,
        );
        self.put(&format!("{side} Femoral Medial Epicn"), &knee_level, &|q| {
            -s * q.x
        });
        self.put(
            &format!("{side} Lateral Malleolus"),
            &slab(ankle, 50.0),
            &|q| s * q.x,
        );
        self.put(
            &format!("{side} Medial Malleolus"),
            &slab(ankle, 50.0),
            &|q| -s * q.x,
        );
        self.put(
            &format!("{side} Sphyrion"),
            &near(ankle - Vec3::new(s * 10.0, 0.0, 35.0), 40.0),
            &|q| -s * q.x - q.y,
        );
        let (p, regions) = (self.p, self.regions);
        let foot = |i: usize| regions[i] == Region::Feet && p[i].x * s > 0.0;
        self.put(
            &format!("{side} Calcaneous, Post."),
            &|_, i| foot(i),
            &|q| q.y,
        );
        self.put(
            &format!("{side} Digit II"),
            &|q, i| foot(i) && (q.x - ankle.x).abs() < 35.0,
            &|q| -q.y,
        );
        self.put(
            &format!("{side} Metatarsal-Phal. I"),
            &|q, i| foot(i) && q.y < ankle.y - 110.0 && q.y > ankle.y - 150.0,
            &|q| -s * q.x,
        );
        self.put(
            &format!("{side} Metatarsal-Phal. V"),
            &|q, i| foot(i) && q.y < ankle.y - 80.0 && q.y > ankle.y - 120.0,
            &|q| s * q.x,
        );
    }

    /// The back midline at the height of the two 10th Rib points.
    fn midspine(&mut self) {
        let ribs: Vec<f64> = self
            .out
            .iter()
            .filter(|l| l.0.ends_with(" 10th Rib"))
            .map(|l| self.p[l.1 as usize].z)
            .collect();
        let ribs_z = ribs.iter().sum::<f64>() / ribs.len().max(1) as f64;
        self.put(
            "10th Rib Midspine",
            &|q, _| q.x.abs() < 12.0 && (q.z - ribs_z).abs() < 20.0,
            &|q| q.y - 3.0 * (q.z - ribs_z).abs(),
        );
    }
}
