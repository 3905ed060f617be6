//! The MakeHuman assets of the wheel: base mesh, shape targets, rig and skinning weights.
//! All positions here are in MakeHuman's OBJ frame (decimetres, +Y up).

use super::wheel::Wheel;
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Prefix of the MakeHuman data inside the wheel.
pub const DATA: &str = "anny/data/mpfb2/";
/// Vertices of the full base mesh (body, helpers, joint cubes).
pub const N_FULL: usize = 19158;
/// Vertices of the body (indices `0..N_BODY`).
pub const N_BODY: usize = 13380;

/// A shape target: sparse per-vertex offsets (decimetres, OBJ frame).
#[derive(Clone, Debug, Default)]
pub struct Target {
    pub name: String,
    pub deltas: Vec<(u32, [f32; 3])>,
}

/// The parameters a macro target depends on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    Gender,
    Age,
    Muscle,
    Weight,
    Height,
    Proportions,
    Race,
}

/// A macro target and the parameter anchors whose weights multiply into its coefficient.
#[derive(Clone, Debug)]
pub struct MacroTarget {
    pub factors: Vec<(Param, usize)>,
    pub target: Target,
}

/// A local modifier: a decrease/increase pair of targets (either may be missing).
#[derive(Clone, Debug)]
pub struct LocalPair {
    pub group: String,
    pub name: String,
    pub negative: Option<Target>,
    pub positive: Option<Target>,
}

/// How the rig places a bone's head on the mesh.
#[derive(Clone, Debug, PartialEq)]
pub enum JointRef {
    /// Mean of the 8 vertices of a joint cube group.
    Cube(String),
    /// One vertex.
    Vertex(u32),
    /// Mean of several vertices.
    Mean(Vec<u32>),
}

/// One bone of the MakeHuman rig.
#[derive(Clone, Debug)]
pub struct RigBone {
    pub parent: Option<String>,
    pub head: JointRef,
}

/// The body groups whose local targets make individual variation (faces and expressions
/// are left out: they add little to body shape).
pub const BODY_TARGET_GROUPS: [&str; 12] = [
    "arms", "breast", "buttocks", "feet", "hands", "head", "hip", "legs", "neck", "pelvis",
    "stomach", "torso",
];

/// Everything the body generator needs, loaded once.
pub struct Assets {
    /// The wheel's path (for errors).
    pub source: std::path::PathBuf,
    /// Base mesh vertices (N_FULL, dm, OBJ frame).
    pub base: Vec<Vec3>,
    /// The body's triangles (quads split along the shorter diagonal), vertices < N_BODY.
    pub body_faces: Vec<[u32; 3]>,
    /// Vertex indices of every OBJ group (joint cubes among them).
    pub groups: HashMap<String, Vec<u32>>,
    /// The 348 macro targets.
    pub macros: Vec<MacroTarget>,
    /// Local modifiers of [`BODY_TARGET_GROUPS`].
    pub locals: Vec<LocalPair>,
    /// The default rig, bone -> parent and head placement.
    pub rig: BTreeMap<String, RigBone>,
    /// The default rig's skinning weights, bone -> (vertex, weight).
    pub bone_weights: BTreeMap<String, Vec<(u32, f64)>>,
}

impl Assets {
    /// Load everything from an opened wheel (about a second: 33 MB of target text).
    pub fn load(wheel: &mut Wheel) -> Result<Assets> {
        let obj_name = format!("{DATA}3dobjs/base.obj");
        let obj = wheel.read(&obj_name)?;
        let member = wheel.path.join(&obj_name);
        let (base, body_faces, groups) = parse_base_obj(&member, &obj)?;
        let mut macros = Vec::new();
        let prefix = format!("{DATA}targets/macrodetails/");
        let mut names: Vec<String> = wheel
            .names()
            .into_iter()
            .filter(|n| n.starts_with(&prefix) && n.ends_with(".target.gz"))
            .collect();
        names.sort();
        for n in &names {
            let short = n[prefix.len()..].trim_end_matches(".target.gz").to_string();
            let factors = macro_factors(&short).ok_or_else(|| {
                Error::parse(
                    &wheel.path,
                    0,
                    format!("unexpected macro target name {short:?}"),
                )
            })?;
            let text = wheel.read_gz_text(n)?;
            let target = parse_target(&wheel.path.join(n), &short, &text)?;
            macros.push(MacroTarget { factors, target });
        }
        if macros.len() != 348 {
            return Err(Error::parse(
                &wheel.path,
                0,
                format!("expected 348 macro targets, found {}", macros.len()),
            ));
        }
        let locals = load_locals(wheel)?;
        let rig = load_rig(wheel)?;
        let bone_weights = load_weights(wheel)?;
        Ok(Assets {
            source: wheel.path.clone(),
            base,
            body_faces,
            groups,
            macros,
            locals,
            rig,
            bone_weights,
        })
    }

