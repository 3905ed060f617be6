//! The model file: one `.npz` readable by `numpy.load`.
//!
//! | member | shape | dtype | meaning |
//! |---|---|---|---|
//! | `mean` | (N, 3) | f4 | mean shape, rest posture, mm |
//! | `basis` | (D, 3N) | f4 | unit eigenvectors, row d = component d, xyz interleaved per vertex |
//! | `eigenvalues` | (D,) | f8 | variances, mm² |
//! | `faces` | (F, 3) | i8 | 0-based triangles, counter-clockwise from outside |
//! | `skin_joints` | (N, K) | i8 | joint index per influence (-1 = unused slot) |
//! | `skin_weights` | (N, K) | f4 | weight per influence (rows sum to 1) |
//! | `joint_names` | (J,) | U | joint names |
//! | `joint_parents` | (J,) | i8 | parent index, -1 for the root |
//! | `joint_axes` | (J, 3) | f8 | unit rotation axis (zeros for the root) |
//! | `joint_positions` | (J, 3) | f8 | rest positions on the mean, mm |
//! | `landmark_names` | (L,) | U | landmark names (CAESAR names where they exist) |
//! | `landmark_vertices` | (L,) | i8 | 0-based template vertex per landmark |
//! | `regions` | (N,) | u1 | 0 body, 1 head, 2 hands, 3 feet |
//! | `joint_regressor_joint`, `_vertex`, `_weight` | (M,) | i8, i8, f8 | optional learned joint regressor: joint j = sum of weight * vertex over its entries (+ `joint_regressor_offset` (J, 3) f8, mm); absent: the min-weight rule |
//! | `meta.json` | | JSON | format, version, units, axes, source, licence, notes |

use super::skeleton::{Joint, Skeleton, SkinWeights};
use super::sscape::{ModelInfo, Region, SScape, SScapeParts};
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::io::npy::{NpyArray, NpyData, Npz};
use std::path::Path;

/// The `format` value in `meta.json`.
pub const FORMAT: &str = "bodyfit-sscape";
/// The file format version written.
pub const VERSION: u32 = 1;

#[derive(serde::Serialize, serde::Deserialize)]
struct Meta {
    format: String,
    version: u32,
    units: String,
    axes: String,
    basis_layout: String,
    #[serde(flatten)]
    info: ModelInfo,
}

