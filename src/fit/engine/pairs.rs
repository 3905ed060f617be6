//! Correspondences: the model-to-data and data-to-model pairs of one frame, merged per
//! vertex into quadratic terms, with the floor's pairs.

use super::*;

/// What the pairs of one fit use besides the model and the frame, built once per fit.
pub(super) struct PairAids {
    /// With `FitOptions::surface_pairs`.
    pub(super) rings: Option<Rings>,
    /// With a silhouette weight, in a shape stage, for frames with a depth image.
    pub(super) silhouette: Option<Silhouette>,
    /// The vertices (the fit's stride) of the hands it does not match (`FitOptions::hands`)
    /// on the sides `FitOptions::held_hands_absorb` names: they take their own data points.
    pub(super) sinks: Vec<u32>,
    /// Per vertex (empty when no side absorbs): the end of an absorbing side's forearm
    /// ([`wrist_band`]), which takes no data-to-model pairs.
    pub(super) wrist_band: Vec<bool>,
}

impl PairAids {
    /// For a fit of `frames` with `opts` freeing `free`, whose vertices are `usable`. The
    /// silhouette terms only if one is on, the stage fits the shape and some frame has its
    /// depth image.
    pub(super) fn new(
        model: &SScape,
        frames: &[FrameTarget],
        usable: &[u32],
        opts: &FitOptions,
        free: Free,
    ) -> PairAids {
        // Every hand's vertices at the fit's stride; those not usable are the held hands'.
        let outline = usable_vertices(model, opts.vertex_stride, [true; 2]);
        let held_hands: Vec<u32> = outline
            .iter()
            .copied()
            .filter(|i| usable.binary_search(i).is_err())
            .collect();
        let on = opts.free_space_weight > 0.0 || opts.outline_weight > 0.0;
        let silhouette = (on && free == Free::All && frames.iter().any(|f| f.image.is_some()))
            .then(|| Silhouette::new(model, usable, outline, &held_hands));
        let sinks: Vec<u32> = held_hands
            .iter()
            .copied()
            .filter(|&i| opts.held_hands_absorb[hand_side(model, i as usize)])
            .collect();
        let wrist_band = if sinks.is_empty() {
            Vec::new()
        } else {
            wrist_band(model, opts.held_hands_absorb)
        };
        PairAids {
            rings: opts.surface_pairs.then(|| Rings::new(model)),
            silhouette,
            sinks,
            wrist_band,
        }
    }
}

/// How far (mm, in the mean shape) from a held hand's wrist the forearm's end takes no
/// data-to-model pairs (see [`FitOptions::held_hands_absorb`]).
pub const WRIST_BAND_MM: f64 = 60.0;

/// Per vertex: the arm vertices outside the hands within [`WRIST_BAND_MM`] of the wrist
/// (the joint most of the side's hand vertices follow, at its rest position) of each side
/// `sides` names (`[left, right]`), in the mean shape.
pub fn wrist_band(model: &SScape, sides: [bool; 2]) -> Vec<bool> {
    use crate::measure::Part;
    let n = model.n_vertices();
    let parts: Vec<Part> = (0..n).map(|i| Part::of_vertex(model, i)).collect();
    let mut band = vec![false; n];
    for (side, part) in [Part::LeftArm, Part::RightArm].into_iter().enumerate() {
        if !sides[side] {
            continue;
        }
        let mut votes = vec![0usize; model.n_joints()];
        for i in (0..n).filter(|&i| parts[i] == part && model.regions[i] == Region::Hands) {
            votes[model.weights.dominant(i)] += 1;
        }
        let Some((wrist, _)) = votes.iter().enumerate().max_by_key(|v| *v.1) else {
            continue;
        };
        if votes[wrist] == 0 {
            continue;
        }
        let w = model.skeleton.joints[wrist].rest;
        for i in (0..n).filter(|&i| parts[i] == part && model.regions[i] != Region::Hands) {
            let p = Vec3::new(
                model.mean[3 * i],
                model.mean[3 * i + 1],
                model.mean[3 * i + 2],
            );
            band[i] = (p - w).norm() < WRIST_BAND_MM;
        }
    }
    band
}

/// The vertices of `list` that `vis` (per vertex, if any) says are visible.
pub(super) fn visible_of(list: &[u32], vis: Option<&[bool]>) -> Vec<u32> {
    list.iter()
        .copied()
        .filter(|&i| vis.is_none_or(|v| v[i as usize]))
        .collect()
}

