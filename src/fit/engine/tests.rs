//! Unit tests of the engine's pair terms and frame targets.

use super::*;
use crate::sensor::camera::Intrinsics;

/// A 40 x 40 camera (f = 40 px) looking at a wall 3 m away, with a person: a 10 x 10
/// pixel square of points 2 m away (columns and rows 15-24), and one pixel without a
/// reading at (5, 20).
fn scene() -> (FrameTarget, PixelGrid) {
    let k = Intrinsics {
        width: 40,
        height: 40,
        fx: 40.0,
        fy: 40.0,
        cx: 19.5,
        cy: 19.5,
    };
    let mut depth = vec![3000.0f32; 40 * 40];
    depth[20 * 40 + 5] = 0.0;
    let (mut points, mut pixels) = (Vec::new(), Vec::new());
    for v in 15..25 {
        for u in 15..25 {
            depth[v * 40 + u] = 2000.0;
            points.push(k.ray(u as f64, v as f64) * 2000.0);
            pixels.push(v * 40 + u);
        }
    }
    let normals = vec![Vec3::new(0.0, 0.0, -1.0); points.len()];
    let grid = PixelGrid::new(k, &pixels, &depth);
    (FrameTarget::new(points, normals, true).unwrap(), grid)
}

/// The minimiser of one vertex's quadratic term.
fn pulled_to(q: &Quad) -> Vec3 {
    q.a.try_inverse().unwrap() * q.b
}

#[test]
fn the_soles_move_together_until_the_lowest_touches_the_floor() {
    // The mean body 3 mm above a floor (z = 0): every foot vertex within the band of
    // the lowest is pulled down by the same 3 mm, so the lowest meets the floor and the
    // others keep their heights above it (the sole keeps its shape).
    let m = crate::model::file::read_model(std::path::Path::new("builtin:broad")).unwrap();
    let mut pos = m.posed(&[], &m.zero_pose());
    let low = (0..pos.len())
        .filter(|&i| m.regions[i] == Region::Feet)
        .map(|i| pos[i].z)
        .fold(f64::INFINITY, f64::min);
    for p in &mut pos {
        p.z += 3.0 - low;
    }
    let usable: Vec<u32> = (0..pos.len() as u32).collect();
    let opts = FitOptions {
        floor_weight: 0.3,
        point_to_point: 0.0,
        ..FitOptions::default()
    };
    let mut targets = Vec::new();
    let up = Vec3::new(0.0, 0.0, 1.0);
    add_floor_pairs(&m, &pos, &usable, (up, 0.0), &opts, &mut targets);
    let band = usable
        .iter()
        .filter(|&&i| m.regions[i as usize] == Region::Feet && pos[i as usize].z < 13.0)
        .count();
    assert!(
        band > 10 && targets.len() == band,
        "{} of {band}",
        targets.len()
    );
    let mut lowest = f64::INFINITY;
    for (i, q) in &targets {
        // A pair along the floor's normal (z) fixes only its target's height: b.z / a_zz.
        let h = q.b.z / q.a[(2, 2)];
        assert!((h - (pos[*i as usize].z - 3.0)).abs() < 1e-9, "{h}");
        lowest = lowest.min(h);
    }
    assert!(lowest.abs() < 1e-9, "{lowest}");
}

#[test]
fn a_vertex_pairs_with_the_point_at_its_pixel() {
    let (mut frame, g) = scene();
    let k = g.intrinsics;
    // A vertex on the ray of pixel (15, 20), 1 m from the camera, in front of the
    // square of points 2 m away: the nearest point is the one at column 17 (the same
    // x, -112.5 mm), the projective one the point read at column 15.
    let v = k.ray(15.0, 20.0) * 1000.0;
    let column = |j: usize| k.project(&frame.points[j]).unwrap().0;
    let (j, d) = data_point_for(&frame, &v, true);
    assert_eq!(
        j,
        data_point_for(&frame, &v, false).0,
        "no image: the nearest"
    );
    assert!((column(j) - 17.0).abs() < 1e-6, "{}", column(j));
    frame.image = Some(g);
    let (j2, d2) = data_point_for(&frame, &v, true);
    assert!((column(j2) - 15.0).abs() < 1e-6, "{}", column(j2));
    assert!((d2 - (frame.points[j2] - v).norm()).abs() < 1e-9 && d2 > d);
    // Without the option, or over a pixel without the person's point: the nearest.
    assert_eq!(data_point_for(&frame, &v, false).0, j);
    let off = k.ray(5.0, 5.0) * 1000.0;
    assert_eq!(
        data_point_for(&frame, &off, true).0,
        frame.index.nearest(&off).0
    );
}