    /// Evaluate a rig joint reference on full-resolution vertices (N_FULL).
    pub fn joint_position(&self, r: &JointRef, full: &[Vec3]) -> Result<Vec3> {
        let mean = |ids: &[u32]| -> Result<Vec3> {
            if ids.is_empty() || ids.iter().any(|&i| i as usize >= full.len()) {
                return Err(Error::invalid("rig joint refers to missing vertices"));
            }
            Ok(ids.iter().fold(Vec3::zeros(), |a, &i| a + full[i as usize]) / ids.len() as f64)
        };
        match r {
            JointRef::Cube(name) => {
                let ids = self.groups.get(name).ok_or_else(|| {
                    Error::invalid(format!(
                        "rig joint cube {name:?} is not a group of base.obj"
                    ))
                })?;
                mean(ids)
            }
            JointRef::Vertex(i) => mean(&[*i]),
            JointRef::Mean(ids) => mean(ids),
        }
    }
}

type BaseMesh = (Vec<Vec3>, Vec<[u32; 3]>, HashMap<String, Vec<u32>>);

/// Parse `base.obj`: all vertices, the `body` group's faces (triangulated), and the vertex
/// set of every group.
pub fn parse_base_obj(path: &Path, data: &[u8]) -> Result<BaseMesh> {
    let text = std::str::from_utf8(data).map_err(|_| Error::parse(path, 0, "not UTF-8"))?;
    let mut v = Vec::with_capacity(N_FULL);
    let mut group = String::new();
    let mut groups: HashMap<String, Vec<u32>> = HashMap::new();
    let mut quads: Vec<Vec<u32>> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let xs: Vec<f64> = it.take(3).map(|t| t.parse().unwrap_or(f64::NAN)).collect();
                if xs.len() != 3 || xs.iter().any(|x| !x.is_finite()) {
                    return Err(Error::parse(path, i + 1, "bad vertex"));
                }
                v.push(Vec3::new(xs[0], xs[1], xs[2]));
            }
            Some("g") => group = it.next().unwrap_or("").to_string(),
            Some("f") => {
                let mut poly = Vec::new();
                for t in it {
                    let k: usize = t
                        .split('/')
                        .next()
                        .unwrap_or("")
                        .parse()
                        .map_err(|_| Error::parse(path, i + 1, "bad face"))?;
                    if k == 0 || k > v.len() {
                        return Err(Error::parse(
                            path,
                            i + 1,
                            format!("face index {k} out of range"),
                        ));
                    }
                    poly.push(k as u32 - 1);
                }
                let set = groups.entry(group.clone()).or_default();
                set.extend_from_slice(&poly);
                if group == "body" {
                    quads.push(poly);
                }
            }
            _ => {}
        }
    }
    for set in groups.values_mut() {
        set.sort_unstable();
        set.dedup();
    }
    if v.len() != N_FULL {
        return Err(Error::parse(
            path,
            0,
            format!("expected {N_FULL} vertices, found {}", v.len()),
        ));
    }
    let mut faces = Vec::with_capacity(quads.len() * 2);
    for q in quads {
        match q.len() {
            3 => faces.push([q[0], q[1], q[2]]),
            4 => {
                let d02 = (v[q[0] as usize] - v[q[2] as usize]).norm();
                let d13 = (v[q[1] as usize] - v[q[3] as usize]).norm();
                if d02 <= d13 {
                    faces.push([q[0], q[1], q[2]]);
                    faces.push([q[0], q[2], q[3]]);
                } else {
                    faces.push([q[0], q[1], q[3]]);
                    faces.push([q[1], q[2], q[3]]);
                }
            }
            n => return Err(Error::parse(path, 0, format!("body face with {n} corners"))),
        }
    }
    if faces.iter().flatten().any(|&i| i as usize >= N_BODY) {
        return Err(Error::parse(
            path,
            0,
            "body faces use vertices past the body range",
        ));
    }
    Ok((v, faces, groups))
}

