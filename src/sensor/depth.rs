//! Depth frames: 16-bit PNG (a depth scale, default 1000 units per metre, 0 = none), float
//! EXR (metres, one channel, 0 or NaN = none), and back-projection to point clouds.

use super::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use std::path::Path;

/// Largest frame side accepted.
pub const MAX_SIDE: u32 = 16384;

/// A depth frame: `depth[v * width + u]` in metres, 0 where there is no reading.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthFrame {
    pub width: usize,
    pub height: usize,
    pub depth: Vec<f32>,
}

impl DepthFrame {
    /// An empty (all-invalid) frame.
    pub fn new(width: usize, height: usize) -> DepthFrame {
        DepthFrame {
            width,
            height,
            depth: vec![0.0; width * height],
        }
    }

    /// Depth (m) at pixel (u, v).
    pub fn at(&self, u: usize, v: usize) -> f32 {
        self.depth[v * self.width + u]
    }

    /// Number of pixels with a reading.
    pub fn valid_count(&self) -> usize {
        self.depth.iter().filter(|&&d| d > 0.0).count()
    }

    /// Write as 16-bit grayscale PNG with `scale` units per metre (1000: millimetres),
    /// atomically. Depths beyond 65.535 m / scale are dropped (0).
    pub fn write_png(&self, path: &Path, scale: f64) -> Result<()> {
        let data: Vec<u16> = self
            .depth
            .iter()
            .map(|&d| {
                let x = (d as f64 * scale).round();
                if d > 0.0 && x < 65536.0 {
                    x as u16
                } else {
                    0
                }
            })
            .collect();
        let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
            self.width as u32,
            self.height as u32,
            data,
        )
        .ok_or_else(|| Error::invalid("frame size does not match its data"))?;
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Png)
            .map_err(|e| Error::invalid(format!("PNG encoding: {e}")))?;
        crate::io::atomic::write_bytes_atomic(path, buf.get_ref())
    }

    /// Read a 16-bit grayscale PNG with `scale` units per metre.
    pub fn read_png(path: &Path, scale: f64) -> Result<DepthFrame> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::invalid(format!(
                "depth scale must be positive, got {scale}"
            )));
        }
        let bytes = crate::io::atomic::read_limited(path, 1 << 30)?;
        DepthFrame::decode_png(path, &bytes, scale)
    }

    /// Decode a 16-bit grayscale PNG held in memory (`path` names it in errors).
    pub fn decode_png(path: &Path, bytes: &[u8], scale: f64) -> Result<DepthFrame> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::invalid(format!(
                "depth scale must be positive, got {scale}"
            )));
        }
        let img = decode_png_limited(path, bytes, "PNG")?;
        let color = img.color();
        if color != image::ColorType::L16 {
            return Err(Error::parse(
                path,
                0,
                format!(
                    "depth PNG must be 16-bit single-channel (grayscale), this one is {color:?}"
                ),
            ));
        }
        let g = img.into_luma16();
        let (w, h) = (g.width() as usize, g.height() as usize);
        DepthFrame::from_units(w, h, &g.into_raw(), scale)
    }

    /// A frame from raw 16-bit depth units (row-major, `width * height`, 0 = no reading) at
    /// `scale` units per metre, as a 16-bit PNG holds them.
    pub fn from_units(
        width: usize,
        height: usize,
        units: &[u16],
        scale: f64,
    ) -> Result<DepthFrame> {
        DepthFrame::check_size(width, height, units.len())?;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::invalid(format!(
                "depth scale must be positive, got {scale}"
            )));
        }
        Ok(DepthFrame {
            width,
            height,
            depth: units.iter().map(|&x| (x as f64 / scale) as f32).collect(),
        })
    }

    /// A frame from depths in metres (row-major, `width * height`); NaN, infinite, zero and
    /// negative values are no reading (0), as in an EXR frame.
    pub fn from_metres(width: usize, height: usize, metres: &[f32]) -> Result<DepthFrame> {
        DepthFrame::check_size(width, height, metres.len())?;
        Ok(DepthFrame {
            width,
            height,
            depth: metres
                .iter()
                .map(|&d| if d.is_finite() && d > 0.0 { d } else { 0.0 })
                .collect(),
        })
    }

    fn check_size(width: usize, height: usize, n: usize) -> Result<()> {
        if width == 0 || height == 0 || width > MAX_SIDE as usize || height > MAX_SIDE as usize {
            return Err(Error::invalid(format!(
                "a depth frame of {width}x{height} pixels: each side must be 1-{MAX_SIDE}"
            )));
        }
        if width * height != n {
            return Err(Error::invalid(format!(
                "{n} depth values for a {width}x{height} frame"
            )));
        }
        Ok(())
    }

    /// Write as single-channel float EXR (channel `Z`, metres; 0 = none), atomically.
    pub fn write_exr(&self, path: &Path) -> Result<()> {
        use exr::prelude::*;
        let ch = AnyChannel::new("Z", FlatSamples::F32(self.depth.clone()));
        let layer = Layer::new(
            (self.width, self.height),
            LayerAttributes::named("depth"),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![ch])),
        );
        let mut buf = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer)
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| crate::error::Error::invalid(format!("EXR encoding: {e}")))?;
        crate::io::atomic::write_bytes_atomic(path, buf.get_ref())
    }

    /// Read a float EXR depth frame (metres): the channel named Z, depth, D, Y or R, else the
    /// only channel. NaN and negative values become 0 (no reading).
    pub fn read_exr(path: &Path) -> Result<DepthFrame> {
        let bytes = crate::io::atomic::read_limited(path, 1 << 30)?;
        DepthFrame::decode_exr(path, &bytes)
    }

    /// Decode a float EXR depth frame held in memory (`path` names it in errors).
    pub fn decode_exr(path: &Path, bytes: &[u8]) -> Result<DepthFrame> {
        use exr::prelude::*;
        let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
            .map_err(|e| crate::error::Error::parse(path, 0, format!("cannot read EXR: {e}")))?;
        let header = meta
            .headers
            .first()
            .ok_or_else(|| crate::error::Error::parse(path, 0, "EXR has no layer"))?;
        let size = header.layer_size;
        if size.0 > MAX_SIDE as usize || size.1 > MAX_SIDE as usize {
            return Err(crate::error::Error::parse(
                path,
                0,
                format!("EXR is {}x{}, larger than {MAX_SIDE}", size.0, size.1),
            ));
        }
        let img = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            // One depth channel decodes fast on one thread; no worker threads keep exr's
            // reused buffers alive after the call (the fuzzer's leak check flagged that).
            .non_parallel()
            .from_buffered(std::io::Cursor::new(bytes))
            .map_err(|e| crate::error::Error::parse(path, 0, format!("cannot read EXR: {e}")))?;
        let layer = &img.layer_data;
        let chans = &layer.channel_data.list;
        let pick = ["Z", "depth", "D", "Y", "R"]
            .iter()
            .find_map(|n| chans.iter().find(|c| c.name.to_string() == *n))
            .or(if chans.len() == 1 {
                chans.first()
            } else {
                None
            })
            .ok_or_else(|| {
                let names: Vec<String> = chans.iter().map(|c| c.name.to_string()).collect();
                crate::error::Error::parse(
                    path,
                    0,
                    format!("no depth channel (Z, depth, D, Y or R) among {names:?}"),
                )
            })?;
        let depth: Vec<f32> = match &pick.sample_data {
            FlatSamples::F32(v) => v.clone(),
            FlatSamples::F16(v) => v.iter().map(|x| x.to_f32()).collect(),
            FlatSamples::U32(_) => {
                return Err(crate::error::Error::parse(
                    path,
                    0,
                    format!("channel {} holds integers, not float depth", pick.name),
                ))
            }
        };
        let (w, h) = (layer.size.0, layer.size.1);
        let depth = depth
            .into_iter()
            .map(|d| if d.is_finite() && d > 0.0 { d } else { 0.0 })
            .collect();
        Ok(DepthFrame {
            width: w,
            height: h,
            depth,
        })
    }

    /// Read a frame by extension: `.png` (with `scale`) or `.exr`.
    pub fn read(path: &Path, scale: f64) -> Result<DepthFrame> {
        match path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .as_deref()
        {
            Some("png") => DepthFrame::read_png(path, scale),
            Some("exr") => DepthFrame::read_exr(path),
            e => Err(Error::parse(
                path,
                0,
                format!("unknown depth frame extension {e:?} (expected .png or .exr)"),
            )),
        }
    }

    /// Read a frame with its camera the way depth recorders keep them: the intrinsics file
    /// ([`Intrinsics::file_for_frame`]: `intrinsics`, else `intrinsics.json` or Open3D's
    /// `intrinsic.json` beside the frame), else a sensor assumed by the frame's size, with
    /// a note. A PNG's depth scale is `depth_scale` when given (a flag), else the file's
    /// `depth_scale`, else 1000 units per metre; depths beyond the file's `depth_trunc`
    /// (metres) are dropped.
    pub fn read_with_camera(
        path: &Path,
        intrinsics: Option<&Path>,
        depth_scale: Option<f64>,
    ) -> Result<CameraFrame> {
        let file_path = Intrinsics::file_for_frame(path, intrinsics);
        let file = file_path
            .as_deref()
            .map(super::camera::CameraFile::read)
            .transpose()?;
        let scale = depth_scale
            .or(file.and_then(|f| f.depth_scale))
            .unwrap_or(1000.0);
        let mut frame = DepthFrame::read(path, scale)?;
        let mut notes = Vec::new();
        let intrinsics = match file {
            Some(f) => {
                if let Some(t) = f.depth_trunc_m {
                    let before = frame.valid_count();
                    for d in frame.depth.iter_mut() {
                        if f64::from(*d) > t {
                            *d = 0.0;
                        }
                    }
                    let dropped = before - frame.valid_count();
                    if dropped > 0 {
                        notes.push(format!(
                            "{}: {dropped} depths beyond the intrinsics file's depth_trunc {t} m dropped",
                            path.display()
                        ));
                    }
                }
                let k = f.intrinsics;
                if (k.width, k.height) != (frame.width, frame.height) {
                    return Err(Error::parse(
                        path,
                        0,
                        format!(
                            "the frame is {}x{} but its intrinsics {} are for {}x{}",
                            frame.width,
                            frame.height,
                            file_path.as_deref().unwrap_or(path).display(),
                            k.width,
                            k.height
                        ),
                    ));
                }
                k
            }
            None => {
                let (k, note) = Intrinsics::assumed_for_size(path, frame.width, frame.height)?;
                notes.push(note);
                k
            }
        };
        Ok(CameraFrame {
            frame,
            intrinsics,
            notes,
        })
    }

    /// Check the frame against its intrinsics and that it has readings.
    pub fn check(&self, path: &Path, k: &Intrinsics) -> Result<()> {
        if self.width != k.width || self.height != k.height {
            return Err(Error::parse(
                path,
                0,
                format!(
                    "frame is {}x{} but the intrinsics are for {}x{}",
                    self.width, self.height, k.width, k.height
                ),
            ));
        }
        if self.valid_count() == 0 {
            return Err(Error::parse(path, 0, "frame has no valid depth pixel"));
        }
        Ok(())
    }

    /// Back-project to a point cloud in the camera frame (mm), with per-point normals from
    /// neighbouring pixels (pointing towards the camera); `mask` (same size) keeps pixels.
    /// Also returns each point's pixel index.
    pub fn to_points(&self, k: &Intrinsics, mask: Option<&[bool]>) -> (Mesh, Vec<usize>) {
        let p = |u: usize, v: usize| -> Option<Vec3> {
            let d = self.at(u, v) as f64;
            (d > 0.0).then(|| k.ray(u as f64, v as f64) * (d * 1000.0))
        };
        let mut pts = Vec::new();
        let mut normals = Vec::new();
        let mut pix = Vec::new();
        for v in 0..self.height {
            for u in 0..self.width {
                let i = v * self.width + u;
                if mask.is_some_and(|m| !m[i]) {
                    continue;
                }
                let Some(c) = p(u, v) else { continue };
                let near = |du: isize, dv: isize| -> Option<Vec3> {
                    let (uu, vv) = (u as isize + du, v as isize + dv);
                    if uu < 0 || vv < 0 || uu >= self.width as isize || vv >= self.height as isize {
                        return None;
                    }
                    p(uu as usize, vv as usize).filter(|q| (q - c).norm() < 30.0)
                };
                let dx = match (near(1, 0), near(-1, 0)) {
                    (Some(a), Some(b)) => a - b,
                    (Some(a), None) => a - c,
                    (None, Some(b)) => c - b,
                    _ => Vec3::zeros(),
                };
                let dy = match (near(0, 1), near(0, -1)) {
                    (Some(a), Some(b)) => a - b,
                    (Some(a), None) => a - c,
                    (None, Some(b)) => c - b,
                    _ => Vec3::zeros(),
                };
                let mut n = crate::geometry::mesh::normalize_or_zero(dy.cross(&dx));
                if n.dot(&c) > 0.0 {
                    n = -n;
                }
                pts.push(c);
                normals.push(n);
                pix.push(i);
            }
        }
        (
            Mesh {
                positions: pts,
                normals: Some(normals),
                colors: None,
                faces: Vec::new(),
            },
            pix,
        )
    }
}

