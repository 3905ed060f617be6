//! Solving MakeHuman parameters for real people: for one ANSUR II person, the phenotype
//! (height, weight, muscle, proportions; sex and age as surveyed) and the local modifiers
//! whose body, measured by ANSUR's definitions ([`measure_ansur`]), measures as that person
//! did, mass included.
//!
//! The solve is a bounded Levenberg-Marquardt over the parameters, residuals in each
//! measurement's tolerance ([`tolerance`]: 5 mm for a girth, 3 mm for a length or height, 2%
//! of the mass) and a weak prior pulling each local modifier to zero. Bodies are assembled in
//! the template's topology straight from the targets ([`TemplateTargets`]), not through the
//! full 19,158-vertex mesh: the same vertices [`super::template::Template::restrict`] gives,
//! to a translation.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::makehuman::assets::Assets;
use crate::makehuman::body::{age_parameter, macro_coefficients, Phenotype};
use crate::measure::{measure, measure_ansur, AnsurMeasurements, Topology};
use crate::population::ansur::{AnsurPerson, AnsurTable, Sex};
use crate::population::template::Template;
use nalgebra::{DMatrix, DVector};

/// A target restricted to the template: `(template vertex, delta mm, model frame)`.
type Sparse = Vec<(u32, Vec3)>;

/// The MakeHuman base mesh and targets restricted to the template's vertices (model frame,
/// mm), to assemble template-topology bodies without the full mesh.
pub struct TemplateTargets {
    base: Vec<Vec3>,
    macros: Vec<Sparse>,
    /// Per local modifier: (decrease, increase) targets.
    locals: Vec<(Sparse, Sparse)>,
}

/// OBJ frame (dm, +Y up, +Z forward) -> model frame (mm, z up, facing -y), for a delta.
fn delta_to_model(d: [f32; 3]) -> Vec3 {
    Vec3::new(
        100.0 * d[0] as f64,
        -100.0 * d[2] as f64,
        100.0 * d[1] as f64,
    )
}

impl TemplateTargets {
    pub fn new(a: &Assets, t: &Template) -> TemplateTargets {
        // Each base-mesh vertex's share in template vertices: all of a template vertex that
        // is a body vertex, half of one that is the midpoint of a body edge.
        let mut uses: Vec<Vec<(u32, f64)>> = vec![Vec::new(); a.base.len()];
        for (k, &[u, v]) in t.sources.iter().enumerate() {
            if u == v {
                uses[u as usize].push((k as u32, 1.0));
            } else {
                uses[u as usize].push((k as u32, 0.5));
                uses[v as usize].push((k as u32, 0.5));
            }
        }
        let restrict = |deltas: &[(u32, [f32; 3])]| -> Sparse {
            deltas
                .iter()
                .flat_map(|&(i, d)| {
                    let d = delta_to_model(d);
                    uses[i as usize].iter().map(move |&(k, s)| (k, d * s))
                })
                .collect()
        };
        let opt = |t: &Option<crate::makehuman::assets::Target>| {
            t.as_ref().map_or_else(Vec::new, |t| restrict(&t.deltas))
        };
        let model = |v: u32| crate::makehuman::body::obj_to_model(&a.base[v as usize]);
        TemplateTargets {
            base: t
                .sources
                .iter()
                .map(|&[u, v]| (model(u) + model(v)) * 0.5)
                .collect(),
            macros: a
                .macros
                .iter()
                .map(|m| restrict(&m.target.deltas))
                .collect(),
            locals: a
                .locals
                .iter()
                .map(|l| (opt(&l.negative), opt(&l.positive)))
                .collect(),
        }
    }

    /// The template-topology body of a phenotype and local modifiers (as
    /// [`crate::makehuman::body::generate`] makes it, restricted, but not moved onto the
    /// floor).
    pub fn body(&self, a: &Assets, ph: &Phenotype, locals: &[(usize, f64)]) -> Vec<Vec3> {
        let mut v = self.base.clone();
        let add = |v: &mut Vec<Vec3>, s: &Sparse, c: f64| {
            for (i, d) in s {
                v[*i as usize] += d * c;
            }
        };
        for (s, c) in self.macros.iter().zip(macro_coefficients(a, ph)) {
            if c != 0.0 {
                add(&mut v, s, c);
            }
        }
        for &(i, x) in locals {
            let (neg, pos) = &self.locals[i];
            add(&mut v, if x < 0.0 { neg } else { pos }, x.abs());
        }
        v
    }
}