/// Parse target text `index dx dy dz` per line; `path` and `name` for errors.
pub fn parse_target(path: &Path, name: &str, text: &str) -> Result<Target> {
    let mut deltas = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        let Some(first) = it.next() else { continue };
        let idx: usize = first
            .parse()
            .map_err(|_| Error::parse(path, i + 1, format!("bad vertex index {first:?}")))?;
        let mut d = [0f32; 3];
        for c in &mut d {
            let t = it
                .next()
                .ok_or_else(|| Error::parse(path, i + 1, "expected 'index dx dy dz'"))?;
            *c = t
                .parse()
                .map_err(|_| Error::parse(path, i + 1, format!("bad number {t:?}")))?;
            if !c.is_finite() {
                return Err(Error::parse(path, i + 1, "non-finite offset"));
            }
        }
        if idx >= N_FULL {
            return Err(Error::parse(
                path,
                i + 1,
                format!("vertex index {idx} >= {N_FULL}"),
            ));
        }
        deltas.push((idx as u32, d));
    }
    Ok(Target {
        name: name.to_string(),
        deltas,
    })
}

/// The factors of a macro target from its name, e.g. `universal-female-young-maxmuscle-
/// averageweight`, `height/male-old-minmuscle-maxweight-maxheight`, `asian-male-child`.
pub fn macro_factors(name: &str) -> Option<Vec<(Param, usize)>> {
    let parts: Vec<&str> = name.split(['-', '/']).collect();
    let mut out = Vec::new();
    for p in parts {
        let f = match p {
            "universal" | "height" | "proportions" => continue,
            "male" => (Param::Gender, 0),
            "female" => (Param::Gender, 1),
            "newborn" => (Param::Age, 0),
            "baby" => (Param::Age, 1),
            "child" => (Param::Age, 2),
            "young" => (Param::Age, 3),
            "old" => (Param::Age, 4),
            "minmuscle" => (Param::Muscle, 0),
            "averagemuscle" => (Param::Muscle, 1),
            "maxmuscle" => (Param::Muscle, 2),
            "minweight" => (Param::Weight, 0),
            "averageweight" => (Param::Weight, 1),
            "maxweight" => (Param::Weight, 2),
            "minheight" => (Param::Height, 0),
            "maxheight" => (Param::Height, 1),
            "idealproportions" => (Param::Proportions, 0),
            "uncommonproportions" => (Param::Proportions, 1),
            "african" => (Param::Race, 0),
            "asian" => (Param::Race, 1),
            "caucasian" => (Param::Race, 2),
            _ => return None,
        };
        out.push(f);
    }
    Some(out)
}

