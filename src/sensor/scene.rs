//! A scene for the virtual sensors: one person mesh (in a BVH) plus analytic background
//! planes (a floor and a wall). World frame: mm, z up.

use crate::geometry::bvh::Bvh;
use crate::geometry::Vec3;

/// An infinite plane `n · x = d` (n unit), the background.
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    pub normal: Vec3,
    pub offset: f64,
}

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    Person,
    Background,
}

/// A hit with the surface normal (unit, facing the ray).
#[derive(Clone, Copy, Debug)]
pub struct SceneHit {
    pub t: f64,
    pub point: Vec3,
    pub normal: Vec3,
    pub surface: Surface,
}

/// The person (triangles) and the background planes.
pub struct Scene {
    pub person: Bvh,
    person_normals: Vec<Vec3>,
    person_faces: Vec<[u32; 3]>,
    pub planes: Vec<Plane>,
}

impl Scene {
    /// A scene with the person mesh (mm) and background planes.
    pub fn new(positions: &[Vec3], faces: &[[u32; 3]], planes: Vec<Plane>) -> Scene {
        let person_normals = crate::geometry::mesh::vertex_normals(positions, faces);
        Scene {
            person: Bvh::new(positions, faces),
            person_normals,
            person_faces: faces.to_vec(),
            planes,
        }
    }

    /// The floor z = 0 and a wall `wall_y` mm behind the origin (normal towards -y).
    pub fn room(wall_y: f64) -> Vec<Plane> {
        vec![
            Plane {
                normal: Vec3::new(0.0, 0.0, 1.0),
                offset: 0.0,
            },
            Plane {
                normal: Vec3::new(0.0, -1.0, 0.0),
                offset: -wall_y,
            },
        ]
    }

    /// The closest hit along `origin + t dir` (dir unit), `t` in `(t_min, t_max)`.
    pub fn cast(&self, origin: &Vec3, dir: &Vec3, t_min: f64, t_max: f64) -> Option<SceneHit> {
        let mut best: Option<SceneHit> = None;
        let mut t_best = t_max;
        for pl in &self.planes {
            let den = pl.normal.dot(dir);
            if den.abs() < 1e-12 {
                continue;
            }
            let t = (pl.offset - pl.normal.dot(origin)) / den;
            if t > t_min && t < t_best {
                t_best = t;
                let n = if den < 0.0 { pl.normal } else { -pl.normal };
                best = Some(SceneHit {
                    t,
                    point: origin + dir * t,
                    normal: n,
                    surface: Surface::Background,
                });
            }
        }
        if let Some(h) = self.person.intersect(origin, dir, t_min, t_best) {
            let f = self.person_faces[h.tri as usize];
            let n = self.person_normals[f[0] as usize] * (1.0 - h.u - h.v)
                + self.person_normals[f[1] as usize] * h.u
                + self.person_normals[f[2] as usize] * h.v;
            let mut n = crate::geometry::mesh::normalize_or_zero(n);
            if n.dot(dir) > 0.0 {
                n = -n;
            }
            best = Some(SceneHit {
                t: h.t,
                point: origin + dir * h.t,
                normal: n,
                surface: Surface::Person,
            });
        }
        best
    }
}
