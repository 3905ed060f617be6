//! What a fit is fitted to: a frame's points and normals, its landmarks and floor, and the
//! depth image around the person (mm, the frame's coordinates).

use super::*;

/// Data for one frame (a depth view or a full scan), in that frame's coordinates (mm).
pub struct FrameTarget {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub(super) index: PointIndex,
    /// True for a sensor view in camera coordinates (sensor at the origin, looking along +z):
    /// then only model vertices the sensor can see are matched.
    pub sensor_view: bool,
    /// Landmarks: (model vertex, position mm).
    pub landmarks: Vec<(u32, Vec3)>,
    /// The floor the person stands on, `(n, d)`: height above it `n·p - d` (mm, `n` unit,
    /// pointing up). With `FitOptions::floor_weight` the model's soles are held on it.
    pub floor: Option<(Vec3, f64)>,
    /// The depth image the points came from, when they came from one: what the sensor saw
    /// around the person, for the silhouette terms (`FitOptions::free_space_weight`,
    /// `FitOptions::outline_weight`). None for a point cloud.
    pub image: Option<PixelGrid>,
}

/// A depth image around a frame's data points (the person's pixels): which point each
/// pixel holds, the depth the sensor read there, for each pixel where it read something
/// other than the person (free space up to that depth) the nearest pixel that is the
/// person's or has no reading, and the person's silhouette pixels.
pub struct PixelGrid {
    pub intrinsics: crate::sensor::camera::Intrinsics,
    /// Per pixel (row-major), the index of its data point, `u32::MAX` for none.
    pub(super) point_of: Vec<u32>,
    /// Per pixel, its depth (mm; 0 without a reading).
    pub(super) depth_mm: Vec<f32>,
    /// Per pixel, the nearest pixel that is not free (itself when it is not), within
    /// [`FREE_SPACE_REACH_PX`]; `u32::MAX` beyond.
    pub(super) nearest_held: Vec<u32>,
    /// Pixels of the person's points with a 4-neighbour in the image that is not the
    /// person's: the silhouette the data reach.
    pub(super) boundary: Vec<u32>,
}

impl PixelGrid {
    /// The grid of `pixels` (each data point's pixel index, row-major) in the depth image
    /// `depth_mm` (mm, 0 without a reading; row-major, `k.width * k.height`, missing values
    /// read as no reading).
    pub fn new(
        k: crate::sensor::camera::Intrinsics,
        pixels: &[usize],
        depth_mm: &[f32],
    ) -> PixelGrid {
        let (w, h) = (k.width, k.height);
        let mut point_of = vec![u32::MAX; w * h];
        for (j, &p) in pixels.iter().enumerate() {
            if p < point_of.len() {
                point_of[p] = j as u32;
            }
        }
        // Multi-source breadth-first search from the held pixels (the person's, or no
        // reading), 8-neighbours, each pixel taking its first-reached source.
        let mut nearest_held = vec![u32::MAX; w * h];
        let mut dist = vec![u16::MAX; w * h];
        let mut queue = std::collections::VecDeque::new();
        for i in 0..w * h {
            if point_of[i] != u32::MAX || depth_mm.get(i).is_none_or(|&d| d <= 0.0) {
                nearest_held[i] = i as u32;
                dist[i] = 0;
                queue.push_back(i);
            }
        }
        while let Some(i) = queue.pop_front() {
            if dist[i] as usize >= FREE_SPACE_REACH_PX {
                continue;
            }
            let (u, v) = ((i % w) as isize, (i / w) as isize);
            for (du, dv) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, 1),
                (-1, 1),
                (1, -1),
            ] {
                let (uu, vv) = (u + du, v + dv);
                if uu < 0 || vv < 0 || uu >= w as isize || vv >= h as isize {
                    continue;
                }
                let j = vv as usize * w + uu as usize;
                if dist[j] == u16::MAX {
                    dist[j] = dist[i] + 1;
                    nearest_held[j] = nearest_held[i];
                    queue.push_back(j);
                }
            }
        }
        let mut boundary = Vec::new();
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                if point_of[i] == u32::MAX {
                    continue;
                }
                // Beyond the image's edge is not known to be free: a body cut off by the
                // frame has no silhouette there.
                let out = |uu: isize, vv: isize| {
                    uu >= 0
                        && vv >= 0
                        && uu < w as isize
                        && vv < h as isize
                        && point_of[vv as usize * w + uu as usize] == u32::MAX
                };
                let (ui, vi) = (u as isize, v as isize);
                if out(ui - 1, vi) || out(ui + 1, vi) || out(ui, vi - 1) || out(ui, vi + 1) {
                    boundary.push(i as u32);
                }
            }
        }
        PixelGrid {
            intrinsics: k,
            point_of,
            depth_mm: (0..w * h)
                .map(|i| depth_mm.get(i).copied().unwrap_or(0.0))
                .collect(),
            nearest_held,
            boundary,
        }
    }

    /// The pixel `p` (camera frame, mm) projects to, if inside the image.
    pub(super) fn pixel(&self, p: &Vec3) -> Option<usize> {
        let k = &self.intrinsics;
        let (u, v) = k.project(p)?;
        let (u, v) = (u.round(), v.round());
        if u < 0.0 || v < 0.0 || u >= k.width as f64 || v >= k.height as f64 {
            return None;
        }
        Some(v as usize * k.width + u as usize)
    }
}

