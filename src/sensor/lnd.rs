//! CAESAR landmark files (`.lnd`) and landmark JSON (`{"units": "mm", "landmarks": {NAME:
//! [x, y, z]}}`). In `.lnd` files missing landmarks have coordinates -999.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use std::path::Path;

/// Named landmark positions (mm); None for a landmark listed but missing.
pub type Landmarks = Vec<(String, Option<Vec3>)>;

/// Encode landmarks as a CAESAR `.lnd` text.
pub fn encode_lnd(subject: &str, lms: &Landmarks) -> String {
    let mut s = format!("SUBJECT_ID = {subject}\nSCAN_TYPE = bodyfit virtual laser scan\nUNITS = mm\nAUX_LAND = {}\nAUX =\n", lms.len());
    for (i, (name, p)) in lms.iter().enumerate() {
        match p {
            Some(p) => {
                s += &format!(
                    "{:>3} {:>3} {:>6} {:>8.2} {:>9.3} {:>9.3} {:>9.3} {}\n",
                    i + 1,
                    0,
                    0,
                    1.0,
                    p.x,
                    p.y,
                    p.z,
                    name
                )
            }
            None => {
                s += &format!(
                    "{:>3} {:>3} {:>6} {:>8.2} {:>9} {:>9} {:>9} {}\n",
                    i + 1,
                    1,
                    0,
                    0.0,
                    -999,
                    -999,
                    -999,
                    name
                )
            }
        }
    }
    s += "END =\n";
    s
}

/// Parse a CAESAR `.lnd` text (`path` for errors).
/// The factor to mm of the unit a CAESAR `.lnd` header states (`UNITS = mm`, `cm`, `m`,
/// any case, before `AUX =`): None when it states none; an error for another unit.
pub fn lnd_units(path: &Path, text: &str) -> Result<Option<f64>> {
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with("AUX") {
            break;
        }
        let Some(rest) = t.strip_prefix("UNITS") else {
            continue;
        };
        let u = rest.trim_start().trim_start_matches('=').trim();
        return match u.to_ascii_lowercase().as_str() {
            "mm" | "millimeters" | "millimetres" => Ok(Some(1.0)),
            "cm" | "centimeters" | "centimetres" => Ok(Some(10.0)),
            "m" | "meters" | "metres" => Ok(Some(1000.0)),
            _ => Err(Error::parse(
                path,
                i + 1,
                format!("UNITS = {u}: bodyfit reads landmarks in mm, cm or m"),
            )),
        };
    }
    Ok(None)
}

/// Parse a CAESAR `.lnd` file's landmarks, in mm: its `UNITS` line honoured (see
/// [`lnd_units`]; none: mm, or the scan's unit where the caller says so).
pub fn parse_lnd(path: &Path, text: &str) -> Result<Landmarks> {
    let factor = lnd_units(path, text)?.unwrap_or(1.0);
    let mut out = Vec::new();
    let mut in_aux = false;
    let mut ended = false;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with("AUX =") || t == "AUX=" {
            in_aux = true;
            continue;
        }
        if t.starts_with("END =") || t == "END=" {
            ended = true;
            break;
        }
        if !in_aux || t.is_empty() {
            continue;
        }
        let mut it = t.split_whitespace();
        let mut nums = [0f64; 7];
        for n in &mut nums {
            let tok = it.next().ok_or_else(|| {
                Error::parse(path, i + 1, "landmark line needs 7 numbers and a name")
            })?;
            *n = tok.parse().map_err(|_| {
                Error::parse(path, i + 1, format!("expected a number, found {tok:?}"))
            })?;
        }
        let name = it.collect::<Vec<_>>().join(" ");
        if name.is_empty() {
            return Err(Error::parse(path, i + 1, "landmark line has no name"));
        }
        let p = Vec3::new(nums[4], nums[5], nums[6]);
        let missing = nums[4..7].iter().any(|&x| x == -999.0) || !p.iter().all(|x| x.is_finite());
        out.push((name, if missing { None } else { Some(p * factor) }));
    }
    if !in_aux {
        return Err(Error::parse(
            path,
            0,
            "no 'AUX =' line: not a CAESAR landmark file",
        ));
    }
    if !ended {
        return Err(Error::parse(path, 0, "no 'END =' line (truncated file?)"));
    }
    Ok(out)
}