/// The local modifiers the solve moves (MakeHuman's names without the side; a sided one
/// moves both sides alike).
pub const SOLVED_MODIFIERS: [&str; 29] = [
    "measure-bust-circ-decr-incr",
    "measure-underbust-circ-decr-incr",
    "measure-waist-circ-decr-incr",
    "measure-hips-circ-decr-incr",
    "measure-thigh-circ-decr-incr",
    "measure-calf-circ-decr-incr",
    "measure-neck-circ-decr-incr",
    "measure-shoulder-dist-decr-incr",
    "measure-upperarm-length-decr-incr",
    "measure-lowerarm-length-decr-incr",
    "measure-upperleg-height-decr-incr",
    "measure-lowerleg-height-decr-incr",
    "measure-napetowaist-dist-decr-incr",
    "measure-waisttohip-dist-decr-incr",
    "torso-scale-depth-decr-incr",
    "torso-scale-horiz-decr-incr",
    "hip-scale-depth-decr-incr",
    "hip-scale-horiz-decr-incr",
    "buttocks-volume-decr-incr",
    "stomach-pregnant-decr-incr",
    "measure-neck-height-decr-incr",
    "head-scale-vert-decr-incr",
    "torso-scale-vert-decr-incr",
    "hip-scale-vert-decr-incr",
    "upperlegs-height-decr-incr",
    "upperarm-fat-decr-incr",
    "lowerarm-fat-decr-incr",
    "upperleg-fat-decr-incr",
    "lowerleg-fat-decr-incr",
];

/// Whether MakeHuman local modifier `local` is the solved modifier `name` (its unsided
/// name, or either side's: "l-NAME", "r-NAME").
fn is_modifier(local: &str, name: &str) -> bool {
    local == name
        || local.strip_prefix("l-") == Some(name)
        || local.strip_prefix("r-") == Some(name)
}

/// The ANSUR columns the solve matches (besides `mass_kg`). Left out: the chest's and the
/// hips' breadths (the survey's subjects stand with the feet together and the arms hanging,
/// the MakeHuman rest posture with both abducted, which widens the hips' section; and the
/// survey's chest caliper reads less than the section's whole width), and the knee's,
/// ankle's, 10th rib's and Suprasternale's heights (left as a check of the template's
/// landmark rules against the survey: docs/template.md).
pub const SOLVED_COLUMNS: [&str; 20] = [
    "stature",
    "chestcircumference",
    "chestdepth",
    "waistcircumference",
    "waistbreadth",
    "waistdepth",
    "buttockcircumference",
    "buttockdepth",
    "thighcircumference",
    "calfcircumference",
    "neckcircumference",
    "biacromialbreadth",
    "crotchheight",
    "acromialheight",
    "cervicaleheight",
    "iliocristaleheight",
    "trochanterionheight",
    "waistheightomphalion",
    "acromionradialelength",
    "radialestylionlength",
];

/// How closely a column is to be matched, in its unit: 5 mm for a girth, 3 mm for a length,
/// breadth, depth or height, 1% for the mass (of `value`); 10 mm for the acromion's and
/// Cervicale's heights, whose template landmarks sit 34 mm apart in height on generated men
/// where ANSUR's men have 76 (a landmark rule still to revisit), so that they do not
/// bend the rest of the body.
pub fn tolerance(column: &str, value: f64) -> f64 {
    if column == "mass_kg" {
        0.01 * value
    } else if column == "acromialheight" || column == "cervicaleheight" {
        10.0
    } else if column.ends_with("circumference") {
        5.0
    } else {
        3.0
    }
}

