//! The paper's registration quality measure (§4.2): for each vertex of a registered mesh, the
//! distance to its nearest scan point, counted only when within 50 mm and with normals within
//! 60 degrees. Works on any registration (any topology), so tools can be compared.

use crate::error::{Error, Result};
use crate::geometry::mesh::{vertex_normals, Mesh};
use crate::geometry::nearest::PointIndex;
use crate::model::Region;

/// Thresholds (mm) of the reported cumulative fractions.
pub const THRESHOLDS_MM: [f64; 6] = [5.0, 10.0, 15.0, 20.0, 30.0, 50.0];

/// The quality of one registration.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Quality {
    /// Registered vertices.
    pub vertices: usize,
    /// Fraction of vertices counted (within 50 mm and 60 degrees).
    pub counted_fraction: f64,
    /// Mean distance over the counted vertices (mm).
    pub mean_mm: f64,
    /// Fraction of all vertices counted and below each threshold, keyed "5", "10", ... (mm).
    pub fraction_below_mm: std::collections::BTreeMap<String, f64>,
    /// The curve: fraction of all vertices counted and below t mm, t = 0, 1, ..., 50.
    pub curve: Vec<f64>,
    /// Per-vertex distance (mm); `None` where not counted. Left out of report files.
    #[serde(skip)]
    pub per_vertex: Vec<Option<f64>>,
    /// The same measure per region of the template (body, head, hands, feet), when the
    /// registration has the template's topology; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionQuality>,
}

/// The quality measure over one region's vertices (fractions of the region's vertices).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RegionQuality {
    pub region: String,
    pub vertices: usize,
    pub counted_fraction: f64,
    /// Fraction of the region's vertices counted and below 10 mm.
    pub below_10_mm: f64,
    /// Mean distance over the region's counted vertices (mm).
    pub mean_mm: f64,
}

impl Quality {
    /// Fraction of vertices counted and below `t` mm.
    pub fn below(&self, t: f64) -> f64 {
        self.per_vertex
            .iter()
            .filter(|d| matches!(d, Some(x) if *x < t))
            .count() as f64
            / self.vertices.max(1) as f64
    }

    /// Fill [`Quality::regions`] from per-vertex region labels; left empty when `regions`
    /// does not label every registered vertex (another topology).
    pub fn with_regions(mut self, regions: &[Region]) -> Quality {
        if regions.len() != self.per_vertex.len() {
            return self;
        }
        self.regions = Region::group(regions, &self.per_vertex)
            .into_iter()
            .map(|(r, d)| {
                let counted: Vec<f64> = d.iter().flatten().copied().collect();
                let n = d.len() as f64;
                RegionQuality {
                    region: r.name().to_string(),
                    vertices: d.len(),
                    counted_fraction: counted.len() as f64 / n,
                    below_10_mm: counted.iter().filter(|&&x| x < 10.0).count() as f64 / n,
                    mean_mm: counted.iter().sum::<f64>() / counted.len().max(1) as f64,
                }
            })
            .collect();
        self
    }
}

/// Quality of `registered` (a triangle mesh; its normals are recomputed) against `scan`
/// (points with normals, mm; normals estimated from the points when missing).
pub fn quality(registered: &Mesh, scan: &Mesh) -> Result<Quality> {
    if registered.faces.is_empty() {
        return Err(Error::Invalid(
            "quality: the registered mesh has no triangles (normals are needed)".into(),
        ));
    }
    let scan_normals = match &scan.normals {
        Some(n) if n.len() == scan.len() => n.clone(),
        _ => crate::fit::segment::estimate_normals(&scan.positions)?,
    };
    let index = PointIndex::new(&scan.positions)?;
    let normals = vertex_normals(&registered.positions, &registered.faces);
    let cos60 = 60f64.to_radians().cos();
    use rayon::prelude::*;
    let per_vertex: Vec<Option<f64>> = registered
        .positions
        .par_iter()
        .zip(normals.par_iter())
        .map(|(v, n)| {
            let (j, d) = index.nearest(v);
            (d <= 50.0 && n.dot(&scan_normals[j]) > cos60).then_some(d)
        })
        .collect();
    let counted: Vec<f64> = per_vertex.iter().flatten().copied().collect();
    let nv = registered.len().max(1) as f64;
    let mut q = Quality {
        vertices: registered.len(),
        counted_fraction: counted.len() as f64 / nv,
        mean_mm: counted.iter().sum::<f64>() / counted.len().max(1) as f64,
        fraction_below_mm: Default::default(),
        curve: Vec::new(),
        per_vertex,
        regions: Vec::new(),
    };
    for t in THRESHOLDS_MM {
        q.fraction_below_mm.insert(format!("{t}"), q.below(t));
    }
    let mut sorted = counted;
    sorted.sort_by(f64::total_cmp);
    q.curve = (0..=50)
        .map(|t| sorted.partition_point(|d| *d < t as f64) as f64 / nv)
        .collect();
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Vec3;

    fn square(z: f64) -> Mesh {
        let p = vec![
            Vec3::new(0.0, 0.0, z),
            Vec3::new(100.0, 0.0, z),
            Vec3::new(100.0, 100.0, z),
            Vec3::new(0.0, 100.0, z),
        ];
        Mesh::new(p, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn distances_gates_and_fractions() {
        let scan_pts: Vec<Vec3> = (0..=10)
            .flat_map(|i| (0..=10).map(move |j| Vec3::new(i as f64 * 10.0, j as f64 * 10.0, 0.0)))
            .collect();
        let scan = Mesh {
            normals: Some(vec![Vec3::z(); scan_pts.len()]),
            positions: scan_pts,
            faces: vec![],
            colors: None,
        };
        let q = quality(&square(7.0), &scan).unwrap();
        assert_eq!(q.counted_fraction, 1.0);
        assert!((q.mean_mm - 7.0).abs() < 1e-5, "{}", q.mean_mm);
        assert_eq!(q.fraction_below_mm["5"], 0.0);
        assert_eq!(q.fraction_below_mm["10"], 1.0);
        assert_eq!(q.curve[7], 0.0);
        assert_eq!(q.curve[8], 1.0);
        // Too far: not counted.
        let far = quality(&square(60.0), &scan).unwrap();
        assert_eq!(far.counted_fraction, 0.0);
        // Flipped normals: not counted.
        let mut flipped = square(7.0);
        flipped.faces = vec![[0, 2, 1], [0, 3, 2]];
        assert_eq!(quality(&flipped, &scan).unwrap().counted_fraction, 0.0);
    }

    #[test]
    fn per_region_figures_split_the_vertices() {
        let q = Quality {
            vertices: 4,
            per_vertex: vec![Some(2.0), Some(12.0), None, Some(4.0)],
            ..Default::default()
        };
        let labels = [Region::Body, Region::Body, Region::Head, Region::Feet];
        let r = q.clone().with_regions(&labels).regions;
        assert_eq!(r.len(), 3, "no hands vertex: no hands row");
        assert_eq!((r[0].region.as_str(), r[0].vertices), ("body", 2));
        assert_eq!(r[0].below_10_mm, 0.5);
        assert_eq!(r[0].mean_mm, 7.0);
        assert_eq!((r[1].counted_fraction, r[1].below_10_mm), (0.0, 0.0));
        assert_eq!((r[2].below_10_mm, r[2].mean_mm), (1.0, 4.0));
        // Labels of another topology: no per-region figures.
        assert!(q.with_regions(&labels[..3]).regions.is_empty());
    }
}
