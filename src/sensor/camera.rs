//! Pinhole intrinsics (Open3D's `PinholeCameraIntrinsic` JSON) and camera poses.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use nalgebra::Matrix3;
use std::path::Path;

/// Pinhole intrinsics in pixels; pixel (u, v) has its centre at (u, v) (Open3D convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    pub width: usize,
    pub height: usize,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// Kinect v1 depth camera (a common calibration).
    pub fn kinect_v1() -> Intrinsics {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 594.21,
            fy: 591.04,
            cx: 339.31,
            cy: 242.74,
        }
    }

    /// Kinect v2 depth camera.
    pub fn kinect_v2() -> Intrinsics {
        Intrinsics {
            width: 512,
            height: 424,
            fx: 365.456,
            fy: 365.456,
            cx: 254.878,
            cy: 205.395,
        }
    }

    /// The unit-depth ray through pixel coordinates (u, v): `((u - cx)/fx, (v - cy)/fy, 1)`.
    pub fn ray(&self, u: f64, v: f64) -> Vec3 {
        Vec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// Project a camera-frame point to pixel coordinates (None behind the camera).
    pub fn project(&self, p: &Vec3) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// Check the values are usable.
    pub fn validate(&self, what: &Path) -> Result<()> {
        let ok = self.width > 0
            && self.height > 0
            && self.width <= 16384
            && self.height <= 16384
            && [self.fx, self.fy, self.cx, self.cy]
                .iter()
                .all(|x| x.is_finite())
            && self.fx > 0.0
            && self.fy > 0.0;
        if ok {
            return Ok(());
        }
        let why = if self.width == 0 || self.height == 0 {
            format!("a {}x{} frame is empty", self.width, self.height)
        } else if self.width > 16384 || self.height > 16384 {
            format!(
                "a {}x{} frame is larger than any depth sensor's (16384 at most)",
                self.width, self.height
            )
        } else if ![self.fx, self.fy, self.cx, self.cy]
            .iter()
            .all(|x| x.is_finite())
        {
            "fx, fy, cx and cy must be finite numbers".to_string()
        } else {
            format!(
                "the focal lengths must be positive (fx {}, fy {} pixels; a mirrored image is flipped before, not by a negative focal length)",
                self.fx, self.fy
            )
        };
        Err(Error::parse(
            what,
            0,
            format!(
                "unusable intrinsics (fx {}, fy {}, cx {}, cy {}, {}x{}): {why}",
                self.fx, self.fy, self.cx, self.cy, self.width, self.height
            ),
        ))
    }

    /// Open3D JSON: `{"height", "intrinsic_matrix": [fx, 0, 0, 0, fy, 0, cx, cy, 1],
    /// "width"}`.
    pub fn to_json(&self) -> Open3dIntrinsics {
        Open3dIntrinsics {
            height: self.height,
            intrinsic_matrix: [self.fx, 0.0, 0.0, 0.0, self.fy, 0.0, self.cx, self.cy, 1.0],
            width: self.width,
        }
    }

    /// Read Open3D intrinsics JSON.
    pub fn read(path: &Path) -> Result<Intrinsics> {
        Ok(CameraFile::read(path)?.intrinsics)
    }

    /// Parse Open3D intrinsics JSON held in memory (`path` names it in errors).
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Intrinsics> {
        Ok(CameraFile::parse(path, bytes)?.intrinsics)
    }

    /// Intrinsics from a camera matrix `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (rows, as
    /// numpy and OpenCV hold it) for a `width` x `height` frame; what is wrong with another
    /// matrix is said (a transposed K, a skew, a principal point outside the frame).
    pub fn from_matrix(
        k: [[f64; 3]; 3],
        width: usize,
        height: usize,
    ) -> std::result::Result<Intrinsics, String> {
        if k.iter().flatten().any(|x| !x.is_finite()) {
            return Err(format!("K {k:?} has non-finite entries"));
        }
        if k[2] != [0.0, 0.0, 1.0] && k[0][2] == 0.0 && k[1][2] == 0.0 && k[2][2] == 1.0 {
            return Err(format!(
                "K {k:?} looks transposed (cx, cy in the bottom row): pass [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"
            ));
        }
        // Open3D's column-major layout, checked the same way as an intrinsics file.
        let m: Vec<f64> = (0..3).flat_map(|c| (0..3).map(move |r| k[r][c])).collect();
        Intrinsics::check_pinhole(&m, width, height, "K (column-major)")?;
        let i = Intrinsics {
            width,
            height,
            fx: k[0][0],
            fy: k[1][1],
            cx: k[0][2],
            cy: k[1][2],
        };
        i.validate(Path::new("K")).map_err(|e| e.to_string())?;
        Ok(i)
    }

    /// Check that a column-major 3x3 matrix (Open3D's `intrinsic_matrix`) is a pinhole
    /// camera matrix `[fx 0 cx; 0 fy cy; 0 0 1]` whose principal point lies in a
    /// `width` x `height` frame; say what is wrong otherwise (a row-major matrix, a skew, a
    /// bottom row other than 0 0 1); `name` names the matrix in the messages.
    fn check_pinhole(
        m: &[f64],
        width: usize,
        height: usize,
        name: &str,
    ) -> std::result::Result<(), String> {
        let zero = |x: f64| x.abs() <= 1e-9 * (1.0 + m[0].abs());
        if !zero(m[6]) && zero(m[2]) && zero(m[5]) {
            // Fine: column-major with cx, cy in the third column.
        } else if zero(m[6]) && zero(m[7]) && !zero(m[2]) && !zero(m[5]) {
            return Err(format!(
                "{name} {m:?} looks row-major (cx, cy at positions 3 and 6): \
                 Open3D stores it column-major, [fx, 0, 0, 0, fy, 0, cx, cy, 1]; transpose it"
            ));
        }
        if !zero(m[3]) {
            return Err(format!(
                "{name} has a skew of {} (position 4): only pinhole matrices \
                 without skew are supported",
                m[3]
            ));
        }
        if !(zero(m[1]) && zero(m[2]) && zero(m[5]) && (m[8] - 1.0).abs() <= 1e-9) {
            return Err(format!(
                "{name} {m:?} is not a pinhole matrix: the column-major layout \
                 is [fx, 0, 0, 0, fy, 0, cx, cy, 1] (positions 2, 3, 6 must be 0 and 9 must be 1)"
            ));
        }
        let (cx, cy) = (m[6], m[7]);
        if !(0.0..=width as f64).contains(&cx) || !(0.0..=height as f64).contains(&cy) {
            return Err(format!(
                "principal point ({cx}, {cy}) lies outside the {width}x{height} frame"
            ));
        }
        Ok(())
    }

    /// The intrinsics file of the frame at `frame`: `given` when set, else
    /// `intrinsics.json` beside the frame, else `intrinsic.json` (the name Open3D's
    /// recorders write); `None` when there is none.
    pub fn file_for_frame(frame: &Path, given: Option<&Path>) -> Option<std::path::PathBuf> {
        if let Some(p) = given {
            return Some(p.to_path_buf());
        }
        ["intrinsics.json", "intrinsic.json"]
            .iter()
            .map(|n| frame.with_file_name(n))
            .find(|p| p.exists())
    }

    /// The sensor a frame without an intrinsics file is taken to come from, by its size:
    /// Kinect v1 (640 x 480) or v2 (512 x 424), with a note saying so; another size is an
    /// error naming the frame.
    pub fn assumed_for_size(
        frame: &Path,
        width: usize,
        height: usize,
    ) -> Result<(Intrinsics, String)> {
        let (k, name) = match (width, height) {
            (640, 480) => (Intrinsics::kinect_v1(), "Kinect v1"),
            (512, 424) => (Intrinsics::kinect_v2(), "Kinect v2"),
            (w, h) => {
                return Err(Error::parse(
                    frame,
                    0,
                    format!(
                        "{w}x{h} frame, no intrinsics.json or intrinsic.json beside it, and \
                         no known sensor of that size: pass --intrinsics (Open3D JSON)"
                    ),
                ))
            }
        };
        let note = format!(
            "{}: no intrinsics.json or intrinsic.json beside it; assumed the {name} depth \
             camera by its size ({width}x{height}, fx {}, fy {}, cx {}, cy {}); pass \
             --intrinsics for another sensor",
            frame.display(),
            k.fx,
            k.fy,
            k.cx,
            k.cy
        );
        Ok((k, note))
    }

    /// Write Open3D intrinsics JSON atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::atomic::write_json_atomic(path, &self.to_json())
    }
}

