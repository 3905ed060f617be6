//! The silhouette terms: model vertices seen over free space pulled back into the person's
//! silhouette, and the model's outline pulled out to the silhouette's pixels.

use super::*;

/// How far (pixels) the free-space term looks for the person's silhouette: a model vertex
/// farther outside it is left to the data pairs (an arm fitted somewhere else entirely).
pub const FREE_SPACE_REACH_PX: usize = 10;

/// How far (mm) in front of what the sensor read a model vertex may lie before the
/// free-space term acts: about three times Kinect v1's depth step at 3 m, so a vertex
/// in the noise of the person's own surface is left to the data pairs.
pub const FREE_SPACE_MARGIN_MM: f64 = 20.0;

/// How far (pixels) beyond the centre of the silhouette's pixel the free-space term puts a
/// vertex over the background: the pixel's outer edge. The outermost person pixel's centre
/// lies on average half a pixel inside the true outline; pulled to the centre, the head's
/// top and the body's sides came in by that much (BENCHMARKS.md, "The floor and the
/// free space's half pixel").
pub const FREE_SPACE_EDGE_PX: f64 = 0.5;

/// How far (pixels) from a silhouette pixel of the person the outline term looks for the
/// model's outline.
pub const OUTLINE_GATE_PX: f64 = 4.0;

/// How far (pixels) beyond the centre of a silhouette pixel the outline term puts a trunk,
/// head or leg vertex it pulls out, along the vertex's normal in the image: where the true
/// outline lies on average. On Kinect v1 frames the trunk's true outline lies 0.95 px
/// beyond the centre of its outermost person pixel (the pixels beyond read nothing at the
/// sensor's grazing limit, or the jittered rays missed), on v2 frames 0.65-0.82 px; half a
/// pixel would hold if the outline were only quantised (BENCHMARKS.md, "The outline's
/// 0.8 pixel"). At the centre, the trunks whose sides the frames show (arms held away) came
/// out 6-10 mm too narrow at the chest and waist. An arm's or a hand's target stays at the
/// centre: the Kinect v1 arms already lie about 2 mm outside the truth where they face the
/// camera, and moved out too the v1 bodies came out 2% too large. So does a body vertex's
/// where an arm's or a hand's outline lies within [`OUTLINE_GATE_PX`] of the pixel, which
/// may then be the arm's: with the hands on the hips the waist's silhouette is mostly the
/// forearms' (BENCHMARKS.md, "The outline's outer half pixel").
pub const OUTLINE_EDGE_PX: f64 = 0.8;

/// How far (pixels) inside a silhouette pixel's centre the model's outline must lie before
/// the outline term pulls it out, for the trunk clear of the arms: none, the pixel's centre
/// read the person (its ray met the body), so an outline inside it is wrong. The rest wait
/// for half a pixel ([`OUTLINE_SLACK_PX`]).
pub const OUTLINE_TRUNK_SLACK_PX: f64 = 0.0;

/// [`OUTLINE_TRUNK_SLACK_PX`] for the head, the legs, the arms and the hands, and for the
/// trunk where an arm's outline is near: half a pixel.
/// The legs' and arms' surfaces facing a Kinect v1 already lie about 1 mm outside the truth,
/// and pulled out from the pixel's centre the legs grew further and the bodies came out
/// 1.5% too large (BENCHMARKS.md, "The outline's 0.8 pixel").
pub const OUTLINE_SLACK_PX: f64 = 0.5;

/// What the outline term does with a model vertex's outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum OutlineKind {
    /// The trunk: pulled out to [`OUTLINE_EDGE_PX`] beyond the pixel's centre (or to the
    /// centre with an arm's outline near) once inside it by [`OUTLINE_TRUNK_SLACK_PX`].
    Trunk,
    /// The head and the legs: as the trunk, once inside by [`OUTLINE_SLACK_PX`].
    HeadOrLeg,
    /// An arm or a matched hand: pulled out to the pixel's centre.
    Limb,
    /// A hand the fit does not match ([`PairAids::held_hands`]): takes the pixels its
    /// outline is nearest (so they do not pull the forearm or the hip out) without being
    /// moved.
    Held,
}

impl OutlineKind {
    /// The trunk, the head or a leg (pulled out beyond the pixel's centre).
    pub(super) fn is_body(self) -> bool {
        matches!(self, OutlineKind::Trunk | OutlineKind::HeadOrLeg)
    }
}

/// The vertices the silhouette terms move, chosen once per fit.
pub(super) struct Silhouette {
    /// Free space: the trunk, head and legs (vertices whose dominant joint is not a
    /// shoulder, elbow or wrist, hands excluded). An arm's or a hand's vertices outside
    /// the silhouette were mostly the fingers and the forearm held a little off, and
    /// pulling them in shortened the arms by 15-25 mm.
    pub(super) trunk: Vec<u32>,
    /// The outline: the usable vertices and the hands. A hand's outline takes the hand's
    /// silhouette pixels (so they do not pull the forearm or the hip out).
    pub(super) outline: Vec<u32>,
    /// Per vertex, what its outline does. Held: the vertices of a hand the fit does not
    /// match. A matched hand (in a reconstruction, each hand clear of the body in the joint
    /// fit's last iterations) is moved to its own silhouette like an arm: its place across
    /// the image is what the frame shows best (BENCHMARKS.md, "The hands' outline").
    pub(super) kinds: Vec<OutlineKind>,
}