/// The data term of one vertex as a quadratic form: `E_i(v) = vᵀ A v - 2 bᵀ v + c`, the sum
/// of its pairs' `w ((1 - α) (n · (v - q))² + α |v - q|²)` (point-to-plane with a little
/// point-to-point).
#[derive(Clone, Copy)]
pub(super) struct Quad {
    pub(super) a: nalgebra::Matrix3<f64>,
    pub(super) b: Vec3,
    pub(super) c: f64,
    /// The summed weight of its pairs.
    pub(super) w: f64,
}

impl Quad {
    pub(super) fn zero() -> Quad {
        Quad {
            a: nalgebra::Matrix3::zeros(),
            b: Vec3::zeros(),
            c: 0.0,
            w: 0.0,
        }
    }
    pub(super) fn add(&mut self, w: f64, q: &Vec3, n: &Vec3, alpha: f64) {
        let m = (nalgebra::Matrix3::identity() * alpha + n * n.transpose() * (1.0 - alpha)) * w;
        let mq = m * q;
        self.a += m;
        self.b += mq;
        self.c += q.dot(&mq);
        self.w += w;
    }
    pub(super) fn eval(&self, v: &Vec3) -> f64 {
        v.dot(&(self.a * v)) - 2.0 * self.b.dot(v) + self.c
    }
}

pub(super) struct Pairs {
    /// Per used vertex: its quadratic data term.
    pub(super) targets: Vec<(u32, Quad)>,
    pub(super) mean_mm: f64,
    pub(super) count: usize,
}

/// Which template vertices take part: a stride over the template, the left and right hands
/// only where `hands` says (`[left, right]`).
pub fn usable_vertices(model: &SScape, stride: usize, hands: [bool; 2]) -> Vec<u32> {
    (0..model.n_vertices())
        .step_by(stride.max(1))
        .filter(|&i| model.regions[i] != Region::Hands || hands[hand_side(model, i)])
        .map(|i| i as u32)
        .collect()
}

/// The side of hand vertex `i`, as the per-side options index it: 0 left, 1 right.
pub(super) fn hand_side(model: &SScape, i: usize) -> usize {
    match crate::measure::Part::of_vertex(model, i) {
        crate::measure::Part::LeftArm => 0,
        _ => 1,
    }
}

/// A multiply-rotate hasher (FxHash's) for small integer keys: the default SipHash was a
/// twentieth of a reconstruction in the visibility test. Lookups only; no order depends on it.
#[derive(Clone, Copy, Default)]
pub(super) struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }
}

pub(super) type FastHash = std::hash::BuildHasherDefault<Fx>;

/// Visibility of posed vertices from a sensor at the origin looking along +z: facing the
/// sensor and within 25 mm of the nearest vertex depth in their cell of an angular grid.
pub fn visible_from_origin(pos: &[Vec3], normals: &[Vec3]) -> Vec<bool> {
    const CELL: f64 = 1.0 / 150.0; // about 4 pixels of a Kinect v1 at 2.5 m
    let key = |p: &Vec3| {
        (
            (p.x / p.z / CELL).floor() as i64,
            (p.y / p.z / CELL).floor() as i64,
        )
    };
    let mut zbuf: std::collections::HashMap<(i64, i64), f64, FastHash> =
        std::collections::HashMap::with_capacity_and_hasher(pos.len(), FastHash::default());
    for p in pos {
        if p.z > 0.0 {
            let e = zbuf.entry(key(p)).or_insert(f64::INFINITY);
            *e = e.min(p.z);
        }
    }
    pos.iter()
        .zip(normals)
        .map(|(p, n)| p.z > 0.0 && n.dot(p) < 0.0 && p.z <= zbuf[&key(p)] + 25.0)
        .collect()
}

