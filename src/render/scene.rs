//! An orbit camera and a z-buffered software renderer for triangle meshes (per-vertex colours,
//! flat Lambert shading) and point clouds (square splats). The heat maps of `evaluate` and the
//! 3D view of `bodyfit view` both draw through [`RenderTarget`], so the pictures match.
//!
//! Projection is orthographic. World frame: z up (the model's frame); a camera looks along
//! `forward`, with `right` and `up` spanning the image plane (image x right, image y down).

use super::font::Canvas;
use crate::geometry::Vec3;

/// A preset view direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From in front of the body (looking along +y), the body's left on the right.
    Front,
    /// From behind (looking along -y).
    Back,
    /// From the body's left side (looking along -x).
    Side,
}

impl View {
    /// (yaw, pitch) in radians of this preset.
    pub fn angles(self) -> (f64, f64) {
        match self {
            View::Front => (0.0, 0.0),
            View::Back => (std::f64::consts::PI, 0.0),
            View::Side => (-std::f64::consts::FRAC_PI_2, 0.0),
        }
    }
}

/// An orthographic camera orbiting `target`.
///
/// - `yaw`: rotation about the world z axis (radians; 0 looks along +y);
/// - `pitch`: elevation (radians; positive looks down from above), clamped to +-89 degrees;
/// - `half_height_mm`: half the world height (mm) the image shows (zoom).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    pub yaw: f64,
    pub pitch: f64,
    pub half_height_mm: f64,
}

impl OrbitCamera {
    /// The camera's (right, up, forward) unit vectors in the world frame.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let forward = Vec3::new(sy * cp, cy * cp, -sp);
        let right = Vec3::new(cy, -sy, 0.0);
        let up = right.cross(&forward);
        (right, up, forward)
    }

    /// A camera looking from `view` that fits `points` (world, mm) into a `width` x `height`
    /// pixel image with a 2-pixel margin; a default camera when `points` is empty.
    pub fn fit(view: View, points: &[Vec3], width: usize, height: usize) -> OrbitCamera {
        let (yaw, pitch) = view.angles();
        let mut cam = OrbitCamera {
            target: Vec3::zeros(),
            yaw,
            pitch,
            half_height_mm: 1000.0,
        };
        cam.fit_to(points, width, height);
        cam
    }

    /// Keep the direction, re-centre and zoom so that `points` fill the image.
    pub fn fit_to(&mut self, points: &[Vec3], width: usize, height: usize) {
        let (r, u, f) = self.basis();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            let c = [p.dot(&r), p.dot(&u), p.dot(&f)];
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        if !lo[0].is_finite() {
            return;
        }
        let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        self.target = r * mid[0] + u * mid[1] + f * mid[2];
        let s = ((width as f64 - 4.0).max(1.0) / (hi[0] - lo[0]).max(1e-9))
            .min((height as f64 - 4.0).max(1.0) / (hi[1] - lo[1]).max(1e-9));
        self.half_height_mm = height as f64 / (2.0 * s);
    }

    /// Rotate by `d_yaw` and `d_pitch` radians (pitch clamped to +-89 degrees).
    pub fn orbit(&mut self, d_yaw: f64, d_pitch: f64) {
        self.yaw = (self.yaw + d_yaw).rem_euclid(std::f64::consts::TAU);
        let lim = 89f64.to_radians();
        self.pitch = (self.pitch + d_pitch).clamp(-lim, lim);
    }

    /// Move the target by (`dx`, `dy`) pixels of an image `height` pixels tall (image y down).
    pub fn pan(&mut self, dx: f64, dy: f64, height: usize) {
        let (r, u, _) = self.basis();
        let mm_per_px = 2.0 * self.half_height_mm / height.max(1) as f64;
        self.target -= r * (dx * mm_per_px) - u * (dy * mm_per_px);
    }

    /// Zoom in by `factor` (> 1 shows less of the world).
    pub fn zoom(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.half_height_mm = (self.half_height_mm / factor).clamp(1.0, 1e6);
        }
    }

    /// Project world points into pixel coordinates of a `width` x `height` image:
    /// (x, y, depth) with depth in mm along `forward` (smaller is nearer).
    pub fn project(&self, points: &[Vec3], width: usize, height: usize) -> Vec<[f32; 3]> {
        let (r, u, f) = self.basis();
        let s = height as f64 / (2.0 * self.half_height_mm);
        let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
        points
            .iter()
            .map(|p| {
                let d = p - self.target;
                [
                    (cx + d.dot(&r) * s) as f32,
                    (cy - d.dot(&u) * s) as f32,
                    d.dot(&f) as f32,
                ]
            })
            .collect()
    }
}