/// Encode a model as an in-memory `.npz` archive.
pub fn to_npz(m: &SScape) -> Result<Npz> {
    let n = m.n_vertices();
    let d = m.n_components();
    let nj = m.n_joints();
    let mut z = Npz::default();
    z.insert(
        "mean",
        NpyArray::f32(&[n, 3], m.mean.iter().map(|&x| x as f32).collect()),
    );
    let mut basis = vec![0f32; d * 3 * n];
    for r in 0..3 * n {
        for k in 0..d {
            basis[k * 3 * n + r] = m.basis[k * 3 * n + r];
        }
    }
    z.insert("basis", NpyArray::f32(&[d, 3 * n], basis));
    z.insert("eigenvalues", NpyArray::f64(&[d], m.eigenvalues.clone()));
    z.insert(
        "faces",
        NpyArray::i64(
            &[m.faces.len(), 3],
            m.faces.iter().flatten().map(|&v| v as i64).collect(),
        ),
    );
    let kmax = m.weights.max_influences().max(1);
    let mut sj = vec![-1i64; n * kmax];
    let mut sw = vec![0f32; n * kmax];
    for i in 0..n {
        for (s, (j, w)) in m.weights.of(i).enumerate() {
            sj[i * kmax + s] = j as i64;
            sw[i * kmax + s] = w as f32;
        }
    }
    z.insert("skin_joints", NpyArray::i64(&[n, kmax], sj));
    z.insert("skin_weights", NpyArray::f32(&[n, kmax], sw));
    let js = &m.skeleton.joints;
    z.insert(
        "joint_names",
        NpyArray::strings(js.iter().map(|j| j.name.clone()).collect()),
    );
    z.insert(
        "joint_parents",
        NpyArray::i64(
            &[nj],
            js.iter()
                .map(|j| j.parent.map(|p| p as i64).unwrap_or(-1))
                .collect(),
        ),
    );
    z.insert(
        "joint_axes",
        NpyArray::f64(
            &[nj, 3],
            js.iter().flat_map(|j| j.axis.iter().copied()).collect(),
        ),
    );
    z.insert(
        "joint_positions",
        NpyArray::f64(
            &[nj, 3],
            js.iter().flat_map(|j| j.rest.iter().copied()).collect(),
        ),
    );
    z.insert(
        "landmark_names",
        NpyArray::strings(m.landmarks.iter().map(|l| l.0.clone()).collect()),
    );
    z.insert(
        "landmark_vertices",
        NpyArray::i64(
            &[m.landmarks.len()],
            m.landmarks.iter().map(|l| l.1 as i64).collect(),
        ),
    );
    z.insert(
        "regions",
        NpyArray::u8(&[n], m.regions.iter().map(|&r| r as u8).collect()),
    );
    if m.regressor_learned {
        let r = &m.regressor;
        let mut jj = Vec::new();
        let mut vv = Vec::new();
        let mut ww = Vec::new();
        for (j, row) in r.rows.iter().enumerate() {
            for &(v, w) in row {
                jj.push(j as i64);
                vv.push(v as i64);
                ww.push(w);
            }
        }
        z.insert("joint_regressor_joint", NpyArray::i64(&[jj.len()], jj));
        z.insert("joint_regressor_vertex", NpyArray::i64(&[vv.len()], vv));
        z.insert("joint_regressor_weight", NpyArray::f64(&[ww.len()], ww));
        z.insert(
            "joint_regressor_offset",
            NpyArray::f64(
                &[nj, 3],
                r.offsets.iter().flat_map(|o| o.iter().copied()).collect(),
            ),
        );
    }
    let meta = Meta {
        format: FORMAT.into(),
        version: VERSION,
        units: "mm".into(),
        axes: "z up, x the body's left, the body faces -y".into(),
        basis_layout:
            "basis[d, 3*i + c]: component d, vertex i, coordinate c (x, y, z); unit vectors; \
                       shape = mean + sum_d phi_d * basis[d] with phi in mm"
                .into(),
        info: m.info.clone(),
    };
    z.files.insert(
        "meta.json".into(),
        serde_json::to_vec_pretty(&meta).map_err(|e| Error::invalid(e.to_string()))?,
    );
    Ok(z)
}

/// Write a model to `path` (`.npz`) atomically.
pub fn write_model(path: &Path, m: &SScape) -> Result<()> {
    to_npz(m)?.write(path)
}

/// The members a model file is read from; any others are skipped unread.
pub const MODEL_MEMBERS: [&str; 18] = [
    "meta.json",
    "mean.npy",
    "eigenvalues.npy",
    "basis.npy",
    "faces.npy",
    "regions.npy",
    "joint_parents.npy",
    "joint_names.npy",
    "joint_axes.npy",
    "joint_positions.npy",
    "joint_regressor_joint.npy",
    "joint_regressor_vertex.npy",
    "joint_regressor_weight.npy",
    "joint_regressor_offset.npy",
    "skin_joints.npy",
    "skin_weights.npy",
    "landmark_names.npy",
    "landmark_vertices.npy",
];

/// How a built-in model is named wherever a model path goes: `builtin:broad`.
pub const BUILTIN_PREFIX: &str = "builtin:";

/// The models compiled into the binary (the committed `fixtures/models` files), so that an
/// installed `bodyfit` reconstructs from any directory: `(name, model file bytes)`.
pub const BUILTIN_MODELS: [(&str, &[u8]); 2] = [
    ("broad", include_bytes!("../../fixtures/models/broad.npz")),
    ("narrow", include_bytes!("../../fixtures/models/narrow.npz")),
];