pub(super) fn correspondences(
    model: &SScape,
    pos: &[Vec3],
    frame: &FrameTarget,
    usable: &[u32],
    gate: f64,
    opts: &FitOptions,
    aids: &PairAids,
) -> Pairs {
    let normals = crate::geometry::mesh::vertex_normals(pos, &model.faces);
    let vis = frame
        .sensor_view
        .then(|| visible_from_origin(pos, &normals));
    let cand = visible_of(usable, vis.as_deref());
    let cos_max = opts.max_normal_deg.to_radians().cos();
    let robust = |d: f64| {
        let x = d / opts.robust_mm;
        1.0 / (1.0 + x * x)
    };
    // Per-vertex sums, dense (a vertex's pairs are added in the same order as before; the
    // vertices come out in index order).
    let mut acc: Vec<Option<Quad>> = vec![None; pos.len()];
    let mut sum_d = 0.0;
    let mut count = 0usize;
    for &i in &cand {
        let v = pos[i as usize];
        let (j, d) = data_point_for(frame, &v, opts.projective_pairs);
        if d < gate && normals[i as usize].dot(&frame.normals[j]) > cos_max {
            let n = if opts.data_normals {
                frame.normals[j]
            } else {
                normals[i as usize]
            };
            acc[i as usize].get_or_insert_with(Quad::zero).add(
                robust(d),
                &frame.points[j],
                &n,
                opts.point_to_point,
            );
            sum_d += d;
            count += 1;
        }
    }
    if opts.data_to_model > 0.0 && !cand.is_empty() {
        let sinks = visible_of(&aids.sinks, vis.as_deref());
        data_to_model_pairs(
            model,
            pos,
            &normals,
            frame,
            (&cand, &sinks, &aids.wrist_band),
            gate,
            opts,
            aids.rings.as_ref(),
            &mut acc,
        );
    }
    // Ordered by vertex.
    let mut targets: Vec<(u32, Quad)> = acc
        .into_iter()
        .enumerate()
        .filter_map(|(i, q)| q.map(|q| (i as u32, q)))
        .collect();
    let total: f64 = targets.iter().map(|t| t.1.w).sum();
    if total > 0.0 {
        let f = opts.effective_pairs / total;
        for (_, q) in targets.iter_mut() {
            q.a *= f;
            q.b *= f;
            q.c *= f;
            q.w *= f;
        }
    }
    if let (Some(floor), true) = (frame.floor, opts.floor_weight > 0.0) {
        add_floor_pairs(model, pos, usable, floor, opts, &mut targets);
    }
    if let (Some(grid), Some(sil)) = (&frame.image, &aids.silhouette) {
        if opts.free_space_weight > 0.0 {
            let held = visible_of(&sil.trunk, vis.as_deref());
            add_free_space_pairs(
                frame,
                grid,
                pos,
                &normals,
                &held,
                opts.free_space_weight,
                &mut targets,
            );
        }
        if opts.outline_weight > 0.0 {
            add_outline_pairs(
                &sil.kinds,
                frame,
                grid,
                pos,
                &normals,
                &sil.outline,
                opts.outline_weight,
                &mut targets,
            );
        }
    }
    Pairs {
        targets,
        mean_mm: if count > 0 {
            sum_d / count as f64
        } else {
            f64::NAN
        },
        count,
    }
}

/// The data point model vertex position `v` pairs with, and its distance (mm): with
/// `projective` and a depth image, the person's point the sensor read at `v`'s pixel, else
/// (or where that pixel holds none) the nearest data point (see
/// [`FitOptions::projective_pairs`]).
pub(super) fn data_point_for(frame: &FrameTarget, v: &Vec3, projective: bool) -> (usize, f64) {
    let at_pixel = frame
        .image
        .as_ref()
        .filter(|_| projective)
        .and_then(|g| g.pixel(v).map(|px| g.point_of[px]))
        .filter(|&j| j != u32::MAX);
    match at_pixel {
        Some(j) => (j as usize, (frame.points[j as usize] - v).norm()),
        None => frame.index.nearest(v),
    }
}

/// The data-to-model pairs: every `step`-th data point (at most `max_data_points`) to its
/// nearest candidate vertex, within the gate and the normal angle, added to that vertex's
/// sum in `acc` (with `rings`, the target is the surface under the data point). A data
/// point nearest one of `sinks` pairs with nothing, one nearest a vertex `band` marks
/// neither.
#[allow(clippy::too_many_arguments)]
pub(super) fn data_to_model_pairs(
    model: &SScape,
    pos: &[Vec3],
    normals: &[Vec3],
    frame: &FrameTarget,
    (cand, sinks, band): (&[u32], &[u32], &[bool]),
    gate: f64,
    opts: &FitOptions,
    rings: Option<&Rings>,
    acc: &mut [Option<Quad>],
) {
    let cos_max = opts.max_normal_deg.to_radians().cos();
    let robust = |d: f64| {
        let x = d / opts.robust_mm;
        1.0 / (1.0 + x * x)
    };
    let cpos: Vec<Vec3> = cand.iter().chain(sinks).map(|&i| pos[i as usize]).collect();
    let Ok(mi) = PointIndex::new(&cpos) else {
        return;
    };
    let step = (frame.points.len() / opts.max_data_points.max(1)).max(1);
    for j in (0..frame.points.len()).step_by(step) {
        let (k, d) = mi.nearest(&frame.points[j]);
        if k >= cand.len() {
            continue;
        }
        let i = cand[k];
        if band.get(i as usize) == Some(&true) {
            continue;
        }
        let n = normals[i as usize];
        if d < gate && n.dot(&frame.normals[j]) > cos_max {
            let w = opts.data_to_model * robust(d) * step as f64 * 0.5;
            let q = frame.points[j];
            let target = match rings {
                Some(r) => q - n * r.below_tangent_plane(pos, &model.faces, i as usize, &n, &q),
                None => q,
            };
            acc[i as usize].get_or_insert_with(Quad::zero).add(
                w,
                &target,
                &n,
                opts.point_to_point_data,
            );
        }
    }
}

