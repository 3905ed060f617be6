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
            Ok(())
        } else {
            Err(Error::parse(
                what,
                0,
                format!("unusable intrinsics {self:?}"),
            ))
        }
    }

    /// Open3D JSON: `{"width", "height", "intrinsic_matrix": [fx, 0, 0, 0, fy, 0, cx, cy, 1]}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "width": self.width,
            "height": self.height,
            "intrinsic_matrix": [self.fx, 0.0, 0.0, 0.0, self.fy, 0.0, self.cx, self.cy, 1.0],
        })
    }

    /// The intrinsics of the depth frame at `frame` (`width` x `height` pixels): `given` when
    /// set, else `intrinsics.json` beside the frame, else Kinect v1 (640 x 480) or v2
    /// (512 x 424) by size; another size with no file is an error naming the frame.
    pub fn for_frame(
        frame: &Path,
        width: usize,
        height: usize,
        given: Option<&Path>,
    ) -> Result<Intrinsics> {
        if let Some(p) = given {
            return Intrinsics::read(p);
        }
        let beside = frame.with_file_name("intrinsics.json");
        if beside.exists() {
            return Intrinsics::read(&beside);
        }
        match (width, height) {
            (640, 480) => Ok(Intrinsics::kinect_v1()),
            (512, 424) => Ok(Intrinsics::kinect_v2()),
            (w, h) => Err(Error::parse(
                frame,
                0,
                format!("{w}x{h} frame and no intrinsics: pass --intrinsics (Open3D JSON)"),
            )),
        }
    }

    /// Read Open3D intrinsics JSON.
    pub fn read(path: &Path) -> Result<Intrinsics> {
        let bytes = crate::io::atomic::read_limited(path, 1 << 20)?;
        Intrinsics::parse(path, &bytes)
    }

    /// Parse Open3D intrinsics JSON held in memory (`path` names it in errors).
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Intrinsics> {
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
        Ok(k)
    }

    /// Write Open3D intrinsics JSON atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::atomic::write_json_atomic(path, &self.to_json())
    }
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