/// The bounds of the solved parameters: the macros over MakeHuman's range, the local
/// modifiers half as far again as their nominal one (a target is a linear displacement:
/// 1.5 moves its vertices one and a half times as far).
const LOCAL_BOUND: f64 = 1.5;

/// How strongly a local modifier is pulled to zero, in tolerance units per unit of modifier:
/// a modifier at 1 costs as much as a measurement missed by half its tolerance.
const LOCAL_PRIOR: f64 = 0.5;

/// Options of one solve.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    pub iterations: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { iterations: 12 }
    }
}

/// One person solved: the parameters, and each column's target and achieved value.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SolvedPerson {
    pub id: String,
    pub sex: Sex,
    pub age_years: f64,
    pub phenotype: Phenotype,
    /// `(MakeHuman local modifier name, value)`, both sides of a sided one listed.
    pub locals: Vec<(String, f64)>,
    /// `(column, ANSUR value, the solved body's value)` (mm; mass_kg in kg).
    pub columns: Vec<(String, f64, f64)>,
    /// The weighted cost at the solution (sum of squared residuals in tolerance units).
    pub cost: f64,
    pub iterations: usize,
}

/// What the solve needs once: the targets, the topology that measures, the modifier slots.
pub struct Solver<'a> {
    pub assets: &'a Assets,
    pub targets: TemplateTargets,
    pub top: Topology<'a>,
    /// Per solved modifier, the indices into `assets.locals` it moves (one, or both sides).
    slots: Vec<Vec<usize>>,
}

impl<'a> Solver<'a> {
    pub fn new(assets: &'a Assets, template: &Template, top: Topology<'a>) -> Result<Solver<'a>> {
        if top.parts.len() != template.len() {
            return Err(Error::invalid(format!(
                "the measuring topology has {} vertices, the template {}",
                top.parts.len(),
                template.len()
            )));
        }
        let slots = SOLVED_MODIFIERS
            .iter()
            .map(|name| {
                let s: Vec<usize> = assets
                    .locals
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| is_modifier(&l.name, name))
                    .map(|(i, _)| i)
                    .collect();
                if s.is_empty() {
                    Err(Error::invalid(format!(
                        "the assets have no local modifier {name}"
                    )))
                } else {
                    Ok(s)
                }
            })
            .collect::<Result<_>>()?;
        Ok(Solver {
            assets,
            targets: TemplateTargets::new(assets, template),
            top,
            slots,
        })
    }

    /// Parameters `x` (height, weight, muscle, proportions, then [`SOLVED_MODIFIERS`]) of a
    /// person of `sex` and `age` as a phenotype and local modifiers.
    fn unpack(&self, x: &[f64], sex: Sex, age_years: f64) -> (Phenotype, Vec<(usize, f64)>) {
        let ph = Phenotype {
            gender: if sex == Sex::Male { 0.0 } else { 1.0 },
            age: age_parameter(age_years),
            height: x[0],
            weight: x[1],
            muscle: x[2],
            proportions: x[3],
            ..Phenotype::default()
        };
        let locals = self
            .slots
            .iter()
            .zip(&x[4..])
            .flat_map(|(s, &v)| s.iter().map(move |&i| (i, v)))
            .collect();
        (ph, locals)
    }

    /// The template-topology body of parameters `x`, and its ANSUR measurements.
    pub fn measure_at(&self, x: &[f64], sex: Sex, age: f64) -> Result<AnsurMeasurements> {
        let (ph, locals) = self.unpack(x, sex, age);
        let p = self.targets.body(self.assets, &ph, &locals);
        measure_ansur(&self.top, &p, &measure(&self.top, &p)?)
    }

    /// Solve one person (see the module doc). `table` names the person's columns.
    pub fn solve(
        &self,
        table: &AnsurTable,
        person: &AnsurPerson,
        opts: &SolveOptions,
    ) -> Result<SolvedPerson> {
        let cols: Vec<(&str, f64)> = SOLVED_COLUMNS
            .iter()
            .map(|c| Ok((*c, person.values[table.column(c)?])))
            .chain(std::iter::once(Ok(("mass_kg", person.mass_kg))))
            .collect::<Result<_>>()?;
        let (sex, age) = (person.sex, person.age_years);
        let np = 4 + SOLVED_MODIFIERS.len();
        let lower: Vec<f64> = (0..np)
            .map(|k| if k < 4 { 0.0 } else { -LOCAL_BOUND })
            .collect();
        let upper: Vec<f64> = (0..np)
            .map(|k| if k < 4 { 1.0 } else { LOCAL_BOUND })
            .collect();
        let residuals = |x: &[f64]| -> Result<DVector<f64>> {
            let m = self.measure_at(x, sex, age)?;
            let mut r = Vec::with_capacity(cols.len() + np - 4);
            for &(c, t) in &cols {
                let v = m.get(c).unwrap_or(f64::NAN);
                r.push((v - t) / tolerance(c, t));
            }
            r.extend(x[4..].iter().map(|v| LOCAL_PRIOR * v));
            if r.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(format!(
                    "ANSUR person {}: a measurement of the body is not finite",
                    person.id
                )));
            }
            Ok(DVector::from_vec(r))
        };
        // Start: average build, the height for the stature (stature is linear in it); then
        // the four macros alone; then everything.
        let mut x = vec![0.5; 4];
        x.extend(std::iter::repeat_n(0.0, np - 4));
        let stature_at = |h: f64, x: &[f64]| -> Result<f64> {
            let mut y = x.to_vec();
            y[0] = h;
            Ok(self.measure_at(&y, sex, age)?.stature)
        };
        let (s0, s1) = (stature_at(0.0, &x)?, stature_at(1.0, &x)?);
        x[0] = ((cols[0].1 - s0) / (s1 - s0)).clamp(0.0, 1.0);
        let macros: Vec<bool> = (0..np).map(|k| k < 4).collect();
        let (x, _, it_macros) =
            bounded_lm(&residuals, x, &lower, &upper, &macros, opts.iterations)?;
        let all = vec![true; np];
        let (x, cost, it_all) = bounded_lm(&residuals, x, &lower, &upper, &all, opts.iterations)?;
        let iterations = it_macros + it_all;
        let m = self.measure_at(&x, sex, age)?;
        let (phenotype, locals) = self.unpack(&x, sex, age);
        Ok(SolvedPerson {
            id: person.id.clone(),
            sex,
            age_years: age,
            phenotype,
            locals: locals
                .iter()
                .map(|&(i, v)| (self.assets.locals[i].name.clone(), v))
                .collect(),
            columns: cols
                .iter()
                .map(|&(c, t)| (c.to_string(), t, m.get(c).unwrap_or(f64::NAN)))
                .collect(),
            cost,
            iterations,
        })
    }
}

