//! Import of the paper authors' published model directory ("humanshape" release):
//! `model.dat` (template, skinning weights, skeleton) plus `meanShape.mat`, `evectors.mat`
//! and `evalues.mat` (MATLAB level 5). See `docs/formats.md` for the layouts.
//!
//! Without `evectors.mat`/`evalues.mat` the result is a pose-only model (0 components).

use super::skeleton::{Joint, Skeleton, SkinWeights};
use super::sscape::{ModelInfo, Region, SScape, SScapeParts};
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::io::mat5;
use std::path::Path;

/// The contents of a `model.dat`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDat {
    /// Template vertices (N, mm).
    pub vertices: Vec<Vec3>,
    /// Per vertex `(joint index 0-based, weight)`, zero weights dropped.
    pub weights: Vec<Vec<(u32, f64)>>,
    /// Triangles (0-based).
    pub faces: Vec<[u32; 3]>,
    /// Joints in file order: `(axis, position mm, parent index 0-based or None)`.
    pub joints: Vec<(Vec3, Vec3, Option<usize>)>,
}

/// The release's joint names for its 25-joint skeleton, by joint id - 1.
pub const RELEASE_JOINT_NAMES: [&str; 25] = [
    "root",
    "left_hip_x",
    "left_hip_y",
    "left_knee",
    "left_ankle",
    "right_hip_x",
    "right_hip_y",
    "right_knee",
    "right_ankle",
    "torso_x",
    "torso_z",
    "neck",
    "left_shoulder_x",
    "left_shoulder_y",
    "left_shoulder_z",
    "left_elbow",
    "left_wrist",
    "right_shoulder_x",
    "right_shoulder_y",
    "right_shoulder_z",
    "right_elbow",
    "right_wrist",
    "right_hip_z",
    "left_hip_z",
    "torso_y",
];

/// Largest counts accepted in a `model.dat` header.
const MAX_DAT_VERTICES: usize = 10_000_000;

/// Parse a `model.dat` file.
pub fn read_model_dat(path: &Path) -> Result<ModelDat> {
    let data = crate::io::atomic::read_limited(path, 1 << 30)?;
    let text =
        std::str::from_utf8(&data).map_err(|_| Error::parse(path, 0, "model.dat is not text"))?;
    parse_model_dat(path, text)
}