/// The default model of the fitting commands: the broad space, built in.
pub const DEFAULT_MODEL: &str = "builtin:broad";
/// The default registration template and first bootstrap model: the narrow space, built in.
pub const DEFAULT_TEMPLATE: &str = "builtin:narrow";

/// The name of a built-in model path (`builtin:broad` -> `broad`), or None for a file path.
pub fn builtin_name(path: &Path) -> Option<&str> {
    path.to_str()?.strip_prefix(BUILTIN_PREFIX)
}

/// Whether `path` names a model: a built-in one or an `.npz` file.
pub fn is_model_path(path: &Path) -> bool {
    builtin_name(path).is_some()
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
}

/// Read a model: a file (its [`MODEL_MEMBERS`]) or a built-in model (`builtin:NAME`).
pub fn read_model(path: &Path) -> Result<SScape> {
    let keep = |n: &str| MODEL_MEMBERS.contains(&n);
    let z = match builtin_name(path) {
        Some(name) => {
            let bytes = BUILTIN_MODELS
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, b)| *b)
                .ok_or_else(|| {
                    let names: Vec<String> = BUILTIN_MODELS
                        .iter()
                        .map(|(n, _)| format!("{BUILTIN_PREFIX}{n}"))
                        .collect();
                    Error::invalid(format!(
                        "{}: no such built-in model (there are {})",
                        path.display(),
                        names.join(", ")
                    ))
                })?;
            Npz::from_reader_keeping(path, std::io::Cursor::new(bytes), keep)?
        }
        None => Npz::read_keeping(path, keep)?,
    };
    from_npz(path, &z)
}

fn floats(
    path: &Path,
    z: &Npz,
    name: &str,
    shape: &[Option<usize>],
) -> Result<(Vec<usize>, Vec<f64>)> {
    let a = z.get(path, name)?;
    check_shape(path, name, a, shape)?;
    let v = a
        .to_f64()
        .ok_or_else(|| Error::parse(path, 0, format!("{name}: expected numbers, found strings")))?;
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::parse(
            path,
            0,
            format!("{name}: non-finite value {x}"),
        ));
    }
    Ok((a.shape.clone(), v))
}

fn ints(
    path: &Path,
    z: &Npz,
    name: &str,
    shape: &[Option<usize>],
) -> Result<(Vec<usize>, Vec<i64>)> {
    let a = z.get(path, name)?;
    check_shape(path, name, a, shape)?;
    let v = a
        .to_i64()
        .ok_or_else(|| Error::parse(path, 0, format!("{name}: expected integers")))?;
    Ok((a.shape.clone(), v))
}

fn strings(path: &Path, z: &Npz, name: &str, len: usize) -> Result<Vec<String>> {
    let a = z.get(path, name)?;
    match &a.data {
        NpyData::Str(s) if s.len() == len && a.shape.len() == 1 => Ok(s.clone()),
        NpyData::Str(s) => Err(Error::parse(
            path,
            0,
            format!("{name}: {} strings, expected {len}", s.len()),
        )),
        _ => Err(Error::parse(
            path,
            0,
            format!("{name}: expected a string array"),
        )),
    }
}

fn check_shape(path: &Path, name: &str, a: &NpyArray, shape: &[Option<usize>]) -> Result<()> {
    let ok = a.shape.len() == shape.len()
        && a.shape
            .iter()
            .zip(shape)
            .all(|(&s, e)| e.is_none_or(|e| e == s));
    if ok {
        Ok(())
    } else {
        let want: Vec<String> = shape
            .iter()
            .map(|e| e.map(|x| x.to_string()).unwrap_or("_".into()))
            .collect();
        Err(Error::parse(
            path,
            0,
            format!(
                "{name}: shape {:?}, expected ({})",
                a.shape,
                want.join(", ")
            ),
        ))
    }
}

