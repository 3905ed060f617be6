//! A z-buffer rasteriser for triangle meshes with per-vertex colours, orthographic views.

use super::font::Canvas;
use crate::geometry::Vec3;

/// A view direction for body pictures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From in front of the body (looking along +y), the body's left on the right.
    Front,
    /// From behind (looking along -y).
    Back,
    /// From the body's left side (looking along -x).
    Side,
}

/// Render `positions` (model frame: z up, facing -y) with `colors` into `canvas`, inside the
/// box (x0, y0, w, h) in pixels, with Lambert shading.
pub fn draw_mesh(
    canvas: &mut Canvas,
    positions: &[Vec3],
    faces: &[[u32; 3]],
    colors: &[[u8; 3]],
    view: View,
    rect: (usize, usize, usize, usize),
) {
    let (right, depth) = match view {
        View::Front => (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)),
        View::Back => (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(0.0, -1.0, 0.0)),
        View::Side => (Vec3::new(0.0, -1.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
    };
    let up = Vec3::new(0.0, 0.0, 1.0);
    let uv: Vec<(f64, f64, f64)> = positions
        .iter()
        .map(|p| (p.dot(&right), p.dot(&up), p.dot(&depth)))
        .collect();
    let (mut lo_u, mut hi_u, mut lo_v, mut hi_v) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(u, v, _) in &uv {
        lo_u = lo_u.min(u);
        hi_u = hi_u.max(u);
        lo_v = lo_v.min(v);
        hi_v = hi_v.max(v);
    }
    let (x0, y0, w, h) = rect;
    let s = ((w as f64 - 4.0) / (hi_u - lo_u).max(1e-9))
        .min((h as f64 - 4.0) / (hi_v - lo_v).max(1e-9));
    let cu = 0.5 * (lo_u + hi_u);
    let cv = 0.5 * (lo_v + hi_v);
    let to_px = |u: f64, v: f64| {
        (
            x0 as f64 + w as f64 / 2.0 + (u - cu) * s,
            y0 as f64 + h as f64 / 2.0 - (v - cv) * s,
        )
    };
    let mut zbuf = vec![f64::INFINITY; w * h];
    for f in faces {
        let p: Vec<(f64, f64, f64)> = f.iter().map(|&i| uv[i as usize]).collect();
        let q: Vec<(f64, f64)> = p.iter().map(|&(u, v, _)| to_px(u, v)).collect();
        let a = positions[f[0] as usize];
        let n = (positions[f[1] as usize] - a).cross(&(positions[f[2] as usize] - a));
        let shade = 0.35 + 0.65 * (n.normalize().dot(&depth)).abs().min(1.0);
        let area = (q[1].0 - q[0].0) * (q[2].1 - q[0].1) - (q[2].0 - q[0].0) * (q[1].1 - q[0].1);
        if area.abs() < 1e-9 {
            continue;
        }
        let minx = q
            .iter()
            .map(|t| t.0)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(x0 as f64) as usize;
        let maxx = q
            .iter()
            .map(|t| t.0)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min((x0 + w - 1) as f64) as usize;
        let miny = q
            .iter()
            .map(|t| t.1)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(y0 as f64) as usize;
        let maxy = q
            .iter()
            .map(|t| t.1)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min((y0 + h - 1) as f64) as usize;
        for y in miny..=maxy {
            for x in minx..=maxx {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((q[1].0 - px) * (q[2].1 - py) - (q[2].0 - px) * (q[1].1 - py)) / area;
                let w1 = ((q[2].0 - px) * (q[0].1 - py) - (q[0].0 - px) * (q[2].1 - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p[0].2 + w1 * p[1].2 + w2 * p[2].2;
                let zi = (y - y0) * w + (x - x0);
                if z < zbuf[zi] {
                    zbuf[zi] = z;
                    let c: [f64; 3] = std::array::from_fn(|k| {
                        w0 * colors[f[0] as usize][k] as f64
                            + w1 * colors[f[1] as usize][k] as f64
                            + w2 * colors[f[2] as usize][k] as f64
                    });
                    canvas.put(
                        x as i64,
                        y as i64,
                        c.map(|v| (v * shade).clamp(0.0, 255.0) as u8),
                    );
                }
            }
        }
    }
}
