//! A segmented point cloud (PLY/OBJ) as a frame's person: isolated returns dropped.

use super::*;

/// An already segmented point cloud (mm, camera frame): normals from the file if it has
/// them, up from its long axis.
pub fn from_cloud(path: &Path, cloud: &Mesh) -> Result<Segmented> {
    // Scanner output: points with non-finite coordinates are dropped, invalid normals
    // estimated from the neighbours; beyond 5% of the points the file is refused.
    let what = path.display().to_string();
    let c = crate::geometry::normals::finite_cloud(&cloud.positions, cloud.normals.as_deref());
    let dropped = c.dropped;
    if dropped as f64 > 0.05 * cloud.len() as f64 {
        return Err(Error::parse(
            path,
            0,
            format!(
                "{dropped} of {} points have non-finite coordinates (at most 5% are dropped)",
                cloud.len()
            ),
        ));
    }
    if c.points.len() < 500 {
        return Err(Error::parse(
            path,
            0,
            format!(
                "point cloud has {} points; a person needs at least 500",
                c.points.len()
            ),
        ));
    }
    let mut warnings: Vec<String> = c.dropped_warning(&what).into_iter().collect();
    let bad = c.invalid_normals;
    let (points, given) = drop_isolated(c.points, c.normals, &what, &mut warnings)?;
    let normals = match given {
        Some(n) if bad == 0 => Some(n),
        Some(mut n) if bad as f64 <= 0.05 * n.len() as f64 => {
            crate::geometry::normals::repair_normals(&points, &mut n)?;
            warnings.push(format!(
                "{what}: {bad} of {} normals were non-finite or zero; estimated from their neighbours",
                n.len()
            ));
            Some(n)
        }
        Some(n) => {
            // Mostly invalid: all estimated downstream (oriented towards the sensor).
            warnings.push(format!(
                "{what}: {bad} of {} normals are non-finite or zero; all normals estimated from the points",
                n.len()
            ));
            None
        }
        None => None,
    };
    let up = long_axis(&points);
    Ok(Segmented {
        valid_pixels: points.len(),
        kept: points.len(),
        points,
        normals,
        pixels: Vec::new(),
        intrinsics: None,
        depth_mm: Vec::new(),
        floor: None,
        floor_assumed: false,
        up,
        unseen: (false, false),
        warnings,
    })
}

/// Points of a segmented cloud with fewer than [`ISOLATED_NEIGHBOURS`] others within
/// [`ISOLATED_MM`]: not part of the person's surface (a body seen at 5 m is sampled every
/// 10 mm), and one of them far below the feet would set the start pose's floor.
pub const ISOLATED_MM: f64 = 100.0;
/// See [`ISOLATED_MM`].
pub const ISOLATED_NEIGHBOURS: usize = 4;

/// Which of `points` are not isolated ([`ISOLATED_MM`]), or None when none is; a warning
/// naming `what` and `noun` (e.g. "points") counts the isolated ones.
pub(super) fn not_isolated(
    points: &[Vec3],
    what: &str,
    noun: &str,
    warnings: &mut Vec<String>,
) -> Result<Option<Vec<bool>>> {
    let iso = crate::geometry::nearest::isolated(points, ISOLATED_NEIGHBOURS, ISOLATED_MM)?;
    let n_iso = iso.iter().filter(|&&b| b).count();
    if n_iso == 0 {
        return Ok(None);
    }
    warnings.push(format!(
        "{what}: {n_iso} isolated {noun} (fewer than {ISOLATED_NEIGHBOURS} others within {ISOLATED_MM} mm) dropped"
    ));
    Ok(Some(iso.iter().map(|&b| !b).collect()))
}

/// The entries of `v` whose `keep` flag is set.
pub(super) fn retain<T>(v: Vec<T>, keep: &[bool]) -> Vec<T> {
    v.into_iter()
        .zip(keep)
        .filter(|(_, &k)| k)
        .map(|(x, _)| x)
        .collect()
}

/// Drop a cloud's isolated points ([`ISOLATED_MM`]) and their normals, with a warning.
pub(super) fn drop_isolated(
    points: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    what: &str,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Vec3>, Option<Vec<Vec3>>)> {
    match not_isolated(&points, what, "points", warnings)? {
        None => Ok((points, normals)),
        Some(keep) => Ok((retain(points, &keep), normals.map(|n| retain(n, &keep)))),
    }
}
