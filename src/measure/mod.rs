//! Body measurements after ISO 7250-1, read off a body in the template topology in its
//! standard posture (model frame: mm, z up, x the body's left, the body faces -y).
//!
//! Each girth is what a tape measure reads: the perimeter of the convex hull of one section
//! curve of the body (or, for the hips below the crotch, both legs' curves). Section curves
//! follow the mesh's connectivity ([`plane_section`]), so an arm or a hand touching the torso
//! is a curve of its own and is left out. Levels come from the model's landmarks (the same
//! template vertices on every body) and, for the waist and hips, from a search over the
//! levels between two landmarks. Definitions, one by one, in `docs/measurements.md`.

use crate::error::{Error, Result};
use crate::geometry::section::{
    convex_hull_2d, plane_section, polygon_perimeter, SectionLoop, SectionPlane,
};
use crate::geometry::Vec3;
use crate::model::{Region, SScape};

pub mod ansur;
pub mod check;
pub mod file;
pub use ansur::{find_omphalion, measure_ansur, AnsurMeasurements, BODY_DENSITY_KG_PER_L};

/// Which part of the body a template vertex moves with (from its dominant skinning joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Trunk,
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
}

impl Part {
    /// An arm (hands included).
    pub fn is_arm(self) -> bool {
        matches!(self, Part::LeftArm | Part::RightArm)
    }

    /// The part model vertex `i` moves with, by its dominant joint (the release skeleton's
    /// names: a shoulder, elbow or wrist is an arm, a hip, knee or ankle a leg; hands count
    /// as arms).
    pub fn of_vertex(model: &SScape, i: usize) -> Part {
        let name = model.skeleton.joints[model.weights.dominant(i)]
            .name
            .as_str();
        let arm = ["shoulder", "elbow", "wrist"]
            .iter()
            .any(|k| name.contains(k));
        let leg = ["hip", "knee", "ankle"].iter().any(|k| name.contains(k));
        let left = name.starts_with("left");
        match (arm || model.regions[i] == Region::Hands, leg, left) {
            (true, _, true) => Part::LeftArm,
            (true, _, false) => Part::RightArm,
            (false, true, true) => Part::LeftLeg,
            (false, true, false) => Part::RightLeg,
            _ => Part::Trunk,
        }
    }
}

/// The measurements of one body (mm), by the names `measurements.json` uses.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurements {
    pub stature_mm: f64,
    pub chest_girth_mm: f64,
    pub waist_girth_mm: f64,
    pub hip_girth_mm: f64,
    pub thigh_girth_left_mm: f64,
    pub thigh_girth_right_mm: f64,
    pub neck_girth_mm: f64,
    pub upper_arm_girth_left_mm: f64,
    pub upper_arm_girth_right_mm: f64,
    pub crotch_height_mm: f64,
    pub arm_length_left_mm: f64,
    pub arm_length_right_mm: f64,
    pub shoulder_breadth_mm: f64,
}

impl Measurements {
    /// From 13 values in the order of [`Measurements::entries`].
    pub fn from_values(d: &[f64]) -> Measurements {
        let g = |k: usize| d.get(k).copied().unwrap_or(f64::NAN);
        Measurements {
            stature_mm: g(0),
            chest_girth_mm: g(1),
            waist_girth_mm: g(2),
            hip_girth_mm: g(3),
            thigh_girth_left_mm: g(4),
            thigh_girth_right_mm: g(5),
            neck_girth_mm: g(6),
            upper_arm_girth_left_mm: g(7),
            upper_arm_girth_right_mm: g(8),
            crotch_height_mm: g(9),
            arm_length_left_mm: g(10),
            arm_length_right_mm: g(11),
            shoulder_breadth_mm: g(12),
        }
    }

