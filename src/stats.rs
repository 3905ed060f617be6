//! Error statistics shared by the fitting, registration and learning reports and their
//! pictures.

/// The cumulative error curve: fraction of vertices below 0, 1, ..., `max_mm` mm.
pub fn cumulative_curve(errors: &[f64], max_mm: usize) -> Vec<(f64, f64)> {
    let n = errors.len().max(1) as f64;
    (0..=max_mm)
        .map(|t| {
            (
                t as f64,
                errors.iter().filter(|&&e| e < t as f64).count() as f64 / n,
            )
        })
        .collect()
}

/// The upper median of `v` (the value at index `len / 2` once sorted); None when empty.
pub fn upper_median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let k = v.len() / 2;
    Some(*v.select_nth_unstable_by(k, f64::total_cmp).1)
}