/// Decode a model from an `.npz` archive; `path` names it in errors.
pub fn from_npz(path: &Path, z: &Npz) -> Result<SScape> {
    let meta = read_meta(path, z)?;
    let (ms, mean) = floats(path, z, "mean", &[None, Some(3)])?;
    let n = ms[0];
    let (es, eigenvalues) = floats(path, z, "eigenvalues", &[None])?;
    let d = es[0];
    let (_, basis_t) = floats(path, z, "basis", &[Some(d), Some(3 * n)])?;
    let mut basis = vec![0f32; 3 * n * d];
    for k in 0..d {
        for r in 0..3 * n {
            basis[k * 3 * n + r] = basis_t[k * 3 * n + r] as f32;
        }
    }
    let faces = read_faces(path, z, n)?;
    let skeleton = read_skeleton(path, z)?;
    let nj = skeleton.len();
    let weights = read_weights(path, z, n, nj)?;
    let landmarks = read_landmarks(path, z, n)?;
    let (_, rv) = ints(path, z, "regions", &[Some(n)])?;
    let regions = rv
        .iter()
        .map(|&c| u8::try_from(c).ok().and_then(Region::from_code))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| Error::parse(path, 0, "regions: unknown region code"))?;
    let regressor = read_regressor(path, z, n, nj)?;
    SScape::new(SScapeParts {
        mean,
        basis,
        eigenvalues,
        faces,
        skeleton,
        weights,
        landmarks,
        regions,
        info: meta.info,
        regressor,
    })
    .map_err(|e| Error::parse(path, 0, e.to_string()))
}

/// `meta.json`: this format, a version this bodyfit reads, mm.
fn read_meta(path: &Path, z: &Npz) -> Result<Meta> {
    let meta_bytes = z.files.get("meta.json").ok_or_else(|| {
        Error::parse(path, 0, "missing member 'meta.json' (not a bodyfit model?)")
    })?;
    let meta: Meta = serde_json::from_slice(meta_bytes)
        .map_err(|e| Error::parse(path, 0, format!("meta.json: {e}")))?;
    if meta.format != FORMAT {
        return Err(Error::parse(
            path,
            0,
            format!("meta.json: format {:?}, expected {FORMAT:?}", meta.format),
        ));
    }
    if meta.version > VERSION {
        return Err(Error::parse(
            path,
            0,
            format!(
                "model file version {} is newer than this bodyfit ({VERSION})",
                meta.version
            ),
        ));
    }
    if meta.units != "mm" {
        return Err(Error::parse(
            path,
            0,
            format!("model units {:?}, expected \"mm\"", meta.units),
        ));
    }
    Ok(meta)
}

/// `faces` (F x 3), each vertex below `n`.
fn read_faces(path: &Path, z: &Npz, n: usize) -> Result<Vec<[u32; 3]>> {
    let (fs, fv) = ints(path, z, "faces", &[None, Some(3)])?;
    let mut faces = Vec::with_capacity(fs[0]);
    for (f, t) in fv.chunks_exact(3).enumerate() {
        if t.iter().any(|&v| v < 0 || v as usize >= n) {
            return Err(Error::parse(
                path,
                0,
                format!("faces: face {f} {t:?} refers to a vertex outside 0..{n}"),
            ));
        }
        faces.push([t[0] as u32, t[1] as u32, t[2] as u32]);
    }
    Ok(faces)
}