/// Landmark JSON as written: positions by name (mm), then the unit (the fields in this
/// order, the names sorted).
#[derive(serde::Serialize)]
struct LandmarksJson {
    landmarks: std::collections::BTreeMap<String, [f64; 3]>,
    units: &'static str,
}

/// Encode landmark JSON (`{"landmarks": {name: [x, y, z]}, "units": "mm"}`; missing
/// landmarks left out).
pub fn encode_json(lms: &Landmarks) -> String {
    let file = LandmarksJson {
        landmarks: lms
            .iter()
            .filter_map(|(n, p)| p.map(|p| (n.clone(), [p.x, p.y, p.z])))
            .collect(),
        units: "mm",
    };
    serde_json::to_string_pretty(&file).unwrap_or_default()
}

/// Read landmarks from `.lnd` or `.json` (by extension).
pub fn read_landmarks(path: &Path) -> Result<Landmarks> {
    Ok(read_landmarks_stating_units(path)?.0)
}

/// As [`read_landmarks`], and whether the file states its units (a JSON `"units"` key, a
/// `.lnd`'s `UNITS` line):
/// such landmarks are already in mm, while those of a file without units are in the units
/// of the scan they belong to.
pub fn read_landmarks_stating_units(path: &Path) -> Result<(Landmarks, bool)> {
    let bytes = crate::io::atomic::read_limited(path, 16 << 20)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    #[derive(serde::Deserialize)]
    struct Units {
        units: Option<serde::de::IgnoredAny>,
    }
    let stated = if json {
        serde_json::from_slice::<Units>(&bytes).is_ok_and(|v| v.units.is_some())
    } else {
        lnd_units(path, &String::from_utf8_lossy(&bytes))?.is_some()
    };
    Ok((parse_landmarks(path, &bytes, json)?, stated))
}

/// Parse landmarks held in memory: JSON `{"units": "mm"|"m", "landmarks": {name: [x, y,
/// z]}}` when `json` (units optional, default mm; returned in mm), else
/// CAESAR `.lnd` (`path` names the input in errors).
pub fn parse_landmarks(path: &Path, bytes: &[u8], json: bool) -> Result<Landmarks> {
    let text = String::from_utf8_lossy(bytes);
    if json {
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, e.line(), format!("not JSON: {e}")))?;
        let obj = v["landmarks"]
            .as_object()
            .ok_or_else(|| Error::parse(path, 0, "no 'landmarks' object"))?;
        // Optional "units": "mm" (the default) or "m" (converted to mm).
        let factor = match v.get("units") {
            None => 1.0,
            Some(u) => match u.as_str() {
                Some("mm") => 1.0,
                Some("m") => 1000.0,
                _ => {
                    return Err(Error::parse(
                        path,
                        0,
                        format!("'units' must be \"mm\" or \"m\", got {u}"),
                    ))
                }
            },
        };
        let mut out = Vec::new();
        for (n, p) in obj {
            let a = p.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                Error::parse(path, 0, format!("landmark {n}: expected [x, y, z]"))
            })?;
            let x: Vec<f64> = a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
            if x.iter().any(|x| !x.is_finite()) {
                return Err(Error::parse(
                    path,
                    0,
                    format!("landmark {n}: non-finite coordinate"),
                ));
            }
            out.push((n.clone(), Some(Vec3::new(x[0], x[1], x[2]) * factor)));
        }
        Ok(out)
    } else {
        parse_lnd(path, &text)
    }
}
