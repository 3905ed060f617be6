//! `bodyfit measure`: the body measurements (ISO 7250-1, `docs/measurements.md`) of a body in
//! the template topology.

use bodyfit::error::{Error, Result};
use bodyfit::fit::engine::FitState;
use bodyfit::fit::reconstruct::standard_posture;
use bodyfit::geometry::Vec3;
use std::path::{Path, PathBuf};

/// The body at `path` in its standard posture and the model whose topology it has: a
/// `reconstruct` result directory (its params.json: the fitted shape and scale), a
/// `register` result directory (registered.ply), a mesh in the template topology, or a model
/// `.npz` (its mean). `model` overrides the model (default: the one params.json names, else
/// `default_model`).
pub fn body_at(
    path: &Path,
    model: Option<&Path>,
    default_model: &Path,
) -> Result<(bodyfit::model::SScape, Vec<Vec3>)> {
    let pick = |named: Option<PathBuf>| -> PathBuf {
        model
            .map(Path::to_path_buf)
            .or(named)
            .unwrap_or_else(|| default_model.to_path_buf())
    };
    if path.is_dir() {
        let params = path.join("params.json");
        if params.exists() {
            let bytes = bodyfit::io::atomic::read_limited(&params, 16 << 20)?;
            let v: serde_json::Value = serde_json::from_slice(&bytes)
                .map_err(|e| Error::parse(&params, e.line(), format!("{e}")))?;
            let m = bodyfit::model::read_model(&pick(v["model"].as_str().map(PathBuf::from)))?;
            let st = FitState {
                shape: serde_json::from_value(v["shape"].clone())
                    .map_err(|e| Error::parse(&params, 0, format!("shape: {e}")))?,
                scale: v["scale"].as_f64().unwrap_or(1.0),
                poses: Vec::new(),
            };
            if st.shape.len() > m.n_components() {
                return Err(Error::parse(&params, 0, format!("{} shape coefficients, the model has {} components: pass the fit's --model", st.shape.len(), m.n_components())));
            }
            let p = standard_posture(&m, &st);
            return Ok((m, p));
        }
        let reg = path.join("registered.ply");
        if reg.exists() {
            return mesh_body(&reg, &pick(None));
        }
        return Err(Error::invalid(format!(
            "{}: neither a reconstruct result (params.json) nor a register result (registered.ply)",
            path.display()
        )));
    }
    if bodyfit::model::file::is_model_path(path) {
        let m = bodyfit::model::read_model(path)?;
        let p = m.posed(&[], &m.zero_pose());
        return Ok((m, p));
    }
    mesh_body(path, &pick(None))
}

fn mesh_body(mesh: &Path, model: &Path) -> Result<(bodyfit::model::SScape, Vec<Vec3>)> {
    let m = bodyfit::model::read_model(model)?;
    let b = bodyfit::io::read_mesh(mesh)?;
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