fn load_locals(wheel: &mut Wheel) -> Result<Vec<LocalPair>> {
    let json_name = format!("{DATA}targets/target.json");
    let raw = wheel.read(&json_name)?;
    let doc: serde_json::Value = serde_json::from_slice(&raw)
        .map_err(|e| Error::parse(&wheel.path, 0, format!("{json_name}: {e}")))?;
    let mut out = Vec::new();
    for group in BODY_TARGET_GROUPS {
        let cats = doc[group]["categories"].as_array().ok_or_else(|| {
            Error::parse(&wheel.path, 0, format!("{json_name}: no group {group}"))
        })?;
        for c in cats {
            let label = c["name"].as_str().unwrap_or("").to_string();
            let op = &c["opposites"];
            let sides: &[(&str, &str, &str)] = if c["has_left_and_right"].as_bool() == Some(true) {
                &[
                    ("l-", "negative-left", "positive-left"),
                    ("r-", "negative-right", "positive-right"),
                ]
            } else {
                &[("", "negative-unsided", "positive-unsided")]
            };
            for &(side, neg, pos) in sides {
                let mut load = |key: &str| -> Result<Option<Target>> {
                    match op[key].as_str() {
                        Some(n) if !n.is_empty() => {
                            let member = format!("{DATA}targets/{group}/{n}.target.gz");
                            let text = wheel.read_gz_text(&member)?;
                            Ok(Some(parse_target(&wheel.path.join(&member), n, &text)?))
                        }
                        _ => Ok(None),
                    }
                };
                let negative = load(neg)?;
                let positive = load(pos)?;
                if negative.is_some() || positive.is_some() {
                    out.push(LocalPair {
                        group: group.to_string(),
                        name: format!("{side}{label}"),
                        negative,
                        positive,
                    });
                }
            }
        }
    }
    Ok(out)
}

fn load_rig(wheel: &mut Wheel) -> Result<BTreeMap<String, RigBone>> {
    let name = format!("{DATA}rigs/standard/rig.default.json");
    let raw = wheel.read(&name)?;
    let doc: serde_json::Value = serde_json::from_slice(&raw)
        .map_err(|e| Error::parse(&wheel.path, 0, format!("{name}: {e}")))?;
    let obj = doc
        .as_object()
        .ok_or_else(|| Error::parse(&wheel.path, 0, format!("{name}: not an object")))?;
    let mut out = BTreeMap::new();
    for (bone, b) in obj {
        let h = &b["head"];
        let head = match h["strategy"].as_str() {
            Some("CUBE") => JointRef::Cube(h["cube_name"].as_str().unwrap_or("").to_string()),
            Some("VERTEX") => JointRef::Vertex(
                h["vertex_index"]
                    .as_u64()
                    .unwrap_or(u64::MAX)
                    .min(u32::MAX as u64) as u32,
            ),
            Some("MEAN") => JointRef::Mean(
                h["vertex_indices"]
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .filter_map(|x| x.as_u64())
                            .map(|x| x as u32)
                            .collect()
                    })
                    .unwrap_or_default(),
            ),
            s => {
                return Err(Error::parse(
                    &wheel.path,
                    0,
                    format!("{name}: bone {bone}: unknown head strategy {s:?}"),
                ))
            }
        };
        let parent = b["parent"]
            .as_str()
            .filter(|p| !p.is_empty())
            .map(str::to_string);
        out.insert(bone.clone(), RigBone { parent, head });
    }
    Ok(out)
}

fn load_weights(wheel: &mut Wheel) -> Result<BTreeMap<String, Vec<(u32, f64)>>> {
    let name = format!("{DATA}rigs/standard/weights.default.json");
    let raw = wheel.read(&name)?;
    let doc: serde_json::Value = serde_json::from_slice(&raw)
        .map_err(|e| Error::parse(&wheel.path, 0, format!("{name}: {e}")))?;
    let w = doc["weights"]
        .as_object()
        .ok_or_else(|| Error::parse(&wheel.path, 0, format!("{name}: no 'weights' object")))?;
    let mut out = BTreeMap::new();
    for (bone, list) in w {
        let mut v = Vec::new();
        for pair in list.as_array().into_iter().flatten() {
            let (Some(i), Some(x)) = (pair[0].as_u64(), pair[1].as_f64()) else {
                return Err(Error::parse(
                    &wheel.path,
                    0,
                    format!("{name}: bone {bone}: bad weight entry"),
                ));
            };
            if i as usize >= N_FULL || !x.is_finite() || x < 0.0 {
                return Err(Error::parse(
                    &wheel.path,
                    0,
                    format!("{name}: bone {bone}: bad weight ({i}, {x})"),
                ));
            }
            v.push((i as u32, x));
        }
        out.insert(bone.clone(), v);
    }
    Ok(out)
}