    /// `(name, value mm)` in the order of the struct.
    pub fn entries(&self) -> [(&'static str, f64); 13] {
        [
            ("stature_mm", self.stature_mm),
            ("chest_girth_mm", self.chest_girth_mm),
            ("waist_girth_mm", self.waist_girth_mm),
            ("hip_girth_mm", self.hip_girth_mm),
            ("thigh_girth_left_mm", self.thigh_girth_left_mm),
            ("thigh_girth_right_mm", self.thigh_girth_right_mm),
            ("neck_girth_mm", self.neck_girth_mm),
            ("upper_arm_girth_left_mm", self.upper_arm_girth_left_mm),
            ("upper_arm_girth_right_mm", self.upper_arm_girth_right_mm),
            ("crotch_height_mm", self.crotch_height_mm),
            ("arm_length_left_mm", self.arm_length_left_mm),
            ("arm_length_right_mm", self.arm_length_right_mm),
            ("shoulder_breadth_mm", self.shoulder_breadth_mm),
        ]
    }
}

/// A horizontal torso section: its height above the floor, the tape-measure girth, and the
/// width (x, side to side) and depth (y, front to back) of the section's convex hull (mm).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TorsoSection {
    pub height_mm: f64,
    pub girth_mm: f64,
    pub width_mm: f64,
    pub depth_mm: f64,
}

/// The torso sections at the chest (bust points), natural waist and hips.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TorsoSections {
    pub chest: TorsoSection,
    pub waist: TorsoSection,
    pub hip: TorsoSection,
}

/// Everything [`measure`] reads off a body: the measurements, the torso sections, and the
/// measured curves (closed polylines, mm, model frame) for pictures and the viewer.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyMeasures {
    pub measurements: Measurements,
    pub sections: TorsoSections,
    /// The largest width over the hip girth's levels (mm): ANSUR's hip breadth
    /// ([`ansur::measure_ansur`]).
    #[serde(skip)]
    pub hip_breadth_mm: f64,
    /// `(measurement name, hull outline in 3D)`.
    #[serde(skip)]
    pub lines: Vec<(String, Vec<Vec3>)>,
}

/// The template's knowledge a measurement needs: faces, landmarks, each vertex's part.
pub struct Topology<'a> {
    pub faces: &'a [[u32; 3]],
    pub landmarks: &'a [(String, u32)],
    pub parts: Vec<Part>,
    /// Each vertex's region (head, hands, feet or the rest of the body); empty where the
    /// topology is not a model's (the truth metrics' per-region offsets are then left out).
    pub regions: Vec<Region>,
    /// The navel's vertex (ANSUR's waist level), found on the model's mean by
    /// [`find_omphalion`]; None: the waist at the navel is read at the iliac crest.
    pub omphalion: Option<u32>,
}

impl<'a> Topology<'a> {
    /// From a model: parts by each vertex's dominant joint (the release skeleton's names;
    /// hands count as arms).
    pub fn of(model: &'a SScape) -> Topology<'a> {
        let parts = (0..model.n_vertices())
            .map(|i| Part::of_vertex(model, i))
            .collect();
        let mut top = Topology {
            faces: &model.faces,
            landmarks: &model.landmarks,
            parts,
            regions: model.regions.clone(),
            omphalion: None,
        };
        let mean: Vec<Vec3> = model
            .mean
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        top.omphalion = find_omphalion(&top, &mean);
        top
    }

    fn landmark(&self, p: &[Vec3], name: &str) -> Result<Vec3> {
        self.landmarks
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| p[*v as usize])
            .ok_or_else(|| {
                Error::invalid(format!(
                    "the model has no landmark {name:?}, which the measurements need"
                ))
            })
    }

    /// The part most of a curve's edge end points belong to.
    fn part_of(&self, l: &SectionLoop) -> Part {
        let mut count = [0usize; 5];
        for &(a, b) in &l.edges {
            for v in [a, b] {
                count[self.parts[v as usize] as usize] += 1;
            }
        }
        let best = (0..5).max_by_key(|&k| count[k]).unwrap_or(0);
        [
            Part::Trunk,
            Part::LeftArm,
            Part::RightArm,
            Part::LeftLeg,
            Part::RightLeg,
        ][best]
    }
}

/// A section's convex hull: its polygon in the plane's coordinates (mm), its perimeter (mm)
/// and its outline in 3-D.
type Hull = (Vec<[f64; 2]>, f64, Vec<Vec3>);

