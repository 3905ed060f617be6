//! Triangle meshes and point clouds (a [`Mesh`] with no faces), with normals, colours and
//! adjacency.

use crate::error::{Error, Result};
use nalgebra::Vector3;

/// A 3-vector of f64 (a position in mm, a normal, an axis).
pub type Vec3 = Vector3<f64>;

/// A triangle mesh or, with no faces, a point cloud.
///
/// - `positions`: N points (mm unless stated otherwise by the caller).
/// - `normals`: None, or N unit vectors.
/// - `colors`: None, or N RGB colours (0..=255).
/// - `faces`: F triangles, 0-based vertex indices, counter-clockwise seen from outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub colors: Option<Vec<[u8; 3]>>,
    pub faces: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh from positions (N) and triangles (F), with no normals or colours.
    pub fn new(positions: Vec<Vec3>, faces: Vec<[u32; 3]>) -> Mesh {
        Mesh {
            positions,
            normals: None,
            colors: None,
            faces,
        }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when the mesh has no vertices.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Check sizes, index ranges and finiteness; `what` names the mesh in the error.
    pub fn validate(&self, what: &str) -> Result<()> {
        let n = self.positions.len();
        if let Some(normals) = &self.normals {
            if normals.len() != n {
                return Err(Error::invalid(format!(
                    "{what}: {} normals for {n} vertices",
                    normals.len()
                )));
            }
        }
        if let Some(colors) = &self.colors {
            if colors.len() != n {
                return Err(Error::invalid(format!(
                    "{what}: {} colours for {n} vertices",
                    colors.len()
                )));
            }
        }
        if let Some(i) = self.positions.iter().position(|p| !all_finite(p)) {
            return Err(Error::invalid(format!(
                "{what}: vertex {i} has a non-finite coordinate"
            )));
        }
        for (f, tri) in self.faces.iter().enumerate() {
            if tri.iter().any(|&v| v as usize >= n) {
                return Err(Error::invalid(format!(
                    "{what}: face {f} refers to vertex {:?}, but there are only {n} vertices",
                    tri
                )));
            }
        }
        Ok(())
    }

    /// Axis-aligned bounding box `(min, max)`; None for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds(&self.positions)
    }

    /// Total surface area (unit²).
    pub fn area(&self) -> f64 {
        self.faces
            .iter()
            .map(|t| 0.5 * face_cross(&self.positions, t).norm())
            .sum()
    }

    /// Set `normals` to the area-weighted vertex normals (see [`vertex_normals`]).
    pub fn compute_normals(&mut self) {
        self.normals = Some(vertex_normals(&self.positions, &self.faces));
    }
}

/// True when all three coordinates are finite.
pub fn all_finite(p: &Vec3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// Axis-aligned bounding box `(min, max)` of `points`; None when empty.
pub fn bounds(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    let first = *points.first()?;
    Some(
        points
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))),
    )
}

/// Cross product `(b - a) × (c - a)` of a triangle: its normal times twice its area.
pub fn face_cross(positions: &[Vec3], t: &[u32; 3]) -> Vec3 {
    let a = positions[t[0] as usize];
    let b = positions[t[1] as usize];
    let c = positions[t[2] as usize];
    (b - a).cross(&(c - a))
}

/// Unit face normals, one per triangle (F); a degenerate triangle gets the zero vector.
pub fn face_normals(positions: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    faces
        .iter()
        .map(|t| normalize_or_zero(face_cross(positions, t)))
        .collect()
}

/// Each vertex's share of the surface (N areas, mm^2 for mm positions): a third of the area
/// of each triangle it is in.
pub fn vertex_areas(positions: &[Vec3], faces: &[[u32; 3]]) -> Vec<f64> {
    let mut area = vec![0.0; positions.len()];
    for f in faces {
        let [a, b, c] = f.map(|i| positions[i as usize]);
        let third = (b - a).cross(&(c - a)).norm() / 6.0;
        for &i in f {
            area[i as usize] += third;
        }
    }
    area
}