/// Open3D's `PinholeCameraIntrinsic` JSON as written (the fields in this order).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Open3dIntrinsics {
    pub height: usize,
    /// Column-major 3 x 3: `[fx, 0, 0, 0, fy, 0, cx, cy, 1]`.
    pub intrinsic_matrix: [f64; 9],
    pub width: usize,
}

/// A rigid camera pose: `world = rotation * camera + position` (camera-to-world, mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    pub rotation: Matrix3<f64>,
    pub position: Vec3,
}

impl CameraPose {
    /// A camera at `position` looking at `target`, with world `up` pointing up in the image.
    pub fn look_at(position: Vec3, target: Vec3, up: Vec3) -> CameraPose {
        let z = (target - position).normalize();
        // x right, y down, z forward: right = forward x up.
        let x = crate::geometry::mesh::normalize_or_zero(z.cross(&up));
        let x = if x.norm() > 0.5 {
            x
        } else {
            Vec3::new(1.0, 0.0, 0.0)
        };
        let y = z.cross(&x);
        CameraPose {
            rotation: Matrix3::from_columns(&[x, y, z]),
            position,
        }
    }

    /// World point -> camera frame.
    pub fn to_camera(&self, p: &Vec3) -> Vec3 {
        self.rotation.transpose() * (p - self.position)
    }