/// An RGB image with a depth buffer.
pub struct RenderTarget {
    pub canvas: Canvas,
    /// Depth (mm along the camera's forward axis) per pixel; infinity where nothing is drawn.
    pub depth: Vec<f32>,
}

impl RenderTarget {
    /// A `width` x `height` target filled with `background`.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> RenderTarget {
        RenderTarget {
            canvas: Canvas::new(width, height, background),
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Fill with `background` and clear the depth buffer (keeps the size).
    pub fn clear(&mut self, background: [u8; 3]) {
        for px in self.canvas.rgb.chunks_exact_mut(3) {
            px.copy_from_slice(&background);
        }
        self.depth.fill(f32::INFINITY);
    }

    /// Run `draw(y_lo, y_hi, rgb, depth)` on bands of rows in parallel, a few bands per
    /// core: rows `y_lo..y_hi` (exclusive), their RGB bytes (`(y_hi - y_lo) * width * 3`)
    /// and depths (`(y_hi - y_lo) * width`), row-major from row `y_lo`.
    fn par_bands<F>(&mut self, draw: F)
    where
        F: Fn(usize, usize, &mut [u8], &mut [f32]) + Sync + Send,
    {
        use rayon::prelude::*;
        let w = self.canvas.width;
        let bands = 4 * rayon::current_num_threads().max(1);
        let rows = self.canvas.height.div_ceil(bands).max(8);
        self.canvas
            .rgb
            .par_chunks_mut(rows * w * 3)
            .zip(self.depth.par_chunks_mut(rows * w))
            .enumerate()
            .for_each(|(band, (rgb, depth))| {
                let y_lo = band * rows;
                draw(y_lo, y_lo + depth.len() / w, rgb, depth)
            });
    }

    /// Draw a triangle mesh: `positions` (N, world mm), `faces` (F), `colors` (N, RGB),
    /// flat-shaded with `0.35 + 0.65 |n . forward|`. Rows are drawn in parallel bands; the
    /// result does not depend on the number of threads.
    pub fn draw_mesh(
        &mut self,
        camera: &OrbitCamera,
        positions: &[Vec3],
        faces: &[[u32; 3]],
        colors: &[[u8; 3]],
    ) {
        use rayon::prelude::*;
        let (w, h) = (self.canvas.width, self.canvas.height);
        let q = camera.project(positions, w, h);
        let (_, _, fwd) = camera.basis();
        // Triangle setup: projected corners, 1 / signed area, shade, pixel bounds.
        struct Tri {
            p: [[f32; 3]; 3],
            inv: f32,
            shade: f32,
            colors: [[f32; 3]; 3],
            bx: (f32, f32),
            by: (f32, f32),
        }
        let tris: Vec<Tri> = faces
            .par_iter()
            .filter_map(|f| {
                let [a, b, c] = f.map(|i| q[i as usize]);
                let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
                if area.abs() < 1e-9 {
                    return None;
                }
                let n = crate::geometry::mesh::face_cross(positions, f);
                let len = n.norm();
                if len == 0.0 {
                    return None;
                }
                let bx = (
                    a[0].min(b[0]).min(c[0]).floor().max(0.0),
                    a[0].max(b[0]).max(c[0]).ceil().min(w as f32 - 1.0),
                );
                let by = (
                    a[1].min(b[1]).min(c[1]).floor().max(0.0),
                    a[1].max(b[1]).max(c[1]).ceil().min(h as f32 - 1.0),
                );
                if bx.0 > bx.1 || by.0 > by.1 {
                    return None;
                }
                Some(Tri {
                    p: [a, b, c],
                    inv: 1.0 / area,
                    shade: (0.35 + 0.65 * (n.dot(&fwd) / len).abs().min(1.0)) as f32,
                    colors: f.map(|i| colors[i as usize].map(f32::from)),
                    bx,
                    by,
                })
            })
            .collect();
        self.par_bands(|y_lo, y_hi, rgb, depth| {
            for t in &tris {
                let (y0, y1) = (t.by.0 as usize, t.by.1 as usize);
                if y1 < y_lo || y0 >= y_hi {
                    continue;
                }
                let [a, b, c] = t.p;
                // Barycentric weights are affine in px along a row:
                // w_k = o_k + s_k px; the row's span is where all three are >= 0.
                let s0 = (b[1] - c[1]) * t.inv;
                let s1 = (c[1] - a[1]) * t.inv;
                for y in y0.max(y_lo)..=y1.min(y_hi - 1) {
                    let py = y as f32 + 0.5;
                    let o0 = (b[0] * (c[1] - py) - c[0] * (b[1] - py)) * t.inv;
                    let o1 = (c[0] * (a[1] - py) - a[0] * (c[1] - py)) * t.inv;
                    let (o2, s2) = (1.0 - o0 - o1, -s0 - s1);
                    let (mut lo, mut hi) = (t.bx.0 + 0.5, t.bx.1 + 0.5);
                    for (o, s) in [(o0, s0), (o1, s1), (o2, s2)] {
                        if s > 0.0 {
                            lo = lo.max(-o / s);
                        } else if s < 0.0 {
                            hi = hi.min(-o / s);
                        } else if o < 0.0 {
                            hi = f32::NEG_INFINITY;
                        }
                    }
                    if lo > hi {
                        continue;
                    }
                    let xs = ((lo - 0.5).ceil().max(t.bx.0)) as usize;
                    let xe = ((hi - 0.5).floor().min(t.bx.1)) as usize;
                    let row = (y - y_lo) * w;
                    for x in xs..=xe {
                        let px = x as f32 + 0.5;
                        let (w0, w1) = (o0 + s0 * px, o1 + s1 * px);
                        let w2 = 1.0 - w0 - w1;
                        let z = w0 * a[2] + w1 * b[2] + w2 * c[2];
                        let zi = row + x;
                        if z < depth[zi] {
                            depth[zi] = z;
                            let px = &mut rgb[zi * 3..zi * 3 + 3];
                            for (k, out) in px.iter_mut().enumerate() {
                                let v = (w0 * t.colors[0][k]
                                    + w1 * t.colors[1][k]
                                    + w2 * t.colors[2][k])
                                    * t.shade;
                                *out = v.clamp(0.0, 255.0) as u8;
                            }
                        }
                    }
                }
            }
        });
    }

    /// Draw a point cloud: `points` (M, world mm) as `size` x `size` pixel squares with
    /// `colors` (M, RGB, or one colour for all when `colors` has one entry). Points are
    /// binned into bands of rows drawn in parallel, as [`Self::draw_mesh`]; drawing is
    /// fastest when nearby points are near in the list (see [`coherent_order`]).
    pub fn draw_points(
        &mut self,
        camera: &OrbitCamera,
        points: &[Vec3],
        colors: &[[u8; 3]],
        size: usize,
    ) {
        use rayon::prelude::*;
        let (w, h) = (self.canvas.width as i32, self.canvas.height as i32);
        let size = size.clamp(1, 64) as i32;
        let half = (size - 1) / 2;
        // Project in parallel to the top-left pixel of each square and its depth; points off
        // the image or not finite are dropped (y = i32::MIN).
        let (r, u, f) = camera.basis();
        let sc = h as f64 / (2.0 * camera.half_height_mm);
        let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
        let tgt = camera.target;
        let squares: Vec<(i32, i32, f32)> = points
            .par_iter()
            .map(|p| {
                let d = p - tgt;
                let (x, y) = (cx + d.dot(&r) * sc, cy - d.dot(&u) * sc);
                let ok =
                    x.is_finite() && y.is_finite() && x > -1e6 && x < 1e6 && y > -1e6 && y < 1e6;
                if !ok {
                    return (0, i32::MIN, 0.0);
                }
                let (x0, y0) = (x.floor() as i32 - half, y.floor() as i32 - half);
                if x0 + size <= 0 || x0 >= w || y0 + size <= 0 || y0 >= h {
                    return (0, i32::MIN, 0.0);
                }
                (x0, y0, d.dot(&f) as f32)
            })
            .collect();
        self.par_bands(|y_lo, y_hi, rgb, depth| {
            let (y_lo, y_hi) = (y_lo as i32, y_hi as i32);
            for (i, &(x0, y0, z)) in squares.iter().enumerate() {
                if y0 >= y_hi || y0 + size <= y_lo {
                    continue;
                }
                let c = if colors.len() == 1 {
                    colors[0]
                } else {
                    colors[i]
                };
                for y in y0.max(y_lo)..(y0 + size).min(y_hi) {
                    let row = ((y - y_lo) * w) as usize;
                    for x in x0.max(0)..(x0 + size).min(w) {
                        let zi = row + x as usize;
                        if z < depth[zi] {
                            depth[zi] = z;
                            rgb[zi * 3..zi * 3 + 3].copy_from_slice(&c);
                        }
                    }
                }
            }
        });
    }

    /// Copy the drawn pixels (finite depth) into `canvas` with this target's top-left corner
    /// at (`x0`, `y0`).
    pub fn blit_drawn(&self, canvas: &mut Canvas, x0: i64, y0: i64) {
        let w = self.canvas.width;
        for (i, &z) in self.depth.iter().enumerate() {
            if z.is_finite() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                let o = i * 3;
                let c = [
                    self.canvas.rgb[o],
                    self.canvas.rgb[o + 1],
                    self.canvas.rgb[o + 2],
                ];
                canvas.put(x0 + x, y0 + y, c);
            }
        }
    }
}

