//! Measurements by ANSUR II's definitions (Gordon et al. 2014, NATICK/TR-15/007), named by
//! the survey's columns, so a body compares directly with an ANSUR-style table; and the
//! body's volume, mass and BMI. Same body, frame and units as [`super::measure`] (mm, z up,
//! standard posture). Definitions, one by one, in `docs/measurements.md`.

use super::{limb_girth, torso_at, BodyMeasures, Part, Topology};
use crate::error::Result;
use crate::geometry::section::{enclosed_volume, SectionPlane};
use crate::geometry::Vec3;

/// Mass per volume of a body's closed surface (kg/L). Tissue of adults is 1.03-1.07 kg/L
/// by underwater weighing (which leaves the lungs' residual air out); a surface scan encloses
/// the lungs at normal breathing too (functional residual capacity 2.5-3 L), so an 80 kg
/// body of tissue density 1.05 encloses 76 + 2.7 L: 1.02 kg/L of enclosed volume.
pub const BODY_DENSITY_KG_PER_L: f64 = 1.02;

/// A body's measurements by ANSUR II's definitions: lengths, breadths, depths, heights and
/// girths in mm (the survey's column names), volume in litres, mass in kg, BMI in kg/m².
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AnsurMeasurements {
    pub stature: f64,
    pub chestcircumference: f64,
    pub chestbreadth: f64,
    pub chestdepth: f64,
    pub chestheight: f64,
    pub waistcircumference: f64,
    pub waistbreadth: f64,
    pub waistdepth: f64,
    pub waistheightomphalion: f64,
    pub buttockcircumference: f64,
    pub buttockdepth: f64,
    pub buttockheight: f64,
    pub hipbreadth: f64,
    pub thighcircumference: f64,
    pub calfcircumference: f64,
    pub neckcircumference: f64,
    pub biacromialbreadth: f64,
    pub crotchheight: f64,
    pub acromialheight: f64,
    pub cervicaleheight: f64,
    pub suprasternaleheight: f64,
    pub tenthribheight: f64,
    pub iliocristaleheight: f64,
    pub trochanterionheight: f64,
    pub kneeheightmidpatella: f64,
    pub lateralmalleolusheight: f64,
    pub acromionradialelength: f64,
    pub radialestylionlength: f64,
    /// Enclosed volume (L).
    pub volume_l: f64,
    /// `volume_l` x [`BODY_DENSITY_KG_PER_L`] (kg).
    pub mass_kg: f64,
    /// `mass_kg / (stature / 1000)²` (kg/m²).
    pub bmi: f64,
}

impl AnsurMeasurements {
    /// `(ANSUR column, value)` for every measurement in mm (volume, mass and BMI left out).
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("stature", self.stature),
            ("chestcircumference", self.chestcircumference),
            ("chestbreadth", self.chestbreadth),
            ("chestdepth", self.chestdepth),
            ("chestheight", self.chestheight),
            ("waistcircumference", self.waistcircumference),
            ("waistbreadth", self.waistbreadth),
            ("waistdepth", self.waistdepth),
            ("waistheightomphalion", self.waistheightomphalion),
            ("buttockcircumference", self.buttockcircumference),
            ("buttockdepth", self.buttockdepth),
            ("buttockheight", self.buttockheight),
            ("hipbreadth", self.hipbreadth),
            ("thighcircumference", self.thighcircumference),
            ("calfcircumference", self.calfcircumference),
            ("neckcircumference", self.neckcircumference),
            ("biacromialbreadth", self.biacromialbreadth),
            ("crotchheight", self.crotchheight),
            ("acromialheight", self.acromialheight),
            ("cervicaleheight", self.cervicaleheight),
            ("suprasternaleheight", self.suprasternaleheight),
            ("tenthribheight", self.tenthribheight),
            ("iliocristaleheight", self.iliocristaleheight),
            ("trochanterionheight", self.trochanterionheight),
            ("kneeheightmidpatella", self.kneeheightmidpatella),
            ("lateralmalleolusheight", self.lateralmalleolusheight),
            ("acromionradialelength", self.acromionradialelength),
            ("radialestylionlength", self.radialestylionlength),
        ]
    }

    /// The value of ANSUR column `name` (also `mass_kg`), None when it is not measured.
    pub fn get(&self, name: &str) -> Option<f64> {
        match name {
            "mass_kg" => Some(self.mass_kg),
            "volume_l" => Some(self.volume_l),
            "bmi" => Some(self.bmi),
            _ => self
                .entries()
                .into_iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v),
        }
    }
}