#[test]
fn the_grid_knows_the_silhouette_and_the_nearest_held_pixel() {
    let (_, g) = scene();
    // The square's border: 4 x 10 - 4 pixels.
    assert_eq!(g.boundary.len(), 36);
    assert!(g.boundary.iter().all(|&b| {
        let (u, v) = (b % 40, b / 40);
        u == 15 || u == 24 || v == 15 || v == 24
    }));
    // A wall pixel 3 columns left of the square finds a square pixel 3 away; the
    // pixel beside the unread one finds that; one 12 away from both, none.
    let held = |u: usize, v: usize| g.nearest_held[v * 40 + u];
    let h = held(12, 20) as usize;
    assert_eq!(h % 40, 15);
    assert!((17..=23).contains(&(h / 40)));
    assert_eq!(held(6, 20) as usize, 20 * 40 + 5);
    assert_eq!(held(39, 0), u32::MAX);
    // A person filling the top half of a frame (cut off by its edges) has a silhouette
    // only along row 4.
    let k = Intrinsics {
        width: 10,
        height: 10,
        ..g.intrinsics
    };
    let top: Vec<usize> = (0..50).collect();
    let g = PixelGrid::new(k, &top, &[1000.0; 100]);
    let rows: Vec<u32> = g.boundary.iter().map(|b| b / 10).collect();
    assert_eq!(rows, [4; 10]);
}

#[test]
fn a_vertex_over_the_wall_is_pulled_to_the_silhouette_and_one_in_front_back() {
    let (frame, g) = scene();
    let k = g.intrinsics;
    // Vertex 0 over wall pixel (12, 20), 2 m away: pulled sideways to the ray through
    // the outer edge of its nearest square pixel (column 15), half a pixel towards it.
    // Vertex 1 over the square, 100 mm in front of it: pulled back to 20 mm in front.
    // Vertex 2 over the square, 10 mm in front (within the margin): left alone.
    // Vertex 3 over the wall but 3.05 m away (behind the wall's reading): left alone.
    let pos = vec![
        k.ray(12.0, 20.0) * 2000.0,
        k.ray(20.0, 20.0) * 1900.0,
        k.ray(18.0, 18.0) * 1990.0,
        k.ray(5.0, 5.0) * 3050.0,
    ];
    let normals = vec![Vec3::new(0.0, 0.0, -1.0); 4];
    let mut targets = Vec::new();
    add_free_space_pairs(&frame, &g, &pos, &normals, &[0, 1, 2, 3], 0.1, &mut targets);
    let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
    assert_eq!(ids, [0, 1]);
    let t0 = pulled_to(&targets[0].1);
    let (u, v) = k.project(&t0).unwrap();
    let h = g.nearest_held[20 * 40 + 12] as usize;
    let (hu, hv) = ((h % 40) as f64, (h / 40) as f64);
    assert_eq!(hu, 15.0);
    let edge = ((u - hu).powi(2) + (v - hv).powi(2)).sqrt();
    assert!(
        (edge - FREE_SPACE_EDGE_PX).abs() < 1e-6 && u < hu,
        "pulled to ({u}, {v}), the pixel ({hu}, {hv})"
    );
    assert!((t0.z - 2000.0).abs() < 1e-6);
    let t1 = pulled_to(&targets[1].1);
    assert!((t1.z - 1980.0).abs() < 1e-6, "{t1:?}");
    // Weight falls off with the distance pulled (3 px at 2 m: 150 mm).
    let d = (t0 - pos[0]).norm();
    assert!((targets[0].1.w - 0.1 / (1.0 + (d / 100.0).powi(2))).abs() < 1e-12);
}