/// Area-weighted vertex normals (N unit vectors): each vertex sums the cross products of
/// its triangles (which are proportional to their areas) and normalises. A vertex in no
/// triangle, or only in degenerate ones, gets the zero vector.
pub fn vertex_normals(positions: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![Vec3::zeros(); positions.len()];
    for t in faces {
        let n = face_cross(positions, t);
        for &v in t {
            acc[v as usize] += n;
        }
    }
    acc.into_iter().map(normalize_or_zero).collect()
}

/// `v / |v|`, or zero when `|v|` is 0 or not finite.
pub fn normalize_or_zero(v: Vec3) -> Vec3 {
    let n = v.norm();
    if n > 0.0 && n.is_finite() {
        v / n
    } else {
        Vec3::zeros()
    }
}

/// The undirected edges of a triangle list, each once as `(i, j)` with `i < j`, sorted.
pub fn edges(faces: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut e: Vec<(u32, u32)> = faces
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// One-ring vertex adjacency in compressed form: the neighbours of vertex `i` are
/// `neighbors[offsets[i]..offsets[i + 1]]`, sorted.
#[derive(Clone, Debug, PartialEq)]
pub struct Adjacency {
    pub offsets: Vec<usize>,
    pub neighbors: Vec<u32>,
}

impl Adjacency {
    /// Adjacency of `n_vertices` vertices from a triangle list.
    pub fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Adjacency {
        let e = edges(faces);
        let mut degree = vec![0usize; n_vertices];
        for &(a, b) in &e {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        let mut offsets = vec![0usize; n_vertices + 1];
        for i in 0..n_vertices {
            offsets[i + 1] = offsets[i] + degree[i];
        }
        let mut fill = offsets.clone();
        let mut neighbors = vec![0u32; offsets[n_vertices]];
        for &(a, b) in &e {
            neighbors[fill[a as usize]] = b;
            fill[a as usize] += 1;
            neighbors[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
        for i in 0..n_vertices {
            neighbors[offsets[i]..offsets[i + 1]].sort_unstable();
        }
        Adjacency { offsets, neighbors }
    }

    /// The neighbours of vertex `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// The faces around each vertex in compressed form: the faces touching vertex `i` are
/// `faces[offsets[i]..offsets[i + 1]]` (indices into the triangle list), sorted.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexFaces {
    pub offsets: Vec<usize>,
    pub faces: Vec<u32>,
}

impl VertexFaces {
    /// The faces touching each of `n_vertices` vertices (the one-ring's triangles).
    pub fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> VertexFaces {
        let mut lists = vec![Vec::new(); n_vertices];
        // Faces in order: each vertex's list comes out sorted.
        for (f, t) in faces.iter().enumerate() {
            for &v in t {
                lists[v as usize].push(f as u32);
            }
        }
        let mut offsets = Vec::with_capacity(n_vertices + 1);
        offsets.push(0);
        for l in &lists {
            offsets.push(offsets.last().unwrap() + l.len());
        }
        VertexFaces {
            offsets,
            faces: lists.concat(),
        }
    }

    /// The faces touching vertex `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.faces[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// Edge-manifold and closed test: every edge in exactly two triangles, used once in each
/// direction (consistent orientation). Returns a description of the first problem found.
pub fn check_closed_manifold(faces: &[[u32; 3]]) -> std::result::Result<(), String> {
    let directed = check_edge_manifold(faces)?;
    for &(a, b) in &directed {
        if directed.binary_search(&(b, a)).is_err() {
            return Err(format!(
                "edge {a}-{b} is a boundary edge (mesh is not closed)"
            ));
        }
    }
    Ok(())
}

/// Edge-manifold test with boundaries allowed: no degenerate face, every directed edge used
/// once (so an edge has at most two consistently oriented triangles). Returns the sorted
/// directed edges, or a description of the first problem found.
pub fn check_edge_manifold(faces: &[[u32; 3]]) -> std::result::Result<Vec<(u32, u32)>, String> {
    let mut directed: Vec<(u32, u32)> = faces
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    if let Some(t) = faces
        .iter()
        .find(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
    {
        return Err(format!("degenerate face {t:?} repeats a vertex"));
    }
    directed.sort_unstable();
    for w in directed.windows(2) {
        if w[0] == w[1] {
            return Err(format!(
                "edge {}-{} is used twice in the same direction (non-manifold or flipped faces)",
                w[0].0, w[0].1
            ));
        }
    }
    Ok(directed)
}
