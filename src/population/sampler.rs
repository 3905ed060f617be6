//! Seeded population samplers.
//!
//! Stature by sex follows adult anthropometry (ANSUR II, 2012: men 1756 ± 69 mm, women
//! 1628 ± 64 mm); the height parameter of each body is solved so that its stature hits the
//! sampled value. Ages are uniform in years and mapped with [`age_parameter`]. Weight,
//! muscle and proportions are normal around MakeHuman's averages (s.d. below), race weights
//! are random mixtures, every local modifier of the body groups gets a normal amplitude (the
//! left and right ones of a sided modifier nearly alike: [`SIDE_ASYMMETRY`]), and
//! joint angles vary a little about the A-pose, as real scan subjects stand. The ANSUR
//! populations are the survey's people with their solved parameters instead
//! ([`crate::population::calibrate`]).

use crate::error::Result;
use crate::makehuman::assets::Assets;
use crate::makehuman::body::{age_parameter, generate, Body, Phenotype, ReducedRig};
use crate::model::Pose;
use crate::population::ansur::Sex;
use crate::population::calibrate::{builtin_solved, SolvedRow};
use crate::rng::Rng;

/// The named populations: generated (broad, narrow) or real adults' (ANSUR).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Population {
    /// A CAESAR-like adult population, 18-65 years, both sexes, broad builds.
    Broad,
    /// About 111 young adults (20-30 years) of average build: the stand-in for the small
    /// MPI set the paper's baseline space was learned from.
    Narrow,
    /// Real adults: ANSUR II people (every third of the survey) with the MakeHuman
    /// parameters solved so that each body measures as its person did
    /// ([`crate::population::calibrate`]), four of every five of them (the fifth is
    /// [`Population::AnsurHeldOut`]); men and women alternate.
    Ansur,
    /// The paper's narrow space from real adults: the [`Population::Ansur`] people aged 20-30
    /// whose BMI lies in the middle half of their sex's in that age band.
    #[serde(rename = "ansur-narrow")]
    AnsurNarrow,
    /// The ANSUR people no space is learned from (every fifth solved one): for validation.
    #[serde(rename = "ansur-heldout")]
    AnsurHeldOut,
}

impl std::str::FromStr for Population {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "broad" => Ok(Population::Broad),
            "narrow" => Ok(Population::Narrow),
            "ansur" => Ok(Population::Ansur),
            "ansur-narrow" => Ok(Population::AnsurNarrow),
            "ansur-heldout" => Ok(Population::AnsurHeldOut),
            _ => Err(format!(
                "unknown population {s:?} (broad, narrow, ansur, ansur-narrow or ansur-heldout)"
            )),
        }
    }
}

/// The spread of one population.
#[derive(Clone, Debug)]
pub struct Spread {
    pub years: (f64, f64),
    pub build_sd: f64,
    pub proportions_sd: f64,
    pub race_spread: f64,
    pub local_sd: f64,
    pub angle_sd: f64,
}

impl Population {
    /// Whether its people are ANSUR II's (solved, not drawn).
    pub fn is_ansur(self) -> bool {
        matches!(
            self,
            Population::Ansur | Population::AnsurNarrow | Population::AnsurHeldOut
        )
    }

    /// Its parameters (of an ANSUR population only the postures' spread is used).
    pub fn spread(self) -> Spread {
        match self {
            Population::Broad | Population::Ansur | Population::AnsurHeldOut => Spread {
                years: (18.0, 65.0),
                build_sd: 0.18,
                proportions_sd: 0.25,
                race_spread: 1.0,
                local_sd: 0.3,
                angle_sd: 1.0,
            },
            Population::Narrow | Population::AnsurNarrow => Spread {
                years: (20.0, 30.0),
                build_sd: 0.05,
                proportions_sd: 0.05,
                race_spread: 0.2,
                local_sd: 0.1,
                angle_sd: 0.5,
            },
        }
    }
}

/// One sampled subject: everything needed to regenerate its body.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Subject {
    pub id: String,
    pub sex: String,
    pub age_years: f64,
    pub target_stature_mm: f64,
    pub phenotype: Phenotype,
    /// `(index into the assets' local modifiers, value)`.
    pub locals: Vec<(usize, f64)>,
    /// Joint angles (radians) about the A-pose, by joint index (25 joints; root 0).
    pub angles: Vec<f64>,
}