/// The person stands on the floor (`n·p = d`): the soles touch it. Depth frames see little
/// of the feet near the floor (the segmentation cuts the floor band), so without this the
/// fit leaves the body's lower end free and stature drifts. The lowest feet vertices (within
/// [`FLOOR_BAND_MM`]) get a pair each, into `targets` (ordered by vertex): the band moved
/// along the floor's normal until its lowest vertex is on the floor, so the sole keeps its
/// shape and only its lowest point touches. (Each vertex pulled onto the floor put the band's
/// mean there and the lowest sole 4-7 mm under it: statures 5 mm too tall.)
pub(super) fn add_floor_pairs(
    model: &SScape,
    pos: &[Vec3],
    usable: &[u32],
    (n, d): (Vec3, f64),
    opts: &FitOptions,
    targets: &mut Vec<(u32, Quad)>,
) {
    let feet: Vec<(u32, f64)> = usable
        .iter()
        .filter(|&&i| model.regions[i as usize] == Region::Feet)
        .map(|&i| (i, n.dot(&pos[i as usize]) - d))
        .collect();
    let low = feet.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    for &(i, _) in feet.iter().filter(|f| f.1 < low + FLOOR_BAND_MM) {
        let on_floor = pos[i as usize] - n * low;
        quad_of(targets, i).add(opts.floor_weight, &on_floor, &n, opts.point_to_point);
    }
}

/// Vertex `i`'s term in `targets` (ordered by vertex), inserted empty if it has none.
pub(super) fn quad_of(targets: &mut Vec<(u32, Quad)>, i: u32) -> &mut Quad {
    let k = match targets.binary_search_by_key(&i, |t| t.0) {
        Ok(k) => k,
        Err(k) => {
            targets.insert(k, (i, Quad::zero()));
            k
        }
    };
    &mut targets[k].1
}

/// The model's triangles around each vertex and its one-ring neighbours, for finding
/// the surface under a data point (see [`FitOptions::surface_pairs`]).
pub(super) struct Rings {
    pub(super) faces: VertexFaces,
    pub(super) neighbours: Adjacency,
}

impl Rings {
    pub(super) fn new(model: &SScape) -> Rings {
        Rings {
            faces: VertexFaces::from_faces(model.n_vertices(), &model.faces),
            neighbours: Adjacency::from_faces(model.n_vertices(), &model.faces),
        }
    }

    /// Signed offset (mm) along `n` of the surface point under `q` from vertex `v`'s
    /// tangent plane, `n · (p - pos[v])`; negative where the surface curves away from the
    /// plane. `p` is the closest point to `q` on the triangles around the mesh vertex
    /// nearest `q`, found by walking from `v` to ever closer neighbours (`v` is the nearest
    /// of a subset of the vertices, so a step or two).
    pub(super) fn below_tangent_plane(
        &self,
        pos: &[Vec3],
        faces: &[[u32; 3]],
        v: usize,
        n: &Vec3,
        q: &Vec3,
    ) -> f64 {
        let mut c = v;
        let mut dc = (pos[c] - q).norm_squared();
        for _ in 0..8 {
            let step = self
                .neighbours
                .of(c)
                .iter()
                .map(|&j| (j as usize, (pos[j as usize] - q).norm_squared()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match step {
                Some((j, d)) if d < dc => (c, dc) = (j, d),
                _ => break,
            }
        }
        let mut best = (f64::INFINITY, pos[v]);
        for &f in self.faces.of(c) {
            let t = faces[f as usize];
            let p = crate::geometry::nearest::closest_point_on_triangle(
                q,
                &pos[t[0] as usize],
                &pos[t[1] as usize],
                &pos[t[2] as usize],
            );
            let d = (p - q).norm_squared();
            if d < best.0 {
                best = (d, p);
            }
        }
        n.dot(&(best.1 - pos[v]))
    }
}
