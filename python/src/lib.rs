//! `bodyfit._bodyfit`: the Python extension module (PyO3, numpy). Each function converts
//! numpy arrays and dicts into the library's types, calls the same library operation as the
//! command line (`bodyfit::ops`, `bodyfit::register`), with the GIL released while it runs,
//! and converts the result back. Units: mm, radians; meshes as `(N, 3)` float64 arrays and
//! `(F, 3)` int64 faces. `python/bodyfit/__init__.py` documents the Python API.

use bodyfit::fit::segment::{segment_frame, segment_masked, Segmented};
use bodyfit::geometry::{Mesh, Vec3};
use bodyfit::model::{Pose, SScape};
use bodyfit::ops::reconstruct::PerFrame;
use bodyfit::sensor::camera::Intrinsics;
use bodyfit::sensor::depth::{DepthFrame, Mask};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::Path;

pyo3::create_exception!(
    _bodyfit,
    BodyfitError,
    PyValueError,
    "An error from bodyfit: bad input (the message names the file or argument and the problem) or a fit that cannot be made."
);

/// The report of `reconstruct`: the library's, with its units, the torso sections and the
/// independent fits.
#[derive(serde::Serialize)]
struct PyReport<'a> {
    #[serde(flatten)]
    body: bodyfit::ops::reconstruct::BodyReport,
    units: &'static str,
    torso_sections: &'a bodyfit::measure::TorsoSections,
    independent: PerFrame<bodyfit::fit::engine::FitState>,
}

/// A posed mesh: `(vertices (N, 3) float64, faces (F, 3) int64)`.
type MeshArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

fn err(e: impl std::fmt::Display) -> PyErr {
    BodyfitError::new_err(e.to_string())
}

/// A serde value (a report, a pose) as Python objects (through the json module: dicts,
/// lists, floats).
fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let s = serde_json::to_string(v).map_err(err)?;
    py.import("json")?.call_method1("loads", (s,))
}

fn vertices<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_fn((v.len(), 3), |(i, j)| v[i][j]);
    a.into_pyarray(py)
}

fn faces<'py>(py: Python<'py>, f: &[[u32; 3]]) -> Bound<'py, PyArray2<i64>> {
    let a = Array2::from_shape_fn((f.len(), 3), |(i, j)| f[i][j] as i64);
    a.into_pyarray(py)
}