#[test]
fn a_silhouette_pixel_outside_the_outline_pulls_the_outline_out() {
    let (frame, g) = scene();
    let k = g.intrinsics;
    // Outline vertices on the square's left side, 2 columns inside it (column 17),
    // normal pointing left: the silhouette pixels of column 15 lie outside by 2 px and
    // pull them out to column 15 at their depth. A vertex on the right side exactly at
    // the silhouette (column 24) is left alone; a hand's vertex on the top row is not
    // moved either.
    let mut pos = Vec::new();
    let mut normals = Vec::new();
    for v in 16..24 {
        pos.push(k.ray(17.0, v as f64) * 2000.0);
        normals.push(Vec3::new(-1.0, 0.0, 0.0));
    }
    pos.push(k.ray(24.0, 20.0) * 2000.0);
    normals.push(Vec3::new(1.0, 0.0, 0.0));
    pos.push(k.ray(20.0, 16.5) * 2000.0);
    normals.push(Vec3::new(0.0, -1.0, 0.0));
    // Every vertex an arm's (pulled to the pixels' centres) but the hand's, held.
    let mut kinds = vec![OutlineKind::Limb; pos.len()];
    kinds[9] = OutlineKind::Held;
    let outline = |kinds: &[OutlineKind], pos: &[Vec3], normals: &[Vec3]| {
        let cand: Vec<u32> = (0..pos.len() as u32).collect();
        let mut targets = Vec::new();
        add_outline_pairs(kinds, &frame, &g, pos, normals, &cand, 0.07, &mut targets);
        targets
    };
    let targets = outline(&kinds, &pos, &normals);
    let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
    assert_eq!(ids, (0..8).collect::<Vec<u32>>());
    // Each of the middle six takes the one pixel beside it, the end ones the corner's
    // pixels of the top and bottom rows too (columns 15 and 16: about column 15).
    for (i, q) in &targets {
        let t = pulled_to(q);
        let (u, v) = k.project(&t).unwrap();
        assert!((t.z - 2000.0).abs() < 1e-6, "{t:?}");
        if (1..=6).contains(i) {
            assert!((u - 15.0).abs() < 1e-6, "vertex {i} pulled to column {u}");
            assert!(
                (v - (16 + i) as f64).abs() < 1e-6,
                "vertex {i} pulled to row {v}"
            );
        } else {
            assert!((14.5..16.5).contains(&u), "vertex {i} pulled to column {u}");
        }
    }
    // The same hand matched by the fit (not held) is moved to the top row's pixels.
    kinds[9] = OutlineKind::Limb;
    let targets = outline(&kinds, &pos, &normals);
    let hand = targets
        .iter()
        .find(|t| t.0 == 9)
        .expect("the hand's vertex is moved");
    let (u, v) = k.project(&pulled_to(&hand.1)).unwrap();
    // Up from row 16.5 to about the top row (15), along which its pixels lie.
    assert!(
        (14.0..16.0).contains(&v) && (17.0..24.0).contains(&u),
        "to ({u}, {v})"
    );
    // The left side's vertices the body's (the hand held again): the middle six go to
    // the pixels' outer edge, half a pixel beyond column 15 along their normal; the
    // vertex at the silhouette stays where it is.
    kinds[..9].fill(OutlineKind::HeadOrLeg);
    kinds[9] = OutlineKind::Held;
    let targets = outline(&kinds, &pos, &normals);
    let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
    assert_eq!(ids, (0..8).collect::<Vec<u32>>());
    for (i, q) in targets.iter().filter(|t| (1..=6).contains(&t.0)) {
        let (u, v) = k.project(&pulled_to(q)).unwrap();
        assert!(
            (u - (15.0 - OUTLINE_EDGE_PX)).abs() < 1e-6,
            "vertex {i} pulled to column {u}"
        );
        assert!((v - (16 + i) as f64).abs() < 1e-6, "vertex {i} to row {v}");
    }
    // An arm's outline vertex inside the square at column 18.5 of row 20 (nearest no
    // pixel): a pixel within the gate (4 px) of it may be the arm's, and pulls the
    // body's vertex to its centre only.
    pos.push(k.ray(18.5, 20.0) * 2000.0);
    normals.push(Vec3::new(1.0, 0.0, 0.0));
    kinds.push(OutlineKind::Limb);
    let targets = outline(&kinds, &pos, &normals);
    let ids: Vec<u32> = targets.iter().map(|t| t.0).collect();
    assert_eq!(ids, (0..8).collect::<Vec<u32>>());
    let mut near = 0;
    for (i, q) in targets.iter().filter(|t| (1..=6).contains(&t.0)) {
        let (u, _) = k.project(&pulled_to(q)).unwrap();
        let d = ((18.5f64 - 15.0).powi(2) + (20.0 - (16 + i) as f64).powi(2)).sqrt();
        let want = if d <= OUTLINE_GATE_PX {
            near += 1;
            15.0
        } else {
            15.0 - OUTLINE_EDGE_PX
        };
        assert!((u - want).abs() < 1e-6, "vertex {i} pulled to column {u}");
    }
    assert_eq!(near, 3, "rows 19-21 lie within the gate of the arm");
}