impl Silhouette {
    /// `usable`: the fit's vertices ([`usable_vertices`] with its stride and the hands it
    /// matches); `outline`: the same with every hand; `held_hands`: those of `outline` not
    /// usable.
    pub(super) fn new(
        model: &SScape,
        usable: &[u32],
        outline: Vec<u32>,
        held_hands: &[u32],
    ) -> Silhouette {
        let mut kinds: Vec<OutlineKind> = (0..model.n_vertices())
            .map(|i| match crate::measure::Part::of_vertex(model, i) {
                p if p.is_arm() => OutlineKind::Limb,
                crate::measure::Part::Trunk if model.regions[i] != Region::Head => {
                    OutlineKind::Trunk
                }
                _ => OutlineKind::HeadOrLeg,
            })
            .collect();
        for &i in held_hands {
            kinds[i as usize] = OutlineKind::Held;
        }
        // The free space's vertices: the usable ones outside the arms and hands.
        let trunk = usable
            .iter()
            .copied()
            .filter(|&i| kinds[i as usize].is_body())
            .collect();
        Silhouette {
            trunk,
            outline,
            kinds,
        }
    }
}

/// The free-space term: where the sensor saw through a model vertex in `cand` (its pixel
/// reads a surface more than [`FREE_SPACE_MARGIN_MM`] behind it), the vertex is pulled out
/// of that ray. Over the person's own surface (a front-facing vertex), back along its ray
/// to the margin in front of that surface; over the background (the wall, the floor),
/// sideways at its depth to the ray through the outer edge ([`FREE_SPACE_EDGE_PX`], towards
/// the vertex) of the nearest pixel that is the person's or has no reading (the
/// silhouette), when one is within [`FREE_SPACE_REACH_PX`]. Each pull weighs
/// `weight / (1 + (d / 100 mm)²)` at a distance `d` (a vertex far out is more likely
/// fitted to something else). Into `targets`, ordered by vertex.
#[allow(clippy::too_many_arguments)]
pub(super) fn add_free_space_pairs(
    frame: &FrameTarget,
    grid: &PixelGrid,
    pos: &[Vec3],
    normals: &[Vec3],
    cand: &[u32],
    weight: f64,
    targets: &mut Vec<(u32, Quad)>,
) {
    let (k, margin) = (&grid.intrinsics, FREE_SPACE_MARGIN_MM);
    for &i in cand {
        let p = pos[i as usize];
        let Some(px) = grid.pixel(&p) else {
            continue;
        };
        let seen = grid.depth_mm[px] as f64;
        if seen <= 0.0 || seen <= p.z + margin {
            continue;
        }
        let (target, dir) = match grid.point_of[px] {
            u32::MAX => {
                let held = grid.nearest_held[px];
                if held == u32::MAX {
                    continue;
                }
                let (u, v) = (
                    (held as usize % k.width) as f64,
                    (held as usize / k.width) as f64,
                );
                let (u, v) = pixel_edge_towards((u, v), k.project(&p));
                let t = k.ray(u, v) * p.z;
                let d = t - p;
                if d.norm() < 1e-9 {
                    continue;
                }
                (t, d.normalize())
            }
            j => {
                let ray = p.normalize();
                if -normals[i as usize].dot(&ray) < 0.5 {
                    continue;
                }
                let s = frame.points[j as usize].z - margin;
                if p.z >= s {
                    continue;
                }
                (p * (s / p.z), ray)
            }
        };
        let d = (target - p).norm();
        let w = weight / (1.0 + (d / 100.0).powi(2));
        quad_of(targets, i).add(w, &target, &dir, 0.03);
    }
}

/// The point [`FREE_SPACE_EDGE_PX`] from pixel centre `c` towards `to` (both in pixels),
/// or `to` itself if nearer; `c` when `to` is none.
pub(super) fn pixel_edge_towards(c: (f64, f64), to: Option<(f64, f64)>) -> (f64, f64) {
    let Some((tu, tv)) = to else {
        return c;
    };
    let (du, dv) = (tu - c.0, tv - c.1);
    let l = (du * du + dv * dv).sqrt();
    if l < 1e-9 {
        return c;
    }
    let s = (FREE_SPACE_EDGE_PX / l).min(1.0);
    (c.0 + du * s, c.1 + dv * s)
}

/// An outline vertex in the image: `(vertex, u, v, normal's u, normal's v)` (pixels; the
/// normal unit in the image).
pub(super) type OutlinePoint = (u32, f64, f64, f64, f64);