/// `a` as a numpy array (lists and tuples too), with its dtype's kind and item size; a
/// clear error naming the argument for None and what numpy cannot hold as numbers.
fn as_array<'py>(
    name: &str,
    a: &Bound<'py, PyAny>,
    expected: &str,
) -> PyResult<(Bound<'py, PyAny>, String, usize)> {
    if a.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected {expected}, got None"
        )));
    }
    let np = a.py().import("numpy")?;
    let arr = np.call_method1("asarray", (a,)).map_err(|e| {
        PyTypeError::new_err(format!(
            "{name}: expected {expected}, not convertible ({e})"
        ))
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let size: usize = dtype.getattr("itemsize")?.extract()?;
    Ok((arr, kind, size))
}

/// Points of an `(N, 3)` array (or nested list) of real numbers, any float dtype or an
/// integer one of 16 bits or more, any memory layout.
fn points(name: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec<Vec3>> {
    let (a, kind, size) = as_array(name, a, "an (N, 3) array of numbers")?;
    match kind.as_str() {
        "f" => {}
        "i" | "u" if size >= 2 => {}
        "i" | "u" => {
            return Err(PyTypeError::new_err(format!(
                "{name}: 8-bit integers cannot hold coordinates (mm); pass floats"
            )))
        }
        k => {
            let what = match k {
                "c" => "complex numbers",
                "b" => "booleans",
                _ => "not numbers",
            };
            return Err(PyTypeError::new_err(format!(
                "{name}: expected an (N, 3) array of real numbers, got {what} (dtype kind {k:?})"
            )));
        }
    }
    let a: PyReadonlyArray2<f64> = a
        .call_method1("astype", ("float64",))?
        .extract()
        .map_err(|_| err(format!("{name}: expected an (N, 3) array of numbers")))?;
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(err(format!(
            "{name}: expected shape (N, 3), got {:?}",
            a.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect())
}

fn model_at(path: Option<&str>) -> PyResult<SScape> {
    let p = path.unwrap_or(bodyfit::model::file::DEFAULT_MODEL);
    bodyfit::model::read_model(Path::new(p)).map_err(err)
}

/// A body model (S-SCAPE: PCA shape space and linear blend skinning).
#[pyclass(module = "bodyfit._bodyfit", frozen)]
struct Model {
    model: SScape,
    path: String,
}

impl Model {
    fn shape_of(&self, shape: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
        let s = shape.unwrap_or_default();
        if s.len() > self.model.n_components() {
            return Err(err(format!(
                "shape has {} coefficients, the model {} components",
                s.len(),
                self.model.n_components()
            )));
        }
        if let Some(x) = s.iter().find(|x| !x.is_finite()) {
            return Err(err(format!("shape has a non-finite coefficient {x}")));
        }
        Ok(s)
    }

    /// A pose from a params.json pose dict (`rotation`, `translation`, `angles`, optional
    /// `scale`) or a flat sequence `[rotation(3), translation(3), angles(J-1)]`.
    fn pose_of(&self, pose: Option<&Bound<'_, PyAny>>, scale: Option<f64>) -> PyResult<Pose> {
        let n = self.model.n_pose();
        let mut p = match pose {
            None => self.model.zero_pose(),
            Some(d) if d.is_instance_of::<PyDict>() => {
                let d = d.cast::<PyDict>()?;
                let get = |k: &str| -> PyResult<Vec<f64>> {
                    match d.get_item(k)? {
                        Some(v) => v.extract(),
                        None => Err(err(format!("pose dict lacks '{k}'"))),
                    }
                };
                let mut v = get("rotation")?;
                v.extend(get("translation")?);
                v.extend(get("angles")?);
                if v.len() != n {
                    return Err(err(format!(
                        "pose has {} values (rotation 3, translation 3, angles), the model needs {n}",
                        v.len()
                    )));
                }
                let s = match d.get_item("scale")? {
                    Some(s) => s.extract()?,
                    None => 1.0,
                };
                Pose::from_vec(&v, s).map_err(err)?
            }
            Some(seq) => {
                let v: Vec<f64> = seq
                    .call_method0("__iter__")
                    .and_then(|_| seq.extract())
                    .map_err(|_| {
                        err("pose: expected a dict (params.json) or a sequence of numbers")
                    })?;
                if v.len() != n {
                    return Err(err(format!(
                        "pose has {} values, the model needs {n} (rotation 3, translation 3, {} angles)",
                        v.len(),
                        n - 6
                    )));
                }
                Pose::from_vec(&v, 1.0).map_err(err)?
            }
        };
        if let Some(s) = scale {
            if !(s.is_finite() && s > 0.0) {
                return Err(err(format!("scale must be positive, got {s}")));
            }
            p.scale = s;
        }
        Ok(p)
    }
}

#[pymethods]
impl Model {
    /// Where the model was read from (a file or `builtin:NAME`).
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }
    /// Number of vertices N.
    #[getter]
    fn n_vertices(&self) -> usize {
        self.model.n_vertices()
    }
    /// Number of shape components D.
    #[getter]
    fn n_components(&self) -> usize {
        self.model.n_components()
    }
    /// Number of pose values: rotation 3 + translation 3 + one angle per non-root joint.
    #[getter]
    fn n_pose(&self) -> usize {
        self.model.n_pose()
    }
    /// Joint names, in the model's joint order (the root first among `angles`' owners).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .skeleton
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }
    /// Triangles `(F, 3)` int64, 0-based, counter-clockwise seen from outside.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        faces(py, &self.model.faces)
    }
    /// Shape variances per component (mm²), `(D,)`.
    #[getter]
    fn eigenvalues<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        Array1::from(self.model.eigenvalues.clone()).into_pyarray(py)
    }
    /// Landmarks: name -> 0-based vertex index.
    #[getter]
    fn landmarks(&self) -> std::collections::BTreeMap<String, u32> {
        self.model.landmarks.iter().cloned().collect()
    }

    /// Pose the model: `shape` (K <= D coefficients, mm along unit eigenvectors; default
    /// the mean), `pose` (a params.json pose dict or `[rotation(3), translation(3),
    /// angles]`, radians and mm; default the zero pose), `scale` (overrides the pose's).
    /// Returns `(vertices (N, 3) float64 mm, faces (F, 3) int64)`.
    #[pyo3(signature = (shape=None, pose=None, scale=None))]
    fn pose<'py>(
        &self,
        py: Python<'py>,
        shape: Option<Vec<f64>>,
        pose: Option<&Bound<'py, PyAny>>,
        scale: Option<f64>,
    ) -> PyResult<MeshArrays<'py>> {
        let s = self.shape_of(shape)?;
        let p = self.pose_of(pose, scale)?;
        let v = self.model.posed(&s, &p);
        Ok((vertices(py, &v), faces(py, &self.model.faces)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({:?}: {} vertices, {} components, {} joints)",
            self.path,
            self.model.n_vertices(),
            self.model.n_components(),
            self.model.n_joints()
        )
    }
}