/// The hull outline of `loops` in `plane`, its perimeter, and the hull in 3D.
fn hull_of(plane: &SectionPlane, loops: &[&SectionLoop]) -> Hull {
    let pts: Vec<[f64; 2]> = loops
        .iter()
        .flat_map(|l| l.points.iter().map(|p| plane.project(p)))
        .collect();
    let hull = convex_hull_2d(&pts);
    let (u, v) = plane.axes();
    let o = plane.normal * plane.offset;
    let outline = hull.iter().map(|q| o + u * q[0] + v * q[1]).collect();
    let per = polygon_perimeter(&hull);
    (hull, per, outline)
}

/// The torso section at height `z` (absolute): every curve but the arms', hulled together.
fn torso_at(top: &Topology, p: &[Vec3], z: f64, floor: f64) -> (TorsoSection, Vec<Vec3>) {
    let plane = SectionPlane::horizontal(z);
    let loops = plane_section(p, top.faces, &plane);
    let keep: Vec<&SectionLoop> = loops.iter().filter(|l| !top.part_of(l).is_arm()).collect();
    let (hull, girth, outline) = hull_of(&plane, &keep);
    let ext = |k: usize| {
        let lo = hull.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min);
        let hi = hull.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max);
        if hi >= lo {
            hi - lo
        } else {
            0.0
        }
    };
    (
        TorsoSection {
            height_mm: z - floor,
            girth_mm: girth,
            width_mm: ext(0),
            depth_mm: ext(1),
        },
        outline,
    )
}

/// The girth of the curve of `part` in `plane` nearest to `near` (0 when there is none).
fn limb_girth(
    top: &Topology,
    p: &[Vec3],
    plane: &SectionPlane,
    part: Part,
    near: &Vec3,
) -> (f64, Vec<Vec3>) {
    let loops = plane_section(p, top.faces, plane);
    let dist = |l: &SectionLoop| {
        l.points
            .iter()
            .map(|q| (q - near).norm())
            .fold(f64::INFINITY, f64::min)
    };
    let hulls: Vec<(&SectionLoop, Hull)> = loops
        .iter()
        .filter(|l| l.closed && top.part_of(l) == part)
        .map(|l| (l, hull_of(plane, &[l])))
        .collect();
    // The tape goes round the limb: the largest curve whose hull holds `near` (a point on
    // the limb's axis), else the curve nearest to it. By distance alone a sliver the plane
    // cuts off a fold or the chin's underside can come nearer than the neck's own curve.
    let inside = plane.project(near);
    let best = hulls
        .iter()
        .filter(|(_, h)| hull_contains(&h.0, inside))
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .or_else(|| hulls.iter().min_by(|a, b| dist(a.0).total_cmp(&dist(b.0))));
    match best {
        Some((_, (_, g, outline))) => (*g, outline.clone()),
        None => (0.0, Vec::new()),
    }
}