/// Forward-difference step of the Jacobian (parameter units).
const FD_STEP: f64 = 0.01;

/// Levenberg-Marquardt over the parameters `free` marks, each kept within its bounds (a
/// parameter at a bound whose step points outward is held there for that step). The
/// Jacobian is taken by forward differences at the start and after a failed step, and
/// updated by Broyden's rank-one rule after an accepted one. Returns the parameters, the
/// cost (sum of squared residuals) and the iterations run.
fn bounded_lm(
    residuals: &dyn Fn(&[f64]) -> Result<DVector<f64>>,
    mut x: Vec<f64>,
    lower: &[f64],
    upper: &[f64],
    free: &[bool],
    iterations: usize,
) -> Result<(Vec<f64>, f64, usize)> {
    let np = x.len();
    let mut r = residuals(&x)?;
    let mut cost = r.norm_squared();
    let jacobian = |x: &[f64], r: &DVector<f64>| -> Result<DMatrix<f64>> {
        let mut j = DMatrix::zeros(r.len(), np);
        for k in (0..np).filter(|&k| free[k]) {
            let mut y = x.to_vec();
            let h = if y[k] + FD_STEP > upper[k] {
                -FD_STEP
            } else {
                FD_STEP
            };
            y[k] += h;
            j.set_column(k, &((residuals(&y)? - r) / h));
        }
        Ok(j)
    };
    let mut jac = jacobian(&x, &r)?;
    let mut fresh = true;
    let mut mu = 1e-2;
    let mut done = 0;
    while done < iterations {
        done += 1;
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        // Held: fixed, or at a bound with the gradient pushing outward.
        let held: Vec<bool> = (0..np)
            .map(|k| {
                !free[k] || (x[k] <= lower[k] && jtr[k] > 0.0) || (x[k] >= upper[k] && jtr[k] < 0.0)
            })
            .collect();
        let mut accepted = None;
        for _ in 0..5 {
            let mut a = jtj.clone();
            let mut b = -&jtr;
            for k in 0..np {
                if held[k] {
                    a.row_mut(k).fill(0.0);
                    a.column_mut(k).fill(0.0);
                    a[(k, k)] = 1.0;
                    b[k] = 0.0;
                } else {
                    a[(k, k)] += mu * jtj[(k, k)].max(1e-6);
                }
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&b)) else {
                mu *= 10.0;
                continue;
            };
            let y: Vec<f64> = (0..np)
                .map(|k| (x[k] + step[k]).clamp(lower[k], upper[k]))
                .collect();
            let ry = residuals(&y)?;
            let c = ry.norm_squared();
            if c < cost {
                accepted = Some((y, ry, c));
                mu = (mu / 3.0).max(1e-6);
                break;
            }
            mu *= 10.0;
        }
        match accepted {
            Some((y, ry, c)) => {
                let gain = (cost - c) / cost.max(1e-12);
                // Broyden: J += (dr - J dx) dx^T / |dx|^2.
                let dx = DVector::from_iterator(np, (0..np).map(|k| y[k] - x[k]));
                let dr = &ry - &r;
                let n2 = dx.norm_squared();
                if n2 > 0.0 {
                    jac += (&dr - &jac * &dx) * dx.transpose() / n2;
                }
                x = y;
                r = ry;
                cost = c;
                fresh = false;
                if gain < 1e-4 {
                    break;
                }
            }
            None if fresh => break,
            None => {
                jac = jacobian(&x, &r)?;
                fresh = true;
                mu = 1e-2;
            }
        }
    }
    Ok((x, cost, done))
}