impl Subject {
    /// The rest-posture body of this subject.
    pub fn body(&self, a: &Assets, rig: &ReducedRig) -> Result<Body> {
        generate(a, rig, &self.phenotype, &self.locals)
    }

    /// The subject's pose (rotation and translation zero).
    pub fn pose(&self) -> Pose {
        let mut p = Pose::zero(25);
        p.angles.copy_from_slice(&self.angles[1..]);
        p
    }
}

fn clamp01(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

/// Angle s.d. (radians) per joint index for the broad population's postures.
const ANGLE_SD: [f64; 25] = [
    0.0, 0.04, 0.03, 0.04, 0.03, 0.04, 0.03, 0.04, 0.03, 0.03, 0.03, 0.05, 0.08, 0.05, 0.08, 0.10,
    0.0, 0.08, 0.05, 0.08, 0.10, 0.0, 0.04, 0.04, 0.03,
];

/// Sample `n` subjects of `pop` with `seed`. Deterministic for a given seed and wheel.
pub fn sample(
    pop: Population,
    n: usize,
    seed: u64,
    a: &Assets,
    rig: &ReducedRig,
) -> Result<Vec<Subject>> {
    sample_with(pop, &pop.spread(), n, seed, a, rig)
}

/// How far a sided local modifier's left and right amplitudes part, as a fraction of its
/// s.d.: the two sides share one draw and differ by this much of a second. Drawn
/// independently, a broad body's legs differ in length by 35 mm (s.d.; up to 100 mm) and
/// the generated people stand on one leg; people's legs differ by about 5 mm on average
/// (Knutson 2005: anatomical leg-length inequality 5.2 ± 4.1 mm).
/// At 0.13 the broad population's soles differ in height by 5-6 mm on average in the rest
/// posture (`tests/population.rs`, `the_left_and_right_legs_differ_as_people_s_do`).
pub const SIDE_ASYMMETRY: f64 = 0.13;

/// For each local modifier, the index of its other side's modifier ("l-x" and "r-x"), and
/// whether it is the left one; None for an unsided modifier.
fn side_partners(a: &Assets) -> Vec<Option<(usize, bool)>> {
    let index: std::collections::HashMap<&str, usize> = a
        .locals
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    a.locals
        .iter()
        .map(|l| {
            let (other, left) = if let Some(rest) = l.name.strip_prefix("l-") {
                (format!("r-{rest}"), true)
            } else if let Some(rest) = l.name.strip_prefix("r-") {
                (format!("l-{rest}"), false)
            } else {
                return None;
            };
            index.get(other.as_str()).map(|&j| (j, left))
        })
        .collect()
}

/// Modifier `i`'s amplitude in s.d. units from the subject's unit normal `draws`: a sided
/// modifier shares its left partner's draw and parts from the other side by
/// [`SIDE_ASYMMETRY`] of the right one's (unit variance either way).
fn sided_draw(draws: &[f64], sides: &[Option<(usize, bool)>], i: usize) -> f64 {
    match sides[i] {
        None => draws[i],
        Some((j, left)) => {
            let (l, r) = if left { (i, j) } else { (j, i) };
            let k = SIDE_ASYMMETRY;
            let part = if left { k } else { -k };
            (1.0 - k * k).sqrt() * draws[l] + part * draws[r]
        }
    }
}

/// As [`sample`], with another spread (e.g. no local modifiers and no posture variation).
pub fn sample_with(
    pop: Population,
    sp: &Spread,
    n: usize,
    seed: u64,
    a: &Assets,
    rig: &ReducedRig,
) -> Result<Vec<Subject>> {
    if pop.is_ansur() {
        return sample_ansur(pop, sp, n, seed, a, rig);
    }
    let mut rng = Rng::new(seed ^ if pop == Population::Broad { 0xb0 } else { 0x1a });
    let sides = side_partners(a);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let male = k % 2 == 0;
        let years = rng.range(sp.years.0, sp.years.1);
        let stature = if male {
            1756.0 + 69.0 * rng.normal()
        } else {
            1628.0 + 64.0 * rng.normal()
        };
        let race = match pop {
            Population::Broad => {
                [rng.normal(), rng.normal(), rng.normal()].map(|x| (sp.race_spread * x).exp())
            }
            // The ANSUR populations returned above.
            _ => [0.1, 0.1, 0.8].map(|x: f64| x * (sp.race_spread * rng.normal()).exp()),
        };
        let ph = Phenotype {
            gender: if male { 0.0 } else { 1.0 },
            age: age_parameter(years),
            muscle: clamp01(0.5 + sp.build_sd * rng.normal()),
            weight: clamp01(0.5 + sp.build_sd * rng.normal()),
            height: 0.5,
            proportions: clamp01(0.5 + sp.proportions_sd * rng.normal()),
            race,
        };
        let draws: Vec<f64> = (0..a.locals.len()).map(|_| rng.normal()).collect();
        let locals: Vec<(usize, f64)> = (0..a.locals.len())
            .map(|i| {
                (
                    i,
                    (sp.local_sd * sided_draw(&draws, &sides, i)).clamp(-1.0, 1.0),
                )
            })
            .collect();
        let mut angles = vec![0.0; 25];
        for (j, x) in angles.iter_mut().enumerate() {
            *x = sp.angle_sd * ANGLE_SD[j] * rng.normal();
        }
        out.push(Subject {
            id: format!(
                "{}{:04}",
                if pop == Population::Broad { "b" } else { "n" },
                k
            ),
            sex: if male { "male" } else { "female" }.into(),
            age_years: years,
            target_stature_mm: stature,
            phenotype: ph,
            locals,
            angles,
        });
    }
    use rayon::prelude::*;
    out.par_iter_mut().try_for_each(|s| -> Result<()> {
        s.phenotype.height = solve_height(a, rig, &s.phenotype, &s.locals, s.target_stature_mm)?;
        Ok(())
    })?;
    Ok(out)
}

