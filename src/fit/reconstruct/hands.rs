//! Which hands the joint fit matches: those clear of the trunk and the legs.

use super::*;

/// A hand whose nearest vertex to the trunk or a leg is closer than this (mm) in a frame's
/// fit touches the body: its data are the hip's or the thigh's as much as its own. On the
/// validation set's true bodies a hand on the hip is 1-20 mm from it, every other hand
/// 60 mm or more.
pub const HAND_TOUCH_MM: f64 = 40.0;

/// Which hands (`[left, right]`) touch neither the trunk nor a leg in any frame of `st`
/// (nearest vertices [`HAND_TOUCH_MM`] or more apart).
pub fn free_hands(model: &SScape, st: &FitState) -> [bool; 2] {
    use crate::measure::Part;
    let parts: Vec<Part> = (0..model.n_vertices())
        .map(|i| Part::of_vertex(model, i))
        .collect();
    let mut free = [true; 2];
    for f in 0..st.poses.len() {
        let pos = posed_frame(model, st, f);
        let body: Vec<Vec3> = (0..pos.len())
            .filter(|&i| !parts[i].is_arm())
            .map(|i| pos[i])
            .collect();
        let Ok(index) = crate::geometry::nearest::PointIndex::new(&body) else {
            return [false; 2];
        };
        for (side, part) in [Part::LeftArm, Part::RightArm].into_iter().enumerate() {
            let touches = (0..pos.len())
                .filter(|&i| parts[i] == part && model.regions[i] == Region::Hands)
                .any(|i| index.nearest(&pos[i]).1 < HAND_TOUCH_MM);
            free[side] &= !touches;
        }
    }
    free
}

/// The sides whose held hand takes its own data points: those `base` names and each hand
/// that is not `free` (it touches the body, see [`free_hands`]).
pub(super) fn absorbing(base: [bool; 2], free: [bool; 2]) -> [bool; 2] {
    [base[0] || !free[0], base[1] || !free[1]]
}