/// Spans (mm) of the chords the navel's dent is measured against: a navel is a dent at
/// every scale, a fold of the belly at one.
const NAVEL_SPANS_MM: [f64; 3] = [12.0, 20.0, 30.0];

/// The navel (omphalion) of a body in the standard posture: the front-midline vertex between
/// the iliac crest (less 80 mm) and the 10th ribs that lies deepest behind the chords of the
/// front profile 12, 20 and 30 mm above and below it (the mean of its depths); None where
/// no vertex lies 0.5 mm behind them (a body without a navel). Chosen on a model's mean, it
/// is one vertex of every body. (On the means of the spaces learned from ANSUR people the
/// dent is shallow, 0.9-1.0 mm: one 20 mm chord and a 1 mm threshold found none.)
pub fn find_omphalion(top: &Topology, p: &[Vec3]) -> Option<u32> {
    navel_candidates(top, p)
        .into_iter()
        .filter(|c| c.1 > 0.5)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|c| c.0)
}

/// Each front-midline vertex of the navel's search range with the sum of its depths behind
/// the chords of [`NAVEL_SPANS_MM`] (mm; see [`find_omphalion`]).
pub fn navel_candidates(top: &Topology, p: &[Vec3]) -> Vec<(u32, f64)> {
    let lm = |n: &str| top.landmark(p, n).ok();
    let (Some(crest_l), Some(crest_r), Some(rib_l), Some(rib_r)) = (
        lm("Lt. Iliocristale"),
        lm("Rt. Iliocristale"),
        lm("Lt. 10th Rib"),
        lm("Rt. 10th Rib"),
    ) else {
        return Vec::new();
    };
    let mid_x = 0.25 * (crest_l.x + crest_r.x + rib_l.x + rib_r.x);
    let (lo, hi) = (
        0.5 * (crest_l.z + crest_r.z) - 80.0,
        0.5 * (rib_l.z + rib_r.z),
    );
    let centre_y = 0.5 * (crest_l.y + crest_r.y);
    let reach = NAVEL_SPANS_MM[2] + 10.0;
    let front: Vec<usize> = (0..p.len())
        .filter(|&i| top.parts[i] == Part::Trunk)
        .filter(|&i| (p[i].x - mid_x).abs() < 15.0 && p[i].y < centre_y)
        .filter(|&i| p[i].z > lo - reach && p[i].z < hi + reach)
        .collect();
    // The front profile's most forward point (least y) within 4 mm of height z.
    let profile = |z: f64| {
        front
            .iter()
            .filter(|&&j| (p[j].z - z).abs() < 4.0)
            .map(|&j| p[j].y)
            .fold(f64::INFINITY, f64::min)
    };
    front
        .iter()
        .filter(|&&i| p[i].z > lo && p[i].z < hi)
        .filter_map(|&i| {
            // A chord without a profile point near one of its ends is left out (the
            // midline's vertices lie 5-10 mm apart); two of the three are needed.
            let depths: Vec<f64> = NAVEL_SPANS_MM
                .iter()
                .map(|s| p[i].y - 0.5 * (profile(p[i].z + s) + profile(p[i].z - s)))
                .filter(|d| d.is_finite())
                .collect();
            (depths.len() >= 2)
                .then(|| (i as u32, depths.iter().sum::<f64>() / depths.len() as f64))
        })
        .collect()
}

/// Levels tried for the calf's largest girth.
const LIMB_LEVELS: usize = 24;