/// The outline term: each pixel of the person's silhouette (a person pixel beside one
/// that is not) lies inside the model's outline. The model's outline vertices in `cand`
/// (normal within 17 degrees of across the ray) are projected into the image; a silhouette
/// pixel whose nearest one (within [`OUTLINE_GATE_PX`]) leaves it outside, along the
/// vertex's normal in the image, by [`OUTLINE_TRUNK_SLACK_PX`] or more (a trunk vertex with
/// no arm's or hand's outline near) or [`OUTLINE_SLACK_PX`] (the rest) pulls that vertex
/// out, at its depth, to the ray through the pixel's centre (an arm or a matched hand) or
/// [`OUTLINE_EDGE_PX`] beyond it along that normal (the trunk, head and legs, unless an
/// arm's or a hand's outline lies within [`OUTLINE_GATE_PX`] of the pixel too), unless the
/// vertex is held (a hand the fit does not match: it takes its own pixels without being
/// moved) or the pixel's point lies more than 150 mm from it in depth (another part of the
/// body in front or behind). `kinds`: per vertex. Each pixel weighs `weight`. Into
/// `targets`, ordered by vertex.
#[allow(clippy::too_many_arguments)]
pub(super) fn add_outline_pairs(
    kinds: &[OutlineKind],
    frame: &FrameTarget,
    grid: &PixelGrid,
    pos: &[Vec3],
    normals: &[Vec3],
    cand: &[u32],
    weight: f64,
    targets: &mut Vec<(u32, Quad)>,
) {
    let (k, gate_px) = (&grid.intrinsics, OUTLINE_GATE_PX);
    let cell = gate_px.max(1.0);
    let (gw, gh) = (
        (k.width as f64 / cell).ceil() as usize + 1,
        (k.height as f64 / cell).ceil() as usize + 1,
    );
    let mut buckets: Vec<Vec<OutlinePoint>> = vec![Vec::new(); gw * gh];
    for &i in cand {
        let p = pos[i as usize];
        let n = normals[i as usize];
        if p.z <= 0.0 || n.dot(&p.normalize()).abs() > 0.3 {
            continue;
        }
        let (Some((u, v)), Some((u2, v2))) = (k.project(&p), k.project(&(p + n * 20.0))) else {
            continue;
        };
        let (mu, mv) = (u2 - u, v2 - v);
        let l = (mu * mu + mv * mv).sqrt();
        if l < 1e-6 || u < 0.0 || v < 0.0 {
            continue;
        }
        let (cu, cv) = ((u / cell) as usize, (v / cell) as usize);
        if cu < gw && cv < gh {
            buckets[cv * gw + cu].push((i, u, v, mu / l, mv / l));
        }
    }
    for &b in &grid.boundary {
        let (bu, bv) = ((b as usize % k.width) as f64, (b as usize / k.width) as f64);
        let (cu, cv) = ((bu / cell) as isize, (bv / cell) as isize);
        let mut best: Option<(f64, OutlinePoint)> = None;
        // The squared distance (px²) of the nearest arm's or hand's outline vertex.
        let mut limb_d2 = f64::INFINITY;
        for dv in -1..=1 {
            for du in -1..=1 {
                let (x, y) = (cu + du, cv + dv);
                if x < 0 || y < 0 || x >= gw as isize || y >= gh as isize {
                    continue;
                }
                for c in &buckets[y as usize * gw + x as usize] {
                    let d2 = (c.1 - bu).powi(2) + (c.2 - bv).powi(2);
                    if !kinds[c.0 as usize].is_body() {
                        limb_d2 = limb_d2.min(d2);
                    }
                    if best.is_none_or(|b| d2 < b.0) {
                        best = Some((d2, *c));
                    }
                }
            }
        }
        let Some((d2, (i, u, v, mu, mv))) = best else {
            continue;
        };
        if d2 > gate_px * gate_px || kinds[i as usize] == OutlineKind::Held {
            continue;
        }
        let e = (bu - u) * mu + (bv - v) * mv;
        let clear = limb_d2 > gate_px * gate_px;
        let s = if kinds[i as usize].is_body() && clear {
            OUTLINE_EDGE_PX
        } else {
            0.0
        };
        let slack = if kinds[i as usize] == OutlineKind::Trunk && clear {
            OUTLINE_TRUNK_SLACK_PX
        } else {
            OUTLINE_SLACK_PX
        };
        if e < slack {
            continue;
        }
        let p = pos[i as usize];
        let j = grid.point_of[b as usize] as usize;
        if (frame.points[j].z - p.z).abs() > 150.0 {
            continue;
        }
        let t = k.ray(bu + mu * s, bv + mv * s) * p.z;
        let d = t - p;
        if d.norm() < 1e-9 {
            continue;
        }
        quad_of(targets, i).add(weight, &t, &d.normalize(), 0.03);
    }
}