/// Load a model: a `.npz` file, or `builtin:broad` / `builtin:narrow`; default the built-in
/// broad model (the `reconstruct` default).
#[pyfunction]
#[pyo3(signature = (path=None))]
fn load_model(py: Python<'_>, path: Option<String>) -> PyResult<Model> {
    let p = path.unwrap_or_else(|| bodyfit::model::file::DEFAULT_MODEL.to_string());
    let model = py.detach(|| model_at(Some(&p)))?;
    Ok(Model { model, path: p })
}

/// A depth frame from a 2-D numpy array: unsigned 16-bit integers at `depth_scale` units per
/// metre (as a 16-bit PNG holds them), or floats in metres (as an EXR; NaN, 0 = none).
fn frame(name: &str, a: &Bound<'_, PyAny>, depth_scale: f64) -> PyResult<DepthFrame> {
    let (a, kind, _) = as_array(name, a, "a 2-D numpy array (height, width)")?;
    let a = &a;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 {
        return Err(err(format!(
            "{name}: expected a 2-D depth array (height, width), got shape {shape:?}"
        )));
    }
    let (h, w) = (shape[0], shape[1]);
    if h == 0 || w == 0 {
        return Err(err(format!("{name}: the frame is empty ({h} x {w})")));
    }
    let f = match kind.as_str() {
        "u" | "i" => {
            let u: PyReadonlyArray2<u16> = a
                .call_method1("astype", ("uint16",))?
                .extract()
                .map_err(|e| err(format!("{name}: {e}")))?;
            let min: f64 = a.call_method0("min")?.extract()?;
            let max: f64 = a.call_method0("max")?.extract()?;
            if min < 0.0 || max > 65535.0 {
                return Err(err(format!(
                    "{name}: integer depths must lie in 0-65535 (16-bit units), found {min}..{max}"
                )));
            }
            let v: Vec<u16> = u.as_array().iter().copied().collect();
            DepthFrame::from_units(w, h, &v, depth_scale)
        }
        "f" => {
            let m: PyReadonlyArray2<f32> = a.call_method1("astype", ("float32",))?.extract()?;
            let v: Vec<f32> = m.as_array().iter().copied().collect();
            DepthFrame::from_metres(w, h, &v)
        }
        k => {
            return Err(err(format!(
                "{name}: depth arrays are uint16 (units) or float (metres), not dtype kind {k:?}"
            )))
        }
    };
    f.map_err(|e| err(format!("{name}: {e}")))
}