/// A depth frame with its camera ([`DepthFrame::read_with_camera`]).
#[derive(Clone, Debug)]
pub struct CameraFrame {
    pub frame: DepthFrame,
    pub intrinsics: Intrinsics,
    /// What was assumed or changed while reading (for the report's warnings).
    pub notes: Vec<String>,
}

/// Decode PNG bytes (`path` and `what` name them in errors) within the frame limits: sides
/// up to [`MAX_SIDE`], 1 GiB decoded.
fn decode_png_limited(path: &Path, bytes: &[u8], what: &str) -> Result<image::DynamicImage> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes));
    reader.set_format(image::ImageFormat::Png);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    reader
        .decode()
        .map_err(|e| Error::parse(path, 0, format!("cannot decode {what}: {e}")))
}

/// A person mask: one flag per pixel, row-major (`width * height`), true = person.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    pub width: usize,
    pub height: usize,
    pub person: Vec<bool>,
}

impl Mask {
    /// Read a mask image (PNG, any bit depth, grey or colour): a pixel is the person where
    /// any colour channel is non-zero (alpha is ignored), as segmentation masks and binary
    /// person masks are written.
    pub fn read_png(path: &Path) -> Result<Mask> {
        let bytes = crate::io::atomic::read_limited(path, 1 << 30)?;
        let rgb = decode_png_limited(path, &bytes, "the mask PNG")?.into_rgb16();
        let (width, height) = (rgb.width() as usize, rgb.height() as usize);
        let person = rgb.pixels().map(|p| p.0.iter().any(|&c| c != 0)).collect();
        Ok(Mask {
            width,
            height,
            person,
        })
    }

    /// Write the mask as an 8-bit grey PNG (255 = person, 0 = not).
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let data: Vec<u8> = self
            .person
            .iter()
            .map(|&b| if b { 255 } else { 0 })
            .collect();
        let img = image::GrayImage::from_raw(self.width as u32, self.height as u32, data)
            .ok_or_else(|| Error::invalid("mask size does not match its data"))?;
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Png)
            .map_err(|e| Error::invalid(format!("PNG encoding: {e}")))?;
        crate::io::atomic::write_bytes_atomic(path, buf.get_ref())
    }

    /// Pixels marked as the person.
    pub fn count(&self) -> usize {
        self.person.iter().filter(|&&b| b).count()
    }
}