/// The neck's girth: the smallest trunk girth perpendicular to `base -> ears` over
/// [`NECK_LEVELS`] levels from [`NECK_FROM`] to [`NECK_TO`] of the way up (0 when no level
/// has a curve), and its curve.
fn neck_girth(top: &Topology, p: &[Vec3], base: &Vec3, ears: &Vec3) -> (f64, Vec<Vec3>) {
    (0..NECK_LEVELS)
        .map(|k| {
            let t = NECK_FROM + (NECK_TO - NECK_FROM) * k as f64 / (NECK_LEVELS - 1) as f64;
            let at = base + (ears - base) * t;
            let plane = SectionPlane::through(&at, &(ears - base));
            limb_girth(top, p, &plane, Part::Trunk, &at)
        })
        .filter(|(g, _)| *g > 0.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((0.0, Vec::new()))
}

/// Whether the convex polygon `hull` (either orientation) holds `q`.
fn hull_contains(hull: &[[f64; 2]], q: [f64; 2]) -> bool {
    if hull.len() < 3 {
        return false;
    }
    let side =
        |a: &[f64; 2], b: &[f64; 2]| (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
    let signs: Vec<f64> = (0..hull.len())
        .map(|i| side(&hull[i], &hull[(i + 1) % hull.len()]))
        .collect();
    signs.iter().all(|&x| x >= 0.0) || signs.iter().all(|&x| x <= 0.0)
}

/// Levels tried between two heights for the waist's smallest and the hips' largest girth.
const SEARCH_LEVELS: usize = 24;

/// [`SEARCH_LEVELS`] heights from `a` to `b`, both included.
fn levels(a: f64, b: f64) -> impl Iterator<Item = f64> {
    (0..SEARCH_LEVELS).map(move |k| a + (b - a) * k as f64 / (SEARCH_LEVELS - 1) as f64)
}

/// The neck's levels, as fractions of the way from its base to the ears: its girth falls
/// steeply over the shoulders' slope below a quarter of the way and rises at the chin
/// above six tenths; its smallest lies between (0.33-0.5 on 60 generated bodies).
const NECK_FROM: f64 = 0.25;
const NECK_TO: f64 = 0.6;
const NECK_LEVELS: usize = 15;

/// Measure a body in the template topology in its standard posture (see the module doc).
/// `p`: the body's N vertices (mm). Errors when the model lacks a landmark the definitions
/// use.
pub fn measure(top: &Topology, p: &[Vec3]) -> Result<BodyMeasures> {
    if p.len() != top.parts.len() {
        return Err(Error::invalid(format!(
            "a body of {} vertices measured with a template of {}",
            p.len(),
            top.parts.len()
        )));
    }
    let lm = |n: &str| top.landmark(p, n);
    let pair = |n: &str| -> Result<(Vec3, Vec3)> {
        Ok((lm(&format!("Lt. {n}"))?, lm(&format!("Rt. {n}"))?))
    };
    let floor = p.iter().map(|q| q.z).fold(f64::INFINITY, f64::min);
    let head = p.iter().map(|q| q.z).fold(f64::NEG_INFINITY, f64::max);
    let mut lines = Vec::new();
    // Chest: the bust points' level.
    let bust = pair("Thelion/Bustpoint")?;
    let (chest, chest_line) = torso_at(top, p, 0.5 * (bust.0.z + bust.1.z), floor);
    lines.push(("chest_girth_mm".to_string(), chest_line));
    // Waist: the smallest torso girth between the iliac crest and the lowest (10th) rib.
    let crest = pair("Iliocristale")?;
    let rib = pair("10th Rib")?;
    let (crest_z, rib_z) = (0.5 * (crest.0.z + crest.1.z), 0.5 * (rib.0.z + rib.1.z));
    let (waist, waist_line) = levels(crest_z.min(rib_z), crest_z.max(rib_z))
        .map(|z| torso_at(top, p, z, floor))
        .min_by(|a, b| a.0.girth_mm.total_cmp(&b.0.girth_mm))
        .expect("levels");
    lines.push(("waist_girth_mm".to_string(), waist_line));
    // Hips: the largest girth (the buttocks' greatest protrusion) between the crotch and the
    // iliac crest.
    let crotch = lm("Crotch")?;
    let hip_levels: Vec<(TorsoSection, Vec<Vec3>)> =
        levels(crotch.z + 10.0, crest_z.max(crotch.z + 20.0))
            .map(|z| torso_at(top, p, z, floor))
            .collect();
    let hip_breadth_mm = hip_levels.iter().map(|h| h.0.width_mm).fold(0.0, f64::max);
    let (hip, hip_line) = hip_levels
        .into_iter()
        .max_by(|a, b| a.0.girth_mm.total_cmp(&b.0.girth_mm))
        .expect("levels");
    lines.push(("hip_girth_mm".to_string(), hip_line));
    // Thighs: horizontal, just below the gluteal fold (30 mm below the crotch).
    let thigh_plane = SectionPlane::horizontal(crotch.z - 30.0);
    let troch = pair("Trochanterion")?;
    let (tl, tl_line) = limb_girth(top, p, &thigh_plane, Part::LeftLeg, &troch.0);
    let (tr, tr_line) = limb_girth(top, p, &thigh_plane, Part::RightLeg, &troch.1);
    lines.push(("thigh_girth_left_mm".to_string(), tl_line));
    lines.push(("thigh_girth_right_mm".to_string(), tr_line));
    // Neck: the smallest girth perpendicular to the neck's axis (base: between Cervicale and
    // Suprasternale; top: between the ears) from a quarter to six tenths of the way up,
    // above the shoulders' slope and below the chin: just below the larynx.
    let base = 0.5 * (lm("Cervicale")? + lm("Suprasternale")?);
    let tragion = pair("Tragion")?;
    let ears = 0.5 * (tragion.0 + tragion.1);
    let (neck, neck_line) = neck_girth(top, p, &base, &ears);
    lines.push(("neck_girth_mm".to_string(), neck_line));
    // Upper arms: perpendicular to acromion -> radiale, midway; arm lengths: acromion ->
    // radiale -> radial styloid, along the arm.
    let acr = pair("Acromion")?;
    let rad = pair("Radiale")?;
    let sty = pair("Radial Styloid")?;
    let mut arm = |a: Vec3, r: Vec3, part: Part, name: &str| {
        let mid = 0.5 * (a + r);
        let (g, line) = limb_girth(top, p, &SectionPlane::through(&mid, &(r - a)), part, &mid);
        lines.push((name.to_string(), line));
        g
    };
    let ual = arm(acr.0, rad.0, Part::LeftArm, "upper_arm_girth_left_mm");
    let uar = arm(acr.1, rad.1, Part::RightArm, "upper_arm_girth_right_mm");
    lines.push(("shoulder_breadth_mm".to_string(), vec![acr.0, acr.1]));
    let measurements = Measurements {
        stature_mm: head - floor,
        chest_girth_mm: chest.girth_mm,
        waist_girth_mm: waist.girth_mm,
        hip_girth_mm: hip.girth_mm,
        thigh_girth_left_mm: tl,
        thigh_girth_right_mm: tr,
        neck_girth_mm: neck,
        upper_arm_girth_left_mm: ual,
        upper_arm_girth_right_mm: uar,
        crotch_height_mm: crotch.z - floor,
        arm_length_left_mm: (rad.0 - acr.0).norm() + (sty.0 - rad.0).norm(),
        arm_length_right_mm: (rad.1 - acr.1).norm() + (sty.1 - rad.1).norm(),
        shoulder_breadth_mm: (acr.0 - acr.1).norm(),
    };
    Ok(BodyMeasures {
        measurements,
        sections: TorsoSections { chest, waist, hip },
        hip_breadth_mm,
        lines,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tube of radius `r` (n sides, z 0..100) and, inside it, a closed 4 mm box at
    /// x = 40: two closed curves at z = 50, the box's nearer to the axis than the tube's.
    fn tube_with_a_sliver(r: f64, n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        let mut f = Vec::new();
        for z in [0.0, 100.0] {
            for i in 0..n {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                p.push(Vec3::new(r * a.cos(), r * a.sin(), z));
            }
        }
        for i in 0..n as u32 {
            let j = (i + 1) % n as u32;
            let n = n as u32;
            f.push([i, j, j + n]);
            f.push([i, j + n, i + n]);
        }
        let b = p.len() as u32;
        for k in 0..8 {
            let (x, y, z) = ((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64);
            p.push(Vec3::new(38.0 + 4.0 * x, -2.0 + 4.0 * y, 48.0 + 4.0 * z));
        }
        // The box's 12 triangles, outward, as corner indices (bit 0: x, 1: y, 2: z).
        const BOX: [u32; 36] = [
            0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
            6, 1, 3, 5, 3, 7, 5,
        ];
        for q in BOX.chunks(3) {
            f.push([b + q[0], b + q[1], b + q[2]]);
        }
        (p, f)
    }

    /// A closed tube (n sides, rings at `zs`) of radius `r(z)`, capped at both ends.
    fn tube(r: impl Fn(f64) -> f64, n: usize, zs: &[f64]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        let mut f = Vec::new();
        for &z in zs {
            for i in 0..n {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                p.push(Vec3::new(r(z) * a.cos(), r(z) * a.sin(), z));
            }
        }
        let n = n as u32;
        for ring in 0..zs.len() as u32 - 1 {
            for i in 0..n {
                let (a, b) = (ring * n + i, ring * n + (i + 1) % n);
                f.push([a, b, b + n]);
                f.push([a, b + n, a + n]);
            }
        }
        for (ring, centre) in [(0, zs[0]), (zs.len() as u32 - 1, zs[zs.len() - 1])] {
            let c = p.len() as u32;
            p.push(Vec3::new(0.0, 0.0, centre));
            for i in 0..n {
                let (a, b) = (ring * n + i, ring * n + (i + 1) % n);
                f.push(if ring == 0 { [c, b, a] } else { [c, a, b] });
            }
        }
        (p, f)
    }

    #[test]
    fn the_neck_is_read_at_its_smallest_girth_between_the_shoulders_and_the_chin() {
        // Base at z = 0, ears at z = 200: the shoulders' slope below z = 50 (radius 149 at
        // the base), the chin above z = 120, and between them a waist of radius 50 at z = 80
        // (0.4 of the way up); a third of the way up (z = 66.7) the radius is 51.8.
        let r = |z: f64| {
            if z < 50.0 {
                59.0 + 0.036 * (50.0 - z) * (50.0 - z)
            } else if z <= 120.0 {
                50.0 + 0.01 * (z - 80.0) * (z - 80.0)
            } else {
                66.0 + (z - 120.0)
            }
        };
        let zs: Vec<f64> = (0..=100).map(|k| -10.0 + 2.2 * k as f64).collect();
        let (p, f) = tube(r, 96, &zs);
        let top = Topology {
            faces: &f,
            landmarks: &[],
            parts: vec![Part::Trunk; p.len()],
            regions: Vec::new(),
            omphalion: None,
        };
        let (base, ears) = (Vec3::zeros(), Vec3::new(0.0, 0.0, 200.0));
        let (g, line) = neck_girth(&top, &p, &base, &ears);
        let polygon = |r: f64| 2.0 * 96.0 * r * (std::f64::consts::PI / 96.0).sin();
        // The levels lie 5 mm apart (z = 50, 55, ..., 120): the smallest is z = 80 itself.
        assert!(
            (g - polygon(r(80.0))).abs() < 0.2,
            "{g} mm, expected {}",
            polygon(r(80.0))
        );
        assert!(line.iter().all(|q| (q.z - 80.0).abs() < 1e-6));
        // One level a third of the way up would read the tube there.
        let at = Vec3::new(0.0, 0.0, 200.0 / 3.0);
        let (third, _) = limb_girth(
            &top,
            &p,
            &SectionPlane::through(&at, &ears),
            Part::Trunk,
            &at,
        );
        assert!(third > g + 10.0, "{third} vs {g} mm");
    }

    #[test]
    fn a_limb_girth_goes_round_the_limb_not_a_nearer_sliver() {
        let (p, f) = tube_with_a_sliver(60.0, 64);
        let top = Topology {
            faces: &f,
            landmarks: &[],
            parts: vec![Part::Trunk; p.len()],
            regions: Vec::new(),
            omphalion: None,
        };
        let plane = SectionPlane::horizontal(50.0);
        let axis = Vec3::new(0.0, 0.0, 50.0);
        // Two closed curves; the box's (38 mm from the axis) is the nearer.
        let loops = plane_section(&p, &f, &plane);
        let near = |l: &SectionLoop| {
            l.points
                .iter()
                .map(|q| (q - axis).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let mut d: Vec<f64> = loops.iter().filter(|l| l.closed).map(near).collect();
        d.sort_by(f64::total_cmp);
        assert!(d.len() == 2 && d[0] < 40.0 && d[1] > 59.0, "{d:?}");
        let (g, _) = limb_girth(&top, &p, &plane, Part::Trunk, &axis);
        // The 64-gon's perimeter; the box's would be 16 mm.
        let expected = 2.0 * 64.0 * 60.0 * (std::f64::consts::PI / 64.0).sin();
        assert!((g - expected).abs() < 1e-6, "{g} mm, expected {expected}");
    }
}