/// The non-empty lines of `model.dat`, each read as numbers.
struct DatLines<'a, I: Iterator<Item = (usize, &'a str)>> {
    path: &'a Path,
    lines: I,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> DatLines<'a, I> {
    /// The next line's numbers and its 1-based line number; `what` names it in errors.
    fn next(&mut self, what: &str) -> Result<(usize, Vec<f64>)> {
        let path = self.path;
        let (i, l) = self.lines.next().ok_or_else(|| {
            Error::parse(
                path,
                0,
                format!("file ends early: expected {what} (counts in the header too large?)"),
            )
        })?;
        let nums = l
            .split_whitespace()
            .map(|t| {
                t.parse::<f64>().map_err(|_| {
                    Error::parse(
                        path,
                        i + 1,
                        format!("{what}: expected a number, found {t:?}"),
                    )
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        if let Some(x) = nums.iter().find(|x| !x.is_finite()) {
            return Err(Error::parse(
                path,
                i + 1,
                format!("{what}: non-finite value {x}"),
            ));
        }
        Ok((i + 1, nums))
    }
}

/// Parse `model.dat` text; `path` is used in errors.
pub fn parse_model_dat(path: &Path, text: &str) -> Result<ModelDat> {
    let mut lines = DatLines {
        path,
        lines: text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty()),
    };
    let (hl, h) = lines.next("the header 'nVertices nTriangles nJoints maxInfluences'")?;
    let as_count = |x: f64| {
        (x >= 0.0 && x.fract() == 0.0 && x <= MAX_DAT_VERTICES as f64).then_some(x as usize)
    };
    let counts: Option<Vec<usize>> = h.iter().map(|&x| as_count(x)).collect();
    let counts = match counts {
        Some(c) if c.len() == 4 && c[0] > 0 && c[2] > 0 && c[3] > 0 => c,
        _ => {
            return Err(Error::parse(
                path,
                hl,
                format!("bad header {h:?}: expected four counts 'nVertices nTriangles nJoints maxInfluences' (e.g. 6449 12894 25 5)"),
            ))
        }
    };
    let (nv, nt, nj, k) = (counts[0], counts[1], counts[2], counts[3]);
    let mut vertices = Vec::with_capacity(nv.min(1 << 20));
    let mut weights = Vec::with_capacity(nv.min(1 << 20));
    for v in 0..nv {
        let (l, x) = lines.next(&format!("vertex {v} of {nv}"))?;
        let (p, w) = dat_vertex(path, l, &x, v, k, nj)?;
        vertices.push(p);
        weights.push(w);
    }
    let mut faces = Vec::with_capacity(nt.min(1 << 21));
    for f in 0..nt {
        let (l, x) = lines.next(&format!("triangle {f} of {nt}"))?;
        if x.len() != 3
            || x.iter()
                .any(|&i| i < 0.0 || i.fract() != 0.0 || i >= nv as f64)
        {
            return Err(Error::parse(
                path,
                l,
                format!("triangle {f}: expected 3 vertex indices in 0..{nv}, found {x:?}"),
            ));
        }
        faces.push([x[0] as u32, x[1] as u32, x[2] as u32]);
    }
    let mut joints = vec![(Vec3::zeros(), Vec3::zeros(), None); nj];
    let mut seen = vec![false; nj];
    for j in 0..nj {
        let (l, x) = lines.next(&format!("joint {j} of {nj}"))?;
        let (id, joint) = dat_joint(path, l, &x, nj)?;
        if seen[id] {
            return Err(Error::parse(
                path,
                l,
                format!("joint id {} appears twice", id + 1),
            ));
        }
        seen[id] = true;
        joints[id] = joint;
    }
    Ok(ModelDat {
        vertices,
        weights,
        faces,
        joints,
    })
}

/// A vertex line `x y z j1 w1 .. jk wk` (line `l`, vertex `v`): its position and weights
/// (0-based joints; zero weights skipped).
fn dat_vertex(
    path: &Path,
    l: usize,
    x: &[f64],
    v: usize,
    k: usize,
    nj: usize,
) -> Result<(Vec3, Vec<(u32, f64)>)> {
    if x.len() != 3 + 2 * k {
        return Err(Error::parse(
            path,
            l,
            format!("vertex {v}: {} values, expected 3 + 2 x {k}", x.len()),
        ));
    }
    let mut w = Vec::new();
    for s in 0..k {
        let (id, wt) = (x[3 + 2 * s], x[4 + 2 * s]);
        if wt == 0.0 {
            continue;
        }
        if id.fract() != 0.0 || id < 1.0 || id > nj as f64 {
            return Err(Error::parse(
                path,
                l,
                format!("vertex {v}: unknown joint id {id} (joints are 1..={nj})"),
            ));
        }
        w.push((id as u32 - 1, wt));
    }
    Ok((Vec3::new(x[0], x[1], x[2]), w))
}

/// A joint line `id ax ay az px py pz parent` (line `l`; 1-based ids, parent 0: the root):
/// its 0-based id and (axis, position, parent).
#[allow(clippy::type_complexity)]
fn dat_joint(
    path: &Path,
    l: usize,
    x: &[f64],
    nj: usize,
) -> Result<(usize, (Vec3, Vec3, Option<usize>))> {
    if x.len() != 8 {
        return Err(Error::parse(
            path,
            l,
            format!(
                "joint line has {} values, expected 'id ax ay az px py pz parent'",
                x.len()
            ),
        ));
    }
    let id = x[0];
    if id.fract() != 0.0 || id < 1.0 || id > nj as f64 {
        return Err(Error::parse(
            path,
            l,
            format!("unknown joint id {id} (joints are 1..={nj})"),
        ));
    }
    let id = id as usize - 1;
    let parent = x[7];
    let parent = if parent == 0.0 {
        None
    } else if parent.fract() == 0.0
        && parent >= 1.0
        && parent <= nj as f64
        && parent as usize - 1 != id
    {
        Some(parent as usize - 1)
    } else {
        return Err(Error::parse(
            path,
            l,
            format!("joint {}: unknown parent id {parent}", id + 1),
        ));
    };
    Ok((
        id,
        (
            Vec3::new(x[1], x[2], x[3]),
            Vec3::new(x[4], x[5], x[6]),
            parent,
        ),
    ))
}

/// Import a release model directory `dir` as an S-SCAPE model.
pub fn import_humanshape(dir: &Path) -> Result<SScape> {
    let dat_path = dir.join("model.dat");
    let dat = read_model_dat(&dat_path)?;
    let n = dat.vertices.len();
    let nj = dat.joints.len();
    let mean = read_release_mean(dir, &dat)?;
    let (basis, eigenvalues) = read_release_basis(dir, n)?;
    let names: Vec<String> = (0..nj)
        .map(|j| {
            if nj == 25 {
                RELEASE_JOINT_NAMES[j].to_string()
            } else {
                format!("joint_{}", j + 1)
            }
        })
        .collect();
    let joints = dat
        .joints
        .iter()
        .zip(&names)
        .map(|(&(axis, pos, parent), name)| Joint {
            name: name.clone(),
            parent,
            axis,
            rest: pos,
        })
        .collect();
    let skeleton = Skeleton::new(joints).map_err(|e| Error::parse(&dat_path, 0, e.to_string()))?;
    let weights = SkinWeights::from_lists(&dat.weights, nj)
        .map_err(|e| Error::parse(&dat_path, 0, e.to_string()))?;
    let regions = (0..n)
        .map(|i| {
            if nj != 25 {
                return Region::Body;
            }
            match RELEASE_JOINT_NAMES[weights.dominant(i)] {
                "neck" => Region::Head,
                "left_wrist" | "right_wrist" => Region::Hands,
                "left_ankle" | "right_ankle" => Region::Feet,
                _ => Region::Body,
            }
        })
        .collect();
    let landmarks = read_release_landmarks(dir, n)?;
    SScape::new(SScapeParts {
        mean,
        basis,
        eigenvalues,
        faces: dat.faces,
        skeleton,
        weights,
        landmarks,
        regions,
        info: ModelInfo {
            source: format!(
                "imported from the humanshape release directory {}",
                dir.display()
            ),
            licence: "as the source model's licence".into(),
            notes: String::new(),
        },
        regressor: None,
    })
}

/// The mean shape: `meanShape.mat` (`points`, N x 3, mm) if present, else model.dat's
/// vertices.
fn read_release_mean(dir: &Path, dat: &ModelDat) -> Result<Vec<f64>> {
    let n = dat.vertices.len();
    let mean_path = dir.join("meanShape.mat");
    let mean: Vec<f64> = if mean_path.exists() {
        let a = mat5::read_mat_var(&mean_path, "points")?;
        if a.dims.len() != 2 || a.dims[0] != n || a.dims[1] != 3 {
            return Err(Error::parse(
                &mean_path,
                0,
                format!(
                    "points is {:?}, expected {n} x 3 (model.dat has {n} vertices)",
                    a.dims
                ),
            ));
        }
        (0..n)
            .flat_map(|i| (0..3).map(move |c| (i, c)))
            .map(|(i, c)| a.at(i, c))
            .collect()
    } else {
        dat.vertices
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect()
    };
    if let Some(x) = mean.iter().find(|x| !x.is_finite()) {
        return Err(Error::parse(
            &mean_path,
            0,
            format!("points: non-finite value {x}"),
        ));
    }
    Ok(mean)
}

/// The shape space: `evectors.mat` (D x 3N, each row all x, then all y, then all z) and
/// `evalues.mat` (D variances, mm²), together or neither (a pose-only model). Returns the
/// basis vertex-major (f32, D x 3N) and the eigenvalues.
fn read_release_basis(dir: &Path, n: usize) -> Result<(Vec<f32>, Vec<f64>)> {
    let ev_path = dir.join("evectors.mat");
    let el_path = dir.join("evalues.mat");
    match (ev_path.exists(), el_path.exists()) {
        (false, false) => Ok((Vec::new(), Vec::new())),
        (true, false) | (false, true) => {
            let missing = if ev_path.exists() { &el_path } else { &ev_path };
            Err(Error::parse(
                missing,
                0,
                "missing: evectors.mat and evalues.mat go together",
            ))
        }
        (true, true) => {
            let ev = mat5::read_mat_var(&ev_path, "evectors")?;
            let el = mat5::read_mat_var(&el_path, "evalues")?;
            let d = el.data.len();
            if ev.dims.len() != 2 || ev.dims[0] != d || ev.dims[1] != 3 * n {
                return Err(Error::parse(
                    &ev_path,
                    0,
                    format!(
                        "evectors is {:?}, expected {d} x {} (components x 3·vertices)",
                        ev.dims,
                        3 * n
                    ),
                ));
            }
            if let Some(x) = ev.data.iter().chain(&el.data).find(|x| !x.is_finite()) {
                return Err(Error::parse(&ev_path, 0, format!("non-finite value {x}")));
            }
            // Row k of evectors: all x, then all y, then all z. To vertex-major 3N x D.
            let mut basis = vec![0f32; 3 * n * d];
            for k in 0..d {
                for c in 0..3 {
                    for i in 0..n {
                        basis[k * 3 * n + 3 * i + c] = ev.at(k, c * n + i) as f32;
                    }
                }
            }
            Ok((basis, el.data))
        }
    }
}

/// `landmarksIdxs73.mat` (73 1-based vertex indices, NaN for missing) if present, with the
/// CAESAR names in their standard order.
fn read_release_landmarks(dir: &Path, n: usize) -> Result<Vec<(String, u32)>> {
    let p = dir.join("landmarksIdxs73.mat");
    if !p.exists() {
        return Ok(Vec::new());
    }
    let a = mat5::read_mat_var(&p, "landmarksIdxs")?;
    let names = crate::landmarks::CAESAR_NAMES;
    if a.data.len() != names.len() {
        return Err(Error::parse(
            &p,
            0,
            format!(
                "landmarksIdxs has {} entries, expected {}",
                a.data.len(),
                names.len()
            ),
        ));
    }
    let mut out = Vec::new();
    for (name, &x) in names.iter().zip(&a.data) {
        if x.is_nan() {
            continue;
        }
        if x.fract() != 0.0 || x < 1.0 || x > n as f64 {
            return Err(Error::parse(
                &p,
                0,
                format!("landmark {name}: index {x} outside 1..={n}"),
            ));
        }
        out.push((name.to_string(), x as u32 - 1));
    }
    Ok(out)
}

/// Write a model in the release's layout into `dir`: `model.dat`, `meanShape.mat` and, when
/// it has components, `evectors.mat` and `evalues.mat` (compressed level 5, as `save -v7`).
/// Joint ids are joint index + 1.
pub fn export_humanshape(m: &SScape, dir: &Path) -> Result<()> {
    use std::fmt::Write;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let n = m.n_vertices();
    let k = m.weights.max_influences().max(1);
    let mut s = String::new();
    writeln!(s, "{} {} {} {}", n, m.faces.len(), m.n_joints(), k).ok();
    for i in 0..n {
        write!(
            s,
            "{} {} {}",
            m.mean[3 * i],
            m.mean[3 * i + 1],
            m.mean[3 * i + 2]
        )
        .ok();
        let mut c = 0;
        for (j, w) in m.weights.of(i) {
            write!(s, " {} {}", j + 1, w).ok();
            c += 1;
        }
        for _ in c..k {
            s.push_str(" 1 0");
        }
        s.push('\n');
    }
    for t in &m.faces {
        writeln!(s, "{} {} {}", t[0], t[1], t[2]).ok();
    }
    for (j, jt) in m.skeleton.joints.iter().enumerate() {
        let p = jt.parent.map(|p| p + 1).unwrap_or(0);
        writeln!(
            s,
            "{} {} {} {} {} {} {} {}",
            j + 1,
            jt.axis.x,
            jt.axis.y,
            jt.axis.z,
            jt.rest.x,
            jt.rest.y,
            jt.rest.z,
            p
        )
        .ok();
    }
    crate::io::atomic::write_bytes_atomic(&dir.join("model.dat"), s.as_bytes())?;
    let mut pts = vec![0.0; 3 * n];
    for i in 0..n {
        for c in 0..3 {
            pts[c * n + i] = m.mean[3 * i + c];
        }
    }
    crate::io::atomic::write_bytes_atomic(
        &dir.join("meanShape.mat"),
        &mat5::encode_mat(&[("points", n, 3, &pts)], true),
    )?;
    let d = m.n_components();
    if d > 0 {
        // evectors: d x 3n, row k = [all x, all y, all z]; column-major storage.
        let mut ev = vec![0.0; d * 3 * n];
        for kk in 0..d {
            for c in 0..3 {
                for i in 0..n {
                    let col = c * n + i;
                    ev[col * d + kk] = f64::from(m.basis[kk * 3 * n + 3 * i + c]);
                }
            }
        }
        crate::io::atomic::write_bytes_atomic(
            &dir.join("evectors.mat"),
            &mat5::encode_mat(&[("evectors", d, 3 * n, &ev)], true),
        )?;
        crate::io::atomic::write_bytes_atomic(
            &dir.join("evalues.mat"),
            &mat5::encode_mat(&[("evalues", 1, d, &m.eigenvalues)], true),
        )?;
    }
    Ok(())
}

/// Parent of each joint of the release's 25-joint skeleton (by joint index = id - 1).
pub const RELEASE_PARENTS: [Option<usize>; 25] = [
    None,
    Some(0),
    Some(1),
    Some(23),
    Some(3),
    Some(0),
    Some(5),
    Some(22),
    Some(7),
    Some(0),
    Some(24),
    Some(10),
    Some(10),
    Some(12),
    Some(13),
    Some(14),
    Some(15),
    Some(10),
    Some(17),
    Some(18),
    Some(19),
    Some(20),
    Some(6),
    Some(2),
    Some(9),
];

/// For each joint of the release skeleton, the first joint of its co-located multi-axis
/// chain (hips x-y-z, torso x-y-z, shoulders x-y-z); itself for single-axis joints.
pub const RELEASE_CHAIN_ROOT: [usize; 25] = [
    0, 1, 1, 3, 4, 5, 5, 7, 8, 9, 9, 11, 12, 12, 12, 15, 16, 17, 17, 17, 20, 21, 5, 1, 9,
];

/// The release's 25-joint skeleton with joint centres `joints` (mm, model frame): hips,
/// torso and shoulders as x, y, z chains; knees, ankles and the neck about x; elbows and
/// wrists about the flexion axis (upper arm direction × forward).
pub fn release_skeleton(joints: &[Vec3]) -> Skeleton {
    use crate::geometry::mesh::normalize_or_zero;
    let x = Vec3::new(1.0, 0.0, 0.0);
    let y = Vec3::new(0.0, 1.0, 0.0);
    let z = Vec3::new(0.0, 0.0, 1.0);
    let forward = Vec3::new(0.0, -1.0, 0.0);
    let flex = |shoulder: usize, elbow: usize| {
        let a = normalize_or_zero((joints[elbow] - joints[shoulder]).cross(&forward));
        if a.norm() > 0.5 {
            a
        } else {
            y
        }
    };
    let fl = flex(14, 15);
    let fr = flex(19, 20);
    let axes = [
        Vec3::zeros(),
        x,
        y,
        x,
        x,
        x,
        y,
        x,
        x,
        x,
        z,
        x,
        x,
        y,
        z,
        fl,
        fl,
        x,
        y,
        z,
        fr,
        fr,
        z,
        z,
        y,
    ];
    let js = (0..25)
        .map(|j| Joint {
            name: RELEASE_JOINT_NAMES[j].into(),
            parent: RELEASE_PARENTS[j],
            axis: axes[j],
            rest: joints[j],
        })
        .collect();
    Skeleton::new(js).expect("the release skeleton is a valid tree")
}