/// A person mask from a 2-D array: booleans, or numbers where the person is non-zero; a
/// float mask's NaN is background (as numpy's own `astype(bool)` would make it person).
fn mask(name: &str, a: &Bound<'_, PyAny>) -> PyResult<Mask> {
    let (a, kind, _) = as_array(name, a, "a 2-D array (height, width)")?;
    let a = if kind == "f" || kind == "c" {
        // NaN != 0 is true: zero the NaN first.
        a.py()
            .import("numpy")?
            .call_method1("nan_to_num", (a, false, 0.0))?
    } else {
        a
    };
    let b: PyReadonlyArray2<bool> = a
        .call_method1("astype", ("bool",))?
        .extract()
        .map_err(|_| err(format!("{name}: expected a 2-D array (height, width)")))?;
    let v = b.as_array();
    Ok(Mask {
        width: v.ncols(),
        height: v.nrows(),
        person: v.iter().copied().collect(),
    })
}

fn intrinsics(k: &Bound<'_, PyAny>, width: usize, height: usize) -> PyResult<Intrinsics> {
    let rows: Vec<Vec<f64>> = k
        .call_method0("tolist")
        .and_then(|l| l.extract())
        .or_else(|_| k.extract())
        .map_err(|_| err("K: expected a 3x3 matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"))?;
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return Err(err(
            "K: expected a 3x3 matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]",
        ));
    }
    let m = [
        [rows[0][0], rows[0][1], rows[0][2]],
        [rows[1][0], rows[1][1], rows[1][2]],
        [rows[2][0], rows[2][1], rows[2][2]],
    ];
    Intrinsics::from_matrix(m, width, height).map_err(|e| err(format!("K: {e}")))
}

fn segment(
    name: &str,
    f: &DepthFrame,
    k: &Intrinsics,
    m: Option<&Mask>,
) -> bodyfit::Result<Segmented> {
    let p = Path::new(name);
    match m {
        Some(m) => segment_masked(p, f, k, m, Path::new(&format!("{name} mask"))),
        None => segment_frame(p, f, k),
    }
}