/// One row of the committed solved population (`fixtures/ansur/solved.csv.gz`): an ANSUR
/// person's survey figures and the solved parameters, enough to regenerate the body.
#[derive(Clone, Debug, PartialEq)]
pub struct SolvedRow {
    pub id: String,
    pub sex: Sex,
    pub age_years: f64,
    pub stature_mm: f64,
    pub mass_kg: f64,
    /// height, weight, muscle, proportions.
    pub macros: [f64; 4],
    /// One value per [`SOLVED_MODIFIERS`] entry (both sides of a sided one alike).
    pub modifiers: Vec<f64>,
}

/// The committed solved population, compiled in (regenerated by `bodyfit ansur solve`).
const SOLVED: &[u8] = include_bytes!("../../fixtures/ansur/solved.csv.gz");

/// Decimals the committed parameters keep (the bodies are regenerated from these values).
const SOLVED_DECIMALS: usize = 5;

impl SolvedRow {
    /// From a solve's result and the person's survey figures.
    pub fn of(s: &SolvedPerson, stature_mm: f64, mass_kg: f64) -> SolvedRow {
        let value = |name: &str| {
            s.locals
                .iter()
                .find(|(n, _)| is_modifier(n, name))
                .map_or(0.0, |l| l.1)
        };
        let ph = &s.phenotype;
        SolvedRow {
            id: s.id.clone(),
            sex: s.sex,
            age_years: s.age_years,
            stature_mm,
            mass_kg,
            macros: [ph.height, ph.weight, ph.muscle, ph.proportions],
            modifiers: SOLVED_MODIFIERS.iter().map(|n| value(n)).collect(),
        }
    }

