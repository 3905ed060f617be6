//! `measure` as a library operation: the body measurements (ISO 7250-1,
//! `docs/measurements.md`) of a body in the template topology, and `measurements.json`.

use crate::error::{Error, Result};
use crate::fit::engine::FitState;
use crate::fit::reconstruct::standard_posture;
use crate::geometry::Vec3;
use crate::measure::{AnsurMeasurements, BodyMeasures, Measurements, TorsoSections};
use crate::model::SScape;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `measurements.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MeasurementsFile {
    /// "mm".
    pub units: String,
    pub measurements: Measurements,
    pub torso_sections: TorsoSections,
    /// The same body by ANSUR II's definitions, named by the survey's columns (mm; volume in
    /// L, mass in kg, BMI in kg/m²); absent in files written before 2026-12-22.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ansur: Option<AnsurMeasurements>,
    pub definitions: String,
}

impl MeasurementsFile {
    pub fn new(m: &BodyMeasures, ansur: &AnsurMeasurements) -> MeasurementsFile {
        MeasurementsFile {
            units: "mm".into(),
            measurements: m.measurements.clone(),
            torso_sections: m.sections.clone(),
            ansur: Some(ansur.clone()),
            definitions: format!(
                "ISO 7250-1 after docs/measurements.md, on the body in its standard posture; \
                 ansur: ANSUR II's definitions (docs/measurements.md), mass at {} kg/L",
                crate::measure::BODY_DENSITY_KG_PER_L
            ),
        }
    }
}

/// Write `measurements.json` ([`MeasurementsFile`]).
pub fn write_measurements(path: &Path, m: &BodyMeasures, ansur: &AnsurMeasurements) -> Result<()> {
    crate::io::atomic::write_json_atomic(path, &MeasurementsFile::new(m, ansur))
}

/// The body at `path` in its standard posture and the model whose topology it has: a
/// `reconstruct` result directory (its params.json: the fitted shape and scale), a
/// `register` result directory (registered.ply), a mesh in the template topology, or a model
/// `.npz` (its mean). `model` overrides the model (default: the one params.json names, else
/// `default_model`).
pub fn body_at(
    path: &Path,
    model: Option<&Path>,
    default_model: &Path,
) -> Result<(SScape, Vec<Vec3>)> {
    let pick = |named: Option<PathBuf>| -> PathBuf {
        model
            .map(Path::to_path_buf)
            .or(named)
            .unwrap_or_else(|| default_model.to_path_buf())
    };
    if path.is_dir() {
        let params = path.join(crate::ops::reconstruct::files::PARAMS);
        if params.exists() {
            let v = crate::ops::reconstruct::Params::read(&params)?;
            let m = crate::model::read_model(&pick(v.model.as_ref().map(PathBuf::from)))?;
            let st = FitState {
                shape: v.shape,
                scale: v.scale,
                poses: Vec::new(),
            };
            if st.shape.len() > m.n_components() {
                return Err(Error::parse(&params, 0, format!("{} shape coefficients, the model has {} components: pass the fit's --model", st.shape.len(), m.n_components())));
            }
            let p = standard_posture(&m, &st);
            return Ok((m, p));
        }
        let reg = path.join(crate::ops::register::files::REGISTERED);
        if reg.exists() {
            return mesh_body(&reg, &pick(None));
        }
        return Err(Error::invalid(format!(
            "{}: neither a reconstruct result (params.json) nor a register result (registered.ply)",
            path.display()
        )));
    }
    if crate::model::file::is_model_path(path) {
        let m = crate::model::read_model(path)?;
        let p = m.posed(&[], &m.zero_pose());
        return Ok((m, p));
    }
    mesh_body(path, &pick(None))
}

fn mesh_body(mesh: &Path, model: &Path) -> Result<(SScape, Vec<Vec3>)> {
    let m = crate::model::read_model(model)?;
    let b = crate::io::read_mesh(mesh)?;
    if b.len() != m.n_vertices() {
        return Err(Error::parse(
            mesh,
            0,
            format!(
                "{} vertices, the model's template has {}: measure meshes in the template topology (reconstruct, register or model pose output)",
                b.len(),
                m.n_vertices()
            ),
        ));
    }
    Ok((m, b.positions))
}