/// An order of `points` (world, mm) in which neighbours in space are mostly neighbours in
/// the list (Morton order on a grid of 2^10 cells per axis over the bounding box), so that drawing
/// them touches the image and depth buffer coherently: a random-order 200k-point cloud draws
/// several times slower than the same cloud in this order.
pub fn coherent_order(points: &[Vec3]) -> Vec<usize> {
    let Some((lo, hi)) = crate::geometry::mesh::bounds(points) else {
        return (0..points.len()).collect();
    };
    let ext = (hi - lo).max().max(1e-9);
    let spread = |v: u64| {
        // Spread the low 10 bits of v to every third bit.
        let mut x = v & 0x3ff;
        x = (x | (x << 16)) & 0x0300_00ff;
        x = (x | (x << 8)) & 0x0300_f00f;
        x = (x | (x << 4)) & 0x030c_30c3;
        x = (x | (x << 2)) & 0x0924_9249;
        x
    };
    let key = |p: &Vec3| {
        let c = (p - lo) / ext * 1023.0;
        let q = |v: f64| {
            if v.is_finite() {
                v.clamp(0.0, 1023.0) as u64
            } else {
                0
            }
        };
        spread(q(c.x)) | (spread(q(c.y)) << 1) | (spread(q(c.z)) << 2)
    };
    let mut idx: Vec<usize> = (0..points.len()).collect();
    let keys: Vec<u64> = points.iter().map(key).collect();
    idx.sort_by_key(|&i| keys[i]);
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_the_model_frame() {
        // Front: right = +x (the body's left on the image's right), up = +z, forward = +y.
        let c = OrbitCamera::fit(View::Front, &[], 10, 10);
        let (r, u, f) = c.basis();
        assert!((r - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((u - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
        assert!((f - Vec3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        // Side: looking along -x; a right-handed image (right x up = -forward).
        let c = OrbitCamera::fit(View::Side, &[], 10, 10);
        let (r, u, f) = c.basis();
        assert!((f - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((r.cross(&u) + f).norm() < 1e-12);
    }

    #[test]
    fn fit_puts_points_inside_the_image_and_orbit_keeps_the_target() {
        let pts = vec![
            Vec3::new(-100.0, 0.0, 0.0),
            Vec3::new(100.0, 50.0, 1700.0),
            Vec3::new(0.0, -30.0, 900.0),
        ];
        let mut c = OrbitCamera::fit(View::Front, &pts, 200, 400);
        let q = c.project(&pts, 200, 400);
        let ys: Vec<f32> = q.iter().map(|p| p[1]).collect();
        // Tall body: height fills 400 - 4 pixels.
        let span = ys.iter().cloned().fold(f32::MIN, f32::max)
            - ys.iter().cloned().fold(f32::MAX, f32::min);
        assert!((span - 396.0).abs() < 0.01, "{span}");
        assert!(q.iter().all(|p| p[0] >= 0.0 && p[0] <= 200.0));
        // Orbiting about the target keeps the target at the image centre.
        let t = c.target;
        c.orbit(0.7, 0.3);
        let tq = c.project(&[t], 200, 400)[0];
        assert!((tq[0] - 100.0).abs() < 1e-3 && (tq[1] - 200.0).abs() < 1e-3);
        // Pan by 10 px moves the target's image by -10 px... so the scene by +10 px.
        let before = c.project(&pts, 200, 400)[0];
        c.pan(10.0, -5.0, 400);
        let after = c.project(&pts, 200, 400)[0];
        assert!((after[0] - before[0] - 10.0).abs() < 1e-3);
        assert!((after[1] - before[1] + 5.0).abs() < 1e-3);
    }

    #[test]
    fn coherent_order_is_a_permutation_and_drawing_does_not_depend_on_it() {
        let mut rng = crate::rng::Rng::new(3);
        let pts: Vec<Vec3> = (0..5000)
            .map(|_| {
                Vec3::new(
                    rng.range(-300.0, 300.0),
                    rng.range(-100.0, 100.0),
                    rng.range(0.0, 1800.0),
                )
            })
            .collect();
        let cols: Vec<[u8; 3]> = (0..pts.len())
            .map(|i| [(i % 251) as u8, (i % 7) as u8, 9])
            .collect();
        let order = coherent_order(&pts);
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..pts.len()).collect::<Vec<_>>());
        let cam = OrbitCamera::fit(View::Side, &pts, 120, 333);
        let mut a = RenderTarget::new(120, 333, [0, 0, 0]);
        a.draw_points(&cam, &pts, &cols, 3);
        let p2: Vec<Vec3> = order.iter().map(|&i| pts[i]).collect();
        let c2: Vec<[u8; 3]> = order.iter().map(|&i| cols[i]).collect();
        let mut b = RenderTarget::new(120, 333, [0, 0, 0]);
        b.draw_points(&cam, &p2, &c2, 3);
        // Same depth everywhere (ties in colour may differ only where two points have
        // exactly equal depth, which random points do not).
        assert_eq!(a.depth, b.depth);
        assert_eq!(a.canvas.rgb, b.canvas.rgb);
        // Squares crossing band borders are drawn whole: a brute-force reference.
        let q = cam.project(&pts, 120, 333);
        let mut depth = vec![f32::INFINITY; 120 * 333];
        for p in &q {
            let (x0, y0) = (p[0].floor() as i64 - 1, p[1].floor() as i64 - 1);
            for y in y0.max(0)..(y0 + 3).min(333) {
                for x in x0.max(0)..(x0 + 3).min(120) {
                    let i = (y * 120 + x) as usize;
                    depth[i] = depth[i].min(p[2]);
                }
            }
        }
        assert_eq!(a.depth, depth);
    }

    #[test]
    fn nearer_surface_wins_the_depth_test() {
        // Two squares facing the camera, the red one nearer.
        let quad = |y: f64| {
            vec![
                Vec3::new(-10.0, y, -10.0),
                Vec3::new(10.0, y, -10.0),
                Vec3::new(10.0, y, 10.0),
                Vec3::new(-10.0, y, 10.0),
            ]
        };
        let mut pos = quad(5.0);
        pos.extend(quad(-5.0));
        let faces = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let mut colors = vec![[0, 0, 255]; 4];
        colors.extend(vec![[255, 0, 0]; 4]);
        let cam = OrbitCamera::fit(View::Front, &pos, 50, 50);
        let mut t = RenderTarget::new(50, 50, [0, 0, 0]);
        t.draw_mesh(&cam, &pos, &faces, &colors);
        let c = &t.canvas.rgb[(25 * 50 + 25) * 3..(25 * 50 + 25) * 3 + 3];
        assert_eq!(c, &[255, 0, 0]);
        // Seen from the back, blue is in front.
        let cam = OrbitCamera::fit(View::Back, &pos, 50, 50);
        t.clear([0, 0, 0]);
        t.draw_mesh(&cam, &pos, &faces, &colors);
        let c = &t.canvas.rgb[(25 * 50 + 25) * 3..(25 * 50 + 25) * 3 + 3];
        assert_eq!(c, &[0, 0, 255]);
        // A point in front of the red square shows; one behind the blue does not.
        let cam = OrbitCamera::fit(View::Front, &pos, 50, 50);
        t.draw_points(&cam, &[Vec3::new(0.0, -20.0, 0.0)], &[[0, 255, 0]], 3);
        let c = &t.canvas.rgb[(25 * 50 + 25) * 3..(25 * 50 + 25) * 3 + 3];
        assert_eq!(c, &[0, 255, 0]);
        t.draw_points(&cam, &[Vec3::new(0.0, 20.0, 5.0)], &[[9, 9, 9]], 1);
        assert!(t.canvas.rgb.chunks(3).all(|p| p != [9, 9, 9]));
    }
}
