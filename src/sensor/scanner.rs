//! The virtual laser scanner (CAESAR-like): scanner heads around a standing subject, each
//! sweeping horizontal rays on a regular grid, so that occluded or grazing parts (armpits,
//! crotch, soles, top of the head) are missing as in real scans; ~1 mm noise along the ray.

use super::scene::{Scene, Surface};
use crate::geometry::{Mesh, Vec3};
use crate::rng::Rng;

/// Scanner settings.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LaserScanner {
    /// Azimuths of the heads (degrees, 0 = in front of the subject, at -y).
    pub heads_deg: Vec<f64>,
    /// Distance of each head's scan plane from the vertical axis (mm).
    pub distance_mm: f64,
    /// Grid spacing (mm), horizontal and vertical.
    pub spacing_mm: f64,
    /// Scanned height range (mm).
    pub z_range_mm: (f64, f64),
    /// Half width of each head's field (mm).
    pub half_width_mm: f64,
    /// Noise along the ray (mm, s.d.).
    pub noise_mm: f64,
    /// No reading beyond this incidence angle (degrees).
    pub max_incidence_deg: f64,
}

impl Default for LaserScanner {
    fn default() -> Self {
        LaserScanner {
            heads_deg: vec![0.0, 90.0, 180.0, 270.0],
            distance_mm: 1500.0,
            spacing_mm: 3.0,
            z_range_mm: (0.0, 2200.0),
            half_width_mm: 600.0,
            noise_mm: 1.0,
            max_incidence_deg: 80.0,
        }
    }
}

impl LaserScanner {
    /// Scan the person of `scene` (the background is ignored): points with normals (mm).
    /// `target` > 0 subsamples to that many points (seeded).
    pub fn scan(&self, scene: &Scene, seed: u64, target: usize) -> Mesh {
        let cos_max = self.max_incidence_deg.to_radians().cos();
        let nz = ((self.z_range_mm.1 - self.z_range_mm.0) / self.spacing_mm) as usize;
        let ns = (2.0 * self.half_width_mm / self.spacing_mm) as usize;
        use rayon::prelude::*;
        let per_head: Vec<Vec<(Vec3, Vec3)>> = self
            .heads_deg
            .par_iter()
            .enumerate()
            .map(|(hi, &az)| {
                let a = az.to_radians();
                // Head at azimuth a looks towards the axis: from (sin a, -cos a) * distance.
                let out = Vec3::new(a.sin(), -a.cos(), 0.0);
                let side = Vec3::new(a.cos(), a.sin(), 0.0);
                let dir = -out;
                let mut rng = Rng::new(seed.wrapping_add(hi as u64 * 7919));
                let mut pts = Vec::new();
                for iz in 0..nz {
                    let z = self.z_range_mm.0 + (iz as f64 + 0.5) * self.spacing_mm;
                    for is in 0..ns {
                        let s = -self.half_width_mm + (is as f64 + 0.5) * self.spacing_mm;
                        let o = out * self.distance_mm + side * s + Vec3::new(0.0, 0.0, z);
                        let Some(h) = scene.cast(&o, &dir, 0.0, 2.0 * self.distance_mm) else {
                            continue;
                        };
                        if h.surface != Surface::Person || -h.normal.dot(&dir) < cos_max {
                            continue;
                        }
                        pts.push((h.point + dir * (self.noise_mm * rng.normal()), h.normal));
                    }
                }
                pts
            })
            .collect();
        let mut all: Vec<(Vec3, Vec3)> = per_head.into_iter().flatten().collect();
        if target > 0 && all.len() > target {
            let mut rng = Rng::new(seed ^ 0x5ca1);
            // Partial Fisher-Yates: a uniform random subset, order kept by index for locality.
            for i in 0..target {
                let j = i + rng.below(all.len() - i);
                all.swap(i, j);
            }
            all.truncate(target);
        }
        Mesh {
            positions: all.iter().map(|p| p.0).collect(),
            normals: Some(all.iter().map(|p| p.1).collect()),
            colors: None,
            faces: Vec::new(),
        }
    }
}