/// Reconstruct a body from a front and a back depth frame (the command line's
/// `reconstruct`). Returns a dict of numpy arrays and plain values; see the stub file.
#[pyfunction]
#[pyo3(signature = (front, back, K, depth_scale=1000.0, model=None, components=0, fit_components=100, mask_front=None, mask_back=None, up=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn reconstruct<'py>(
    py: Python<'py>,
    front: &Bound<'py, PyAny>,
    back: &Bound<'py, PyAny>,
    K: &Bound<'py, PyAny>,
    depth_scale: f64,
    model: Option<&Bound<'py, PyAny>>,
    components: i64,
    fit_components: i64,
    mask_front: Option<&Bound<'py, PyAny>>,
    mask_back: Option<&Bound<'py, PyAny>>,
    up: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let up = up
        .map(|u| {
            let v: Vec<f64> = u
                .extract()
                .map_err(|_| err("up: expected three numbers (x, y, z in the camera's frame)"))?;
            match v[..] {
                [x, y, z] => Ok(bodyfit::geometry::Vec3::new(x, y, z)),
                _ => Err(err(format!(
                    "up: expected three numbers (x, y, z in the camera's frame), got {}",
                    v.len()
                ))),
            }
        })
        .transpose()?;
    let count = |name: &str, v: i64| -> PyResult<usize> {
        usize::try_from(v).map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: {v}; a number of shape components is 0 or more"
            ))
        })
    };
    let (components, fit_components) = (
        count("components", components)?,
        count("fit_components", fit_components)?,
    );
    let ff = frame("front", front, depth_scale)?;
    let fb = frame("back", back, depth_scale)?;
    if (ff.width, ff.height) != (fb.width, fb.height) {
        return Err(err(format!(
            "front frame is {}x{} but back frame is {}x{}: both must come from one sensor",
            ff.width, ff.height, fb.width, fb.height
        )));
    }
    let k = intrinsics(K, ff.width, ff.height)?;
    let mf = mask_front.map(|m| mask("mask_front", m)).transpose()?;
    let mb = mask_back.map(|m| mask("mask_back", m)).transpose()?;
    // A Model object (used as it is), a path, or None (the built-in broad model).
    let loaded: Option<Py<Model>> = model.and_then(|m| m.extract::<Py<Model>>().ok());
    let read = match (&loaded, model) {
        (Some(_), _) => None,
        (None, Some(m)) => {
            let p: String = m
                .str()?
                .extract()
                .map_err(|_| err("model: expected a Model, a path or None"))?;
            Some(py.detach(|| model_at(Some(&p)))?)
        }
        (None, None) => Some(py.detach(|| model_at(None))?),
    };
    let m: &SScape = match (&loaded, &read) {
        (Some(l), _) => &l.get().model,
        (None, Some(r)) => r,
        (None, None) => unreachable!("read above when no Model was given"),
    };
    let opts = bodyfit::ops::reconstruct::BodyOptions {
        components,
        fit_components,
    };
    let (body, sf, sb) = py
        .detach(|| -> bodyfit::Result<_> {
            let mut sf = segment("front", &ff, &k, mf.as_ref())?;
            let mut sb = segment("back", &fb, &k, mb.as_ref())?;
            if let Some(u) = up {
                sf.assume_up(Path::new("front"), u)?;
                sb.assume_up(Path::new("back"), u)?;
            }
            let none = Vec::new();
            let body =
                bodyfit::ops::reconstruct::reconstruct_body(m, &sf, &sb, [&none, &none], &opts)?;
            Ok((body, sf, sb))
        })
        .map_err(err)?;
    let out = PyDict::new(py);
    out.set_item("fit_front", vertices(py, &body.fit_front))?;
    out.set_item("fit_back", vertices(py, &body.fit_back))?;
    out.set_item("standard", vertices(py, &body.standard))?;
    out.set_item("faces", faces(py, &m.faces))?;
    out.set_item(
        "shape",
        Array1::from(body.fit.joint.shape.clone()).into_pyarray(py),
    )?;
    out.set_item("scale", body.fit.joint.scale)?;
    let poses = PyDict::new(py);
    for (name, p) in ["front", "back"].iter().zip(&body.fit.joint.poses) {
        poses.set_item(name, to_py(py, p)?)?;
    }
    out.set_item("poses", poses)?;
    out.set_item("measurements", to_py(py, &body.measures.measurements)?)?;
    out.set_item("ansur", to_py(py, &body.ansur)?)?;
    out.set_item("warnings", PyList::new(py, body.warnings(&sf, &sb))?)?;
    let report = PyReport {
        body: body.report(&sf, &sb),
        units: "mm",
        torso_sections: &body.measures.sections,
        independent: PerFrame {
            front: body.fit.front.clone(),
            back: body.fit.back.clone(),
        },
    };
    out.set_item("report", to_py(py, &report)?)?;
    Ok(out)
}