/// Measure a body by ANSUR II's definitions (see the module doc). `p`: the body's vertices
/// (mm) in the template topology, standard posture, and `base` what [`super::measure`] read
/// off it (the chest, buttock and neck are read as it reads them); the faces must close the
/// surface for the volume (a template-topology body is closed).
pub fn measure_ansur(top: &Topology, p: &[Vec3], base: &BodyMeasures) -> Result<AnsurMeasurements> {
    let m = &base.measurements;
    let s = &base.sections;
    let lm = |n: &str| top.landmark(p, n);
    let mean_z = |n: &str| -> Result<f64> {
        Ok(0.5 * (lm(&format!("Lt. {n}"))?.z + lm(&format!("Rt. {n}"))?.z))
    };
    let floor = p.iter().map(|q| q.z).fold(f64::INFINITY, f64::min);
    // Waist at the navel; a body without one is read at the iliac crest (ANSUR's navel lies
    // 5 mm below it in men, 16 mm in women).
    let navel_z = match top.omphalion {
        Some(v) => p[v as usize].z,
        None => mean_z("Iliocristale")?,
    };
    let (waist, _) = torso_at(top, p, navel_z, floor);
    let crotch = lm("Crotch")?;
    let crest_z = mean_z("Iliocristale")?;
    // The thigh at the gluteal furrow: the highest level at which each thigh is a curve of
    // its own, 10 mm below the crotch.
    let thigh_plane = SectionPlane::horizontal(crotch.z - 10.0);
    let thigh = |side: &str, part: Part| -> Result<f64> {
        let axis = lm(&format!("{side} Trochanterion"))?;
        Ok(limb_girth(
            top,
            p,
            &thigh_plane,
            part,
            &Vec3::new(axis.x, axis.y, crotch.z - 10.0),
        )
        .0)
    };
    let thigh_g = 0.5 * (thigh("Lt.", Part::LeftLeg)? + thigh("Rt.", Part::RightLeg)?);
    // The calf: the largest horizontal girth of the lower leg between the knee and the ankle
    // (the axis from the femoral epicondyles' midpoint to the malleoli's).
    let calf = |side: &str, part: Part| -> Result<f64> {
        let knee = 0.5
            * (lm(&format!("{side} Femoral Lateral Epicn"))?
                + lm(&format!("{side} Femoral Medial Epicn"))?);
        let ankle = 0.5
            * (lm(&format!("{side} Lateral Malleolus"))?
                + lm(&format!("{side} Medial Malleolus"))?);
        Ok((1..LIMB_LEVELS - 1)
            .map(|k| {
                let t = k as f64 / (LIMB_LEVELS - 1) as f64;
                let at = knee + (ankle - knee) * t;
                limb_girth(top, p, &SectionPlane::horizontal(at.z), part, &at).0
            })
            .fold(0.0, f64::max))
    };
    let calf_g = 0.5 * (calf("Lt.", Part::LeftLeg)? + calf("Rt.", Part::RightLeg)?);
    let pair_dist = |a: &str, b: &str| -> Result<f64> {
        let d = |s: &str| -> Result<f64> {
            Ok((lm(&format!("{s} {a}"))? - lm(&format!("{s} {b}"))?).norm())
        };
        Ok(0.5 * (d("Lt.")? + d("Rt.")?))
    };
    let volume_l = enclosed_volume(p, top.faces) / 1e6;
    let mass_kg = volume_l * BODY_DENSITY_KG_PER_L;
    Ok(AnsurMeasurements {
        stature: m.stature_mm,
        chestcircumference: s.chest.girth_mm,
        chestbreadth: s.chest.width_mm,
        chestdepth: s.chest.depth_mm,
        chestheight: s.chest.height_mm,
        waistcircumference: waist.girth_mm,
        waistbreadth: waist.width_mm,
        waistdepth: waist.depth_mm,
        waistheightomphalion: waist.height_mm,
        buttockcircumference: s.hip.girth_mm,
        buttockdepth: s.hip.depth_mm,
        buttockheight: s.hip.height_mm,
        // The greatest breadth over the buttock girth's levels (crotch to crest).
        hipbreadth: base.hip_breadth_mm,
        thighcircumference: thigh_g,
        calfcircumference: calf_g,
        neckcircumference: m.neck_girth_mm,
        biacromialbreadth: m.shoulder_breadth_mm,
        crotchheight: m.crotch_height_mm,
        acromialheight: mean_z("Acromion")? - floor,
        cervicaleheight: lm("Cervicale")?.z - floor,
        suprasternaleheight: lm("Suprasternale")?.z - floor,
        tenthribheight: mean_z("10th Rib")? - floor,
        iliocristaleheight: crest_z - floor,
        trochanterionheight: mean_z("Trochanterion")? - floor,
        kneeheightmidpatella: mean_z("Femoral Lateral Epicn")? - floor,
        lateralmalleolusheight: mean_z("Lateral Malleolus")? - floor,
        acromionradialelength: pair_dist("Acromion", "Radiale")?,
        radialestylionlength: pair_dist("Radiale", "Radial Styloid")?,
        volume_l,
        mass_kg,
        bmi: mass_kg / (m.stature_mm / 1000.0).powi(2),
    })
}