/// Every fifth row of the solved table (index % 5 == 4) is held out of the ANSUR spaces.
pub const HELD_OUT_EVERY: usize = 5;

/// The solved ANSUR rows of an ANSUR population, in table order.
pub fn ansur_rows(pop: Population) -> Vec<SolvedRow> {
    let rows = builtin_solved();
    let held = |k: usize| k % HELD_OUT_EVERY == HELD_OUT_EVERY - 1;
    let train: Vec<SolvedRow> = rows
        .iter()
        .enumerate()
        .filter(|(k, _)| held(*k) == (pop == Population::AnsurHeldOut))
        .map(|(_, r)| r.clone())
        .collect();
    if pop != Population::AnsurNarrow {
        return train;
    }
    let bmi = |r: &SolvedRow| r.mass_kg / (r.stature_mm / 1000.0).powi(2);
    let young: Vec<&SolvedRow> = train
        .iter()
        .filter(|r| (20.0..=30.0).contains(&r.age_years))
        .collect();
    let quartiles = |sex: Sex| {
        let mut b: Vec<f64> = young
            .iter()
            .filter(|r| r.sex == sex)
            .map(|r| bmi(r))
            .collect();
        b.sort_by(f64::total_cmp);
        let at = |q: f64| b.get((q * (b.len().max(1) - 1) as f64) as usize).copied();
        (at(0.25).unwrap_or(0.0), at(0.75).unwrap_or(0.0))
    };
    let (m, f) = (quartiles(Sex::Male), quartiles(Sex::Female));
    young
        .into_iter()
        .filter(|r| {
            let (lo, hi) = if r.sex == Sex::Male { m } else { f };
            (lo..=hi).contains(&bmi(r))
        })
        .cloned()
        .collect()
}

/// How much the modifiers an ANSUR person's solve left alone vary, as a fraction of the
/// broad population's spread (0: not at all). Without them a space learned from the ANSUR
/// people spans only their 29 solved modifiers (on the broad validation set its floor is
/// 3.5 mm, 0.8 with them); at the full spread the measurements the survey took spread too
/// (forearm length s.d. x1.7, neck girth x1.4-1.6 against the survey; at half x1.25, x1.2).
pub const ANSUR_VARIETY: f64 = 0.5;