/// The skeleton: `joint_parents` (-1: the root), `joint_names`, `joint_axes`,
/// `joint_positions`.
fn read_skeleton(path: &Path, z: &Npz) -> Result<Skeleton> {
    let (ps, parents) = ints(path, z, "joint_parents", &[None])?;
    let nj = ps[0];
    let names = strings(path, z, "joint_names", nj)?;
    let (_, axes) = floats(path, z, "joint_axes", &[Some(nj), Some(3)])?;
    let (_, pos) = floats(path, z, "joint_positions", &[Some(nj), Some(3)])?;
    let mut joints = Vec::with_capacity(nj);
    for j in 0..nj {
        let parent = match parents[j] {
            -1 => None,
            p if p >= 0 && (p as usize) < nj => Some(p as usize),
            p => {
                return Err(Error::parse(
                    path,
                    0,
                    format!("joint_parents: joint {j} has unknown parent {p}"),
                ))
            }
        };
        joints.push(Joint {
            name: names[j].clone(),
            parent,
            axis: Vec3::new(axes[3 * j], axes[3 * j + 1], axes[3 * j + 2]),
            rest: Vec3::new(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2]),
        });
    }
    Skeleton::new(joints).map_err(|e| Error::parse(path, 0, e.to_string()))
}

/// The skinning weights: `skin_joints` (N x K, -1: an unused slot) and `skin_weights`.
fn read_weights(path: &Path, z: &Npz, n: usize, nj: usize) -> Result<SkinWeights> {
    let (ss, sj) = ints(path, z, "skin_joints", &[Some(n), None])?;
    let kmax = ss[1];
    let (_, sw) = floats(path, z, "skin_weights", &[Some(n), Some(kmax)])?;
    let mut lists = Vec::with_capacity(n);
    for i in 0..n {
        let mut l = Vec::new();
        for s in 0..kmax {
            let j = sj[i * kmax + s];
            if j < 0 {
                continue;
            }
            if j as usize >= nj {
                return Err(Error::parse(
                    path,
                    0,
                    format!("skin_joints: vertex {i} names unknown joint {j}"),
                ));
            }
            l.push((j as u32, sw[i * kmax + s]));
        }
        lists.push(l);
    }
    SkinWeights::from_lists(&lists, nj).map_err(|e| Error::parse(path, 0, e.to_string()))
}

/// The landmarks: `landmark_names` and `landmark_vertices` (below `n`).
fn read_landmarks(path: &Path, z: &Npz, n: usize) -> Result<Vec<(String, u32)>> {
    let (ls, lv) = ints(path, z, "landmark_vertices", &[None])?;
    let lnames = strings(path, z, "landmark_names", ls[0])?;
    let mut landmarks = Vec::with_capacity(ls[0]);
    for (name, &v) in lnames.into_iter().zip(&lv) {
        if v < 0 || v as usize >= n {
            return Err(Error::parse(
                path,
                0,
                format!("landmark {name}: vertex {v} outside 0..{n}"),
            ));
        }
        landmarks.push((name, v as u32));
    }
    Ok(landmarks)
}

/// The learned joint regressor, when the file has one (`joint_regressor_*`).
fn read_regressor(
    path: &Path,
    z: &Npz,
    n: usize,
    nj: usize,
) -> Result<Option<crate::model::skeleton::JointRegressor>> {
    if !z.arrays.contains_key("joint_regressor_weight") {
        return Ok(None);
    }
    let (rs, rj) = ints(path, z, "joint_regressor_joint", &[None])?;
    let (_, rv) = ints(path, z, "joint_regressor_vertex", &[Some(rs[0])])?;
    let (_, rw) = floats(path, z, "joint_regressor_weight", &[Some(rs[0])])?;
    let (_, ro) = floats(path, z, "joint_regressor_offset", &[Some(nj), Some(3)])?;
    let mut rows = vec![Vec::new(); nj];
    for ((&j, &v), &w) in rj.iter().zip(&rv).zip(&rw) {
        if j < 0 || j as usize >= nj || v < 0 || v as usize >= n {
            return Err(Error::parse(
                path,
                0,
                format!("joint regressor: entry ({j}, {v}) outside {nj} joints x {n} vertices"),
            ));
        }
        rows[j as usize].push((v as u32, w));
    }
    let offsets = ro
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    Ok(Some(crate::model::skeleton::JointRegressor {
        rows,
        offsets,
    }))
}
