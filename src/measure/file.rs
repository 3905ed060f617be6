//! `measurements.json`: a body's measurements as a file (mm; ISO 7250-1 and ANSUR II's
//! definitions, docs/measurements.md).

use super::{AnsurMeasurements, BodyMeasures, Measurements, TorsoSections};
use crate::error::Result;
use serde::{Deserialize, Serialize};
use std::path::Path;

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
