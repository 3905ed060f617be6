//! Sensors: pinhole cameras and depth frames (PNG/EXR, Open3D intrinsics), the virtual
//! Kinect v1/v2 and the virtual laser scanner, CAESAR landmark files. The recorder that
//! films generated people with them is `population::capture`.
//!
//! Camera frame: x right, y down, z forward (the frame the intrinsics define); depth is z.

pub mod camera;
pub mod depth;
pub mod kinect;
pub mod lnd;
pub mod preview;
pub mod scanner;
pub mod scene;