    /// Camera-frame point -> world.
    pub fn to_world(&self, p: &Vec3) -> Vec3 {
        self.rotation * p + self.position
    }

    /// 4x4 camera-to-world matrix, row-major (mm).
    pub fn matrix(&self) -> [[f64; 4]; 4] {
        let r = &self.rotation;
        let t = &self.position;
        [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)], t.x],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)], t.y],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)], t.z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
}

/// An Open3D intrinsics file: the pinhole and what its recorders store beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFile {
    pub intrinsics: Intrinsics,
    /// `depth_scale`: depth units per metre of the frames' 16-bit PNGs (Open3D's recorders
    /// write it; a RealSense L515 uses 4000).
    pub depth_scale: Option<f64>,
    /// `depth_trunc`: depths beyond this many metres are no readings.
    pub depth_trunc_m: Option<f64>,
}

impl CameraFile {
    /// Read an intrinsics file (at most 1 MiB).
    pub fn read(path: &Path) -> Result<CameraFile> {
        let bytes = crate::io::atomic::read_limited(path, 1 << 20)?;
        CameraFile::parse(path, &bytes)
    }

    /// Parse an intrinsics file held in memory (`path` names it in errors):
    /// `{"width", "height", "intrinsic_matrix": [fx, 0, 0, 0, fy, 0, cx, cy, 1]}` (column
    /// major), optional positive `depth_scale` and `depth_trunc`.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<CameraFile> {
        let v: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| Error::parse(path, e.line(), format!("not JSON: {e}")))?;
        let num = |k: &str| {
            v[k].as_u64()
                .ok_or_else(|| Error::parse(path, 0, format!("missing or bad '{k}'")))
        };
        let m = v["intrinsic_matrix"]
            .as_array()
            .filter(|a| a.len() == 9)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    0,
                    "'intrinsic_matrix' must be 9 numbers (column-major 3x3)",
                )
            })?;
        let m: Vec<f64> = m.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
        let k = Intrinsics {
            width: num("width")? as usize,
            height: num("height")? as usize,
            fx: m[0],
            fy: m[4],
            cx: m[6],
            cy: m[7],
        };
        k.validate(path)?;
        Intrinsics::check_pinhole(&m, k.width, k.height, "'intrinsic_matrix'")
            .map_err(|e| Error::parse(path, 0, e))?;
        let positive = |key: &str| -> Result<Option<f64>> {
            match &v[key] {
                serde_json::Value::Null => Ok(None),
                x => match x.as_f64() {
                    Some(f) if f.is_finite() && f > 0.0 => Ok(Some(f)),
                    _ => Err(Error::parse(
                        path,
                        0,
                        format!("'{key}' must be a positive number, got {x}"),
                    )),
                },
            }
        };
        Ok(CameraFile {
            intrinsics: k,
            depth_scale: positive("depth_scale")?,
            depth_trunc_m: positive("depth_trunc")?,
        })
    }
}