/// Register a scan (points with optional normals, mm, and named landmarks) with the
/// template (the command line's `register`). Returns a dict; see the stub file.
#[pyfunction]
#[pyo3(signature = (points, normals=None, landmarks=None, template=None))]
fn register<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    landmarks: Option<&Bound<'py, PyDict>>,
    template: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let pts = self::points("points", points)?;
    let nrm = normals.map(|n| self::points("normals", n)).transpose()?;
    if let Some(n) = &nrm {
        if n.len() != pts.len() {
            return Err(err(format!(
                "normals: {} rows for {} points",
                n.len(),
                pts.len()
            )));
        }
    }
    let mut lms: bodyfit::sensor::lnd::Landmarks = Vec::new();
    if let Some(d) = landmarks {
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| err("landmarks: names must be strings"))?;
            if v.is_none() {
                // A landmark the anthropometrist could not place (a CAESAR file's missing one).
                lms.push((name, None));
                continue;
            }
            let p: Vec<f64> = v
                .call_method0("__iter__")
                .and_then(|_| v.extract())
                .map_err(|_| err(format!("landmarks: {name:?} must be [x, y, z] in mm")))?;
            if p.len() != 3 {
                return Err(err(format!("landmarks: {name:?} must be [x, y, z] in mm")));
            }
            lms.push((name, Some(Vec3::new(p[0], p[1], p[2]))));
        }
    }
    let tpath = template.unwrap_or_else(|| bodyfit::model::file::DEFAULT_TEMPLATE.to_string());
    let (reg, tfaces) = py
        .detach(|| -> bodyfit::Result<_> {
            let m = bodyfit::model::read_model(Path::new(&tpath))?;
            let t = bodyfit::register::pipeline::Template::from_model(&m);
            let mesh = Mesh {
                positions: pts,
                normals: nrm,
                colors: None,
                faces: Vec::new(),
            };
            let scan = bodyfit::register::pipeline::Scan::new("points", &mesh, lms)?;
            let o = bodyfit::register::pipeline::RegisterOptions::default();
            let reg = bodyfit::register::pipeline::register(&t, &scan, &o)?;
            Ok((reg, m.faces.clone()))
        })
        .map_err(err)?;
    let out = PyDict::new(py);
    out.set_item("vertices", vertices(py, &reg.positions))?;
    out.set_item("initial", vertices(py, &reg.initial))?;
    out.set_item("faces", faces(py, &tfaces))?;
    let aff = Array3::from_shape_fn((reg.affines.len(), 3, 4), |(i, r, c)| reg.affines[i][r][c]);
    out.set_item("affines", aff.into_pyarray(py))?;
    out.set_item("report", to_py(py, &reg.report)?)?;
    Ok(out)
}

/// ISO 7250-1 measurements (mm) of a body in a model's topology and standard posture, with
/// `ansur`: the same body by ANSUR II's definitions (mm; volume_l in L, mass_kg in kg, bmi).
#[pyfunction]
#[pyo3(signature = (vertices, model=None))]
fn measure<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    model: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let v = points("vertices", vertices)?;
    let m = py.detach(|| model_at(model.as_deref()))?;
    if v.len() != m.n_vertices() {
        return Err(err(format!(
            "vertices: {} rows, the model has {} vertices",
            v.len(),
            m.n_vertices()
        )));
    }
    let (r, ansur, notes) = py
        .detach(|| {
            // Units (metres, cm), a turned frame, a shuffled order or NaN: checked as the
            // CLI's measure checks a mesh file.
            let c = bodyfit::measure::check::check_body(&m, v, false, "vertices")?;
            let top = bodyfit::measure::Topology::of(&m);
            let r = bodyfit::measure::measure(&top, &c.positions)?;
            let a = bodyfit::measure::measure_ansur(&top, &c.positions, &r)?;
            Ok::<_, bodyfit::Error>((r, a, c.notes))
        })
        .map_err(err)?;
    let warnings = py.import("warnings")?;
    for n in &notes {
        warnings.call_method1("warn", (n.as_str(),))?;
    }
    let out = to_py(py, &r.measurements)?;
    out.set_item("ansur", to_py(py, &ansur)?)?;
    out.set_item("warnings", PyList::new(py, &notes)?)?;
    Ok(out)
}

#[pymodule]
fn _bodyfit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BodyfitError", m.py().get_type::<BodyfitError>())?;
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(load_model, m)?)?;
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(register, m)?)?;
    m.add_function(wrap_pyfunction!(measure, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