impl FrameTarget {
    /// A frame from points and normals (same length, at least 100 points).
    pub fn new(points: Vec<Vec3>, normals: Vec<Vec3>, sensor_view: bool) -> Result<FrameTarget> {
        if points.len() < 100 || normals.len() != points.len() {
            return Err(Error::invalid(format!(
                "a fit needs at least 100 points with normals, got {}",
                points.len()
            )));
        }
        if points.iter().any(|p| !crate::geometry::mesh::all_finite(p)) {
            return Err(Error::invalid("fit target has non-finite points"));
        }
        let index = PointIndex::new(&points)?;
        Ok(FrameTarget {
            points,
            normals,
            index,
            sensor_view,
            landmarks: Vec::new(),
            floor: None,
            image: None,
        })
    }

    /// The data point nearest to `q`: its index and distance (mm).
    pub fn nearest(&self, q: &Vec3) -> (usize, f64) {
        self.index.nearest(q)
    }

    /// The data's surface noise (mm): the median, over every 7th point, of the RMS distance
    /// of its 32 nearest neighbours from their best-fitting plane. Close below the s.d. of
    /// noise along the normal while that is small against the neighbourhood (3 mm on a 4 mm
    /// grid: 2.6), growing more slowly beyond (8 mm: 5.0); figures on Kinect frames in
    /// BENCHMARKS.md, "Reconstruction defaults".
    pub fn surface_noise_mm(&self) -> f64 {
        let mut r: Vec<f64> = self
            .points
            .iter()
            .step_by(7)
            .map(|p| {
                let nb: Vec<Vec3> = self
                    .index
                    .nearest_n(p, 32)
                    .into_iter()
                    .map(|(i, _)| self.points[i])
                    .collect();
                let (_, e) = crate::geometry::pca::principal_axes(&nb, 1);
                e.eigenvalues.min().max(0.0).sqrt()
            })
            .collect();
        r.sort_by(f64::total_cmp);
        r[r.len() / 2]
    }
}

/// The noise a depth lattice adds (mm): a sensor that reads depths only on a lattice (a
/// Kinect v1: raw disparity in integer units, depths 18 mm apart at 2.5 m, 26 mm at 3 m)
/// errs uniformly within a step, s.d. step / sqrt(12). The step is the median gap between
/// consecutive lattice depths: the distinct depths (`z`, mm, to 0.01 mm) of `points` that at
/// least 3 of them and 1 in 2,000 share (a flying pixel's depth between two surfaces is its
/// own). 0 for depths that are not quantised (an EXR frame's, a cloud's); a 16-bit PNG's mm
/// steps read 0.29. A neighbourhood's plane spread ([`FrameTarget::surface_noise_mm`])
/// misses the lattice wherever the neighbourhood lies within one step: on Kinect v1 frames
/// beyond 3 m it reads 0.
pub fn depth_lattice_noise_mm(points: &[Vec3]) -> f64 {
    let mut z: Vec<i64> = points
        .iter()
        .filter(|p| p.z.is_finite())
        .map(|p| (p.z * 100.0).round() as i64)
        .collect();
    z.sort_unstable();
    let least = (z.len() / 2000).max(3);
    let levels: Vec<i64> = z
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() >= least)
        .map(|run| run[0])
        .collect();
    let mut gaps: Vec<i64> = levels.windows(2).map(|w| w[1] - w[0]).collect();
    if gaps.is_empty() {
        return 0.0;
    }
    gaps.sort_unstable();
    gaps[gaps.len() / 2] as f64 / 100.0 / 12f64.sqrt()
}