/// `n` subjects of an ANSUR population: men and women alternate, each drawn without
/// replacement from its sex's people (seeded shuffle); postures as the broad population's.
fn sample_ansur(
    pop: Population,
    sp: &Spread,
    n: usize,
    seed: u64,
    a: &Assets,
    rig: &ReducedRig,
) -> Result<Vec<Subject>> {
    let rows = ansur_rows(pop);
    let mut rng = Rng::new(seed ^ 0xa5);
    let mut by_sex = |sex: Sex| {
        let mut v: Vec<&SolvedRow> = rows.iter().filter(|r| r.sex == sex).collect();
        for i in (1..v.len()).rev() {
            let j = rng.below(i + 1);
            v.swap(i, j);
        }
        v
    };
    let (men, women) = (by_sex(Sex::Male), by_sex(Sex::Female));
    let sides = side_partners(a);
    if n.div_ceil(2) > men.len() || n / 2 > women.len() {
        return Err(crate::error::Error::invalid(format!(
            "--n {n}: the {pop:?} population has {} men and {} women, and men and women \
             alternate: at most {} people",
            men.len(),
            women.len(),
            2 * men.len().min(women.len()) + usize::from(men.len() > women.len())
        )));
    }
    let mut out = (0..n)
        .map(|k| {
            let r = if k % 2 == 0 { men[k / 2] } else { women[k / 2] };
            let (phenotype, mut locals) = r.parameters(a)?;
            // The modifiers the solve left alone vary as the broad population's do, at
            // ANSUR_VARIETY of its spread: shape the survey does not measure.
            let draws: Vec<f64> = (0..a.locals.len()).map(|_| rng.normal()).collect();
            let solved: Vec<usize> = locals.iter().map(|l| l.0).collect();
            if ANSUR_VARIETY > 0.0 {
                for i in (0..a.locals.len()).filter(|i| !solved.contains(i)) {
                    let x = ANSUR_VARIETY * sp.local_sd * sided_draw(&draws, &sides, i);
                    locals.push((i, x.clamp(-1.0, 1.0)));
                }
            }
            let angles = (0..25)
                .map(|j| sp.angle_sd * ANGLE_SD[j] * rng.normal())
                .collect();
            Ok(Subject {
                id: format!("a{}", r.id),
                sex: r.sex.name().to_string(),
                age_years: r.age_years,
                target_stature_mm: r.stature_mm,
                phenotype,
                locals,
                angles,
            })
        })
        .collect::<Result<Vec<Subject>>>()?;
    // The variety moves the stature too (the legs', neck's and head's own modifiers): the
    // height parameter is solved again for the person's stature, as the broad sampler does.
    if ANSUR_VARIETY > 0.0 {
        use rayon::prelude::*;
        out.par_iter_mut().try_for_each(|s| -> Result<()> {
            s.phenotype.height =
                solve_height(a, rig, &s.phenotype, &s.locals, s.target_stature_mm)?;
            Ok(())
        })?;
    }
    Ok(out)
}

/// The height parameter giving `stature` mm (stature is linear in it; clamped to [0, 1]).
pub fn solve_height(
    a: &Assets,
    rig: &ReducedRig,
    ph: &Phenotype,
    locals: &[(usize, f64)],
    stature: f64,
) -> Result<f64> {
    let at = |h: f64| -> Result<f64> {
        let p = Phenotype {
            height: h,
            ..ph.clone()
        };
        Ok(generate(a, rig, &p, locals)?.stature())
    };
    let s0 = at(0.0)?;
    let s1 = at(1.0)?;
    Ok(clamp01((stature - s0) / (s1 - s0)))
}

/// Stature statistics of a sample by sex: `(sex, count, mean mm, s.d. mm)`.
pub fn stature_stats(subjects: &[Subject], statures: &[f64]) -> Vec<(String, usize, f64, f64)> {
    ["male", "female"]
        .iter()
        .map(|sex| {
            let v: Vec<f64> = subjects
                .iter()
                .zip(statures)
                .filter(|(s, _)| s.sex == *sex)
                .map(|(_, &h)| h)
                .collect();
            let n = v.len().max(1) as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = (v.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
            (sex.to_string(), v.len(), mean, sd)
        })
        .collect()
}