#[test]
fn the_trunk_s_outline_must_reach_every_silhouette_pixel_s_centre() {
    let (frame, g) = scene();
    let k = g.intrinsics;
    // Outline vertices a third of a pixel inside the left side's silhouette pixels
    // (column 15): the centres of those pixels read the person, so a trunk's outline
    // there is pulled out to OUTLINE_EDGE_PX beyond them; a leg's is left inside half
    // a pixel's slack.
    let pos: Vec<Vec3> = (16..24).map(|v| k.ray(15.3, v as f64) * 2000.0).collect();
    let normals = vec![Vec3::new(-1.0, 0.0, 0.0); pos.len()];
    let cand: Vec<u32> = (0..pos.len() as u32).collect();
    let pulled = |kind: OutlineKind| {
        let kinds = vec![kind; pos.len()];
        let mut targets = Vec::new();
        add_outline_pairs(
            &kinds,
            &frame,
            &g,
            &pos,
            &normals,
            &cand,
            0.07,
            &mut targets,
        );
        targets
    };
    let trunk = pulled(OutlineKind::Trunk);
    assert_eq!(trunk.len(), pos.len());
    // The end ones take a corner pixel of the top or bottom row too.
    for (i, q) in &trunk {
        let (u, _) = k.project(&pulled_to(q)).unwrap();
        let err = (u - (15.0 - OUTLINE_EDGE_PX)).abs();
        let tol = if (1..=6).contains(i) { 1e-6 } else { 0.5 };
        assert!(err < tol, "vertex {i} pulled to column {u}");
    }
    assert!(pulled(OutlineKind::HeadOrLeg).is_empty());
}

#[test]
fn a_held_hand_takes_its_own_data_points() {
    // Two vertices over the square of points, at columns 16 and 23 of row 20: the first
    // matched, the second a held hand's. Without the hand every point pairs with the
    // first vertex (pulled to the square's centre, column 19.5); with it, only the
    // points nearer the first (columns 15-19, pulled to about column 17).
    let (frame, g) = scene();
    let k = g.intrinsics;
    let model = crate::model::synthetic::synthetic_model(0, 1);
    let pos = vec![k.ray(16.0, 20.0) * 2000.0, k.ray(23.0, 20.0) * 2000.0];
    let normals = vec![Vec3::new(0.0, 0.0, -1.0); 2];
    // Every pair at full weight (one pixel is 50 mm at 2 m here).
    let opts = FitOptions {
        robust_mm: 1e9,
        ..FitOptions::default()
    };
    let pairs = |sinks: &[u32], band: &[bool]| {
        let mut acc = vec![None; 2];
        data_to_model_pairs(
            &model,
            &pos,
            &normals,
            &frame,
            (&[0], sinks, band),
            1000.0,
            &opts,
            None,
            &mut acc,
        );
        acc
    };
    let column = |sinks: &[u32]| {
        let acc = pairs(sinks, &[]);
        assert!(acc[1].is_none(), "the held hand's vertex is not moved");
        let q = acc[0].as_ref().expect("the matched vertex is paired");
        (k.project(&pulled_to(q)).unwrap().0, q.w)
    };
    let (u_all, w_all) = column(&[]);
    let (u_own, w_own) = column(&[1]);
    assert!((u_all - 19.5).abs() < 0.05, "to column {u_all}");
    assert!((u_own - 17.0).abs() < 0.05, "to column {u_own}");
    assert!((w_own / w_all - 0.5).abs() < 1e-9, "{w_own} of {w_all}");
    // The matched vertex as the forearm's end beside the held hand: no pairs at all.
    let acc = pairs(&[1], &[true, false]);
    assert!(acc[0].is_none() && acc[1].is_none());
}

#[test]
fn the_depth_lattice_s_noise_is_its_step_over_root_12() {
    use crate::sensor::kinect::{v1_depth_step, v1_reading};
    // A tilted surface 2.9-3.1 m away read by a Kinect v1 (depths on its lattice, in mm
    // as a 16-bit PNG stores them), and read with 2 mm of noise off any lattice.
    let mut rng = crate::rng::Rng::new(3);
    let (mut lattice, mut exact) = (Vec::new(), Vec::new());
    for i in 0..200 {
        for j in 0..100 {
            let z = 2900.0 + i as f64 + 0.3 * j as f64;
            let read = (1000.0 * v1_reading(z / 1000.0, 0.5 * rng.normal())).round();
            lattice.push(Vec3::new(2.0 * j as f64, 2.0 * i as f64, read));
            exact.push(Vec3::new(
                2.0 * j as f64,
                2.0 * i as f64,
                z + 2.0 * rng.normal(),
            ));
        }
    }
    let want = 1000.0 * v1_depth_step(3.0) / 12f64.sqrt();
    let got = depth_lattice_noise_mm(&lattice);
    assert!((got - want).abs() < 0.05 * want, "{got} vs {want}");
    // Depths that are not quantised: no lattice.
    assert_eq!(depth_lattice_noise_mm(&exact), 0.0);
    assert_eq!(depth_lattice_noise_mm(&[]), 0.0);
}
