//! Depth previews: a depth frame as a colour PNG (near red, far blue, no reading black).

use super::depth::DepthFrame;
use crate::error::{Error, Result};
use std::path::Path;

/// A perceptual rainbow (a polynomial fit of "turbo"), `t` in [0, 1].
pub fn colormap(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let r = 0.1357 + t * (4.5974 - t * (42.3277 - t * (130.5887 - t * (150.5666 - t * 58.1375))));
    let g = 0.0914 + t * (2.1856 + t * (4.8052 - t * (14.0195 - t * (4.2109 + t * 2.7747))));
    let b = 0.1067 + t * (12.5925 - t * (60.1097 - t * (109.0745 - t * (88.5066 - t * 26.8183))));
    [r, g, b].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Colour a depth frame between `near` and `far` metres (None: the valid range), optionally
/// tinting pixels outside `mask` dark.
pub fn depth_rgb(f: &DepthFrame, range: Option<(f32, f32)>, mask: Option<&[bool]>) -> Vec<u8> {
    let valid: Vec<f32> = f.depth.iter().copied().filter(|&d| d > 0.0).collect();
    let (lo, hi) = range.unwrap_or_else(|| {
        let lo = valid.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = valid.iter().copied().fold(0.0, f32::max);
        (lo, hi.max(lo + 1e-3))
    });
    let mut out = Vec::with_capacity(f.depth.len() * 3);
    for (i, &d) in f.depth.iter().enumerate() {
        if d <= 0.0 {
            out.extend_from_slice(&[0, 0, 0]);
            continue;
        }
        let t = ((d - lo) / (hi - lo)) as f64;
        let mut c = colormap(1.0 - t);
        if mask.is_some_and(|m| !m[i]) {
            c = c.map(|x| x / 4);
        }
        out.extend_from_slice(&c);
    }
    out
}

/// Write an RGB image (row-major, 3 bytes per pixel) as PNG, atomically.
pub fn write_rgb_png(path: &Path, width: usize, height: usize, rgb: Vec<u8>) -> Result<()> {
    let img = image::RgbImage::from_raw(width as u32, height as u32, rgb)
        .ok_or_else(|| Error::invalid("image size does not match its data"))?;
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, image::ImageFormat::Png)
        .map_err(|e| Error::invalid(format!("PNG encoding: {e}")))?;
    crate::io::atomic::write_bytes_atomic(path, buf.get_ref())
}