    /// The phenotype and the local modifiers (indices into `a.locals`) of this person.
    pub fn parameters(&self, a: &Assets) -> Result<(Phenotype, Vec<(usize, f64)>)> {
        let ph = Phenotype {
            gender: if self.sex == Sex::Male { 0.0 } else { 1.0 },
            age: age_parameter(self.age_years),
            height: self.macros[0],
            weight: self.macros[1],
            muscle: self.macros[2],
            proportions: self.macros[3],
            ..Phenotype::default()
        };
        let mut locals = Vec::new();
        for (name, &v) in SOLVED_MODIFIERS.iter().zip(&self.modifiers) {
            let mut found = false;
            for (i, l) in a.locals.iter().enumerate() {
                if is_modifier(&l.name, name) {
                    locals.push((i, v));
                    found = true;
                }
            }
            if !found {
                return Err(Error::invalid(format!(
                    "the assets have no local modifier {name}"
                )));
            }
        }
        Ok((ph, locals))
    }
}

/// The header of the solved population's CSV.
fn solved_header() -> String {
    let mut h = vec![
        "subjectid",
        "sex",
        "age",
        "stature_mm",
        "mass_kg",
        "height",
        "weight",
        "muscle",
        "proportions",
    ];
    h.extend(SOLVED_MODIFIERS);
    h.join(",")
}

/// The solved population as CSV text (rows in the order given; parameters rounded to
/// [`SOLVED_DECIMALS`] decimals).
pub fn solved_csv(rows: &[SolvedRow]) -> String {
    let mut out = solved_header();
    out.push('\n');
    for r in rows {
        let mut f = vec![
            r.id.clone(),
            r.sex.name().to_string(),
            format!("{}", r.age_years),
            format!("{}", r.stature_mm),
            format!("{}", r.mass_kg),
        ];
        let d = SOLVED_DECIMALS;
        f.extend(r.macros.iter().chain(&r.modifiers).map(|v| {
            let s = format!("{v:.d$}");
            // "-0.00000" and "0.00000" are the same value: write it once.
            if s.trim_start_matches('-')
                .trim_matches(|c| c == '0' || c == '.')
                .is_empty()
            {
                "0".to_string()
            } else {
                s
            }
        }));
        out.push_str(&f.join(","));
        out.push('\n');
    }
    out
}

/// Parse the solved population's CSV text.
pub fn parse_solved(path: &std::path::Path, text: &str) -> Result<Vec<SolvedRow>> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == solved_header() => {}
        _ => {
            return Err(Error::parse(
                path,
                1,
                format!("expected the header {:?}", solved_header()),
            ))
        }
    }
    let n = 9 + SOLVED_MODIFIERS.len();
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != n {
                return Err(Error::parse(
                    path,
                    i + 1,
                    format!("{} fields, expected {n}", f.len()),
                ));
            }
            let num = |k: usize| -> Result<f64> {
                f[k].parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| Error::parse(path, i + 1, format!("not a number: {:?}", f[k])))
            };
            let sex = match f[1] {
                "male" => Sex::Male,
                "female" => Sex::Female,
                s => return Err(Error::parse(path, i + 1, format!("sex {s:?}"))),
            };
            Ok(SolvedRow {
                id: f[0].to_string(),
                sex,
                age_years: num(2)?,
                stature_mm: num(3)?,
                mass_kg: num(4)?,
                macros: [num(5)?, num(6)?, num(7)?, num(8)?],
                modifiers: (9..n).map(num).collect::<Result<_>>()?,
            })
        })
        .collect()
}

/// Gzip `text` deterministically (no time stamp, no file name), as the committed file is.
pub fn gzip_deterministic(text: &str) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::GzBuilder::new()
        .mtime(0)
        .write(Vec::new(), flate2::Compression::best());
    e.write_all(text.as_bytes()).expect("writing to memory");
    e.finish().expect("writing to memory")
}

/// The committed solved population (every third ANSUR II person, in table order).
pub fn builtin_solved() -> Vec<SolvedRow> {
    use std::io::Read;
    let mut text = String::new();
    flate2::read::GzDecoder::new(SOLVED)
        .read_to_string(&mut text)
        .expect("the compiled-in solved population is gzip text");
    parse_solved(std::path::Path::new("fixtures/ansur/solved.csv.gz"), &text)
        .expect("the compiled-in solved population")
}
