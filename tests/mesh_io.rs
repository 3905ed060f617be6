//! Mesh and point-cloud file round trips, files from other writers, and bad input.

use bodyfit::geometry::mesh::{check_closed_manifold, edges, vertex_normals, Adjacency};
use bodyfit::geometry::{Mesh, Vec3};
use bodyfit::io::obj::{parse_obj, read_obj, write_obj};
use bodyfit::io::ply::{parse_ply, read_ply, read_ply_file, write_ply, PlyWriteOptions};
use std::path::Path;

fn cube() -> Mesh {
    let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let positions = vec![
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(0., 1., 0.),
        p(0., 0., 1.),
        p(1., 0., 1.),
        p(1., 1., 1.),
        p(0., 1., 1.),
    ];
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [1, 2, 6, 5],
        [0, 4, 7, 3],
    ];
    let faces = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh::new(positions, faces)
}

/// A mesh with awkward values: non-representable decimals, normals and colours.
fn awkward() -> Mesh {
    let mut m = cube();
    for (i, p) in m.positions.iter_mut().enumerate() {
        *p = *p * 123.456789 + Vec3::new(0.1 * i as f64, -1e-7, 1.0 / 3.0);
    }
    m.compute_normals();
    m.colors = Some((0..8).map(|i| [i as u8 * 30, 255 - i as u8, 7]).collect());
    m
}

fn f32_mesh(m: &Mesh) -> Mesh {
    let r = |v: &Vec3| v.map(|x| x as f32 as f64);
    Mesh {
        positions: m.positions.iter().map(r).collect(),
        normals: m.normals.as_ref().map(|n| n.iter().map(r).collect()),
        colors: m.colors.clone(),
        faces: m.faces.clone(),
    }
}

#[test]
fn ply_round_trips_exactly_in_every_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let m = awkward();
    for ascii in [false, true] {
        for double in [false, true] {
            let path = dir.path().join(format!("m_{ascii}_{double}.ply"));
            let opts = PlyWriteOptions {
                ascii,
                double,
                ..Default::default()
            };
            write_ply(&path, &m, &opts).unwrap();
            let back = read_ply_file(&path).unwrap();
            let expect = if double { m.clone() } else { f32_mesh(&m) };
            assert_eq!(back.mesh, expect, "ascii={ascii} double={double}");
            assert_eq!(back.units(), Some("mm"));
        }
    }
}

#[test]
fn obj_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let m = awkward();
    let path = dir.path().join("m.obj");
    write_obj(&path, &m, "mm").unwrap();
    let back = read_obj(&path).unwrap();
    assert_eq!(back, m);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("# units: mm"));
}

#[test]
fn point_cloud_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = awkward();
    m.faces.clear();
    let path = dir.path().join("pc.ply");
    write_ply(
        &path,
        &m,
        &PlyWriteOptions {
            double: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(read_ply(&path).unwrap(), m);
}

#[test]
fn ply_from_other_writers() {
    // Extra properties (confidence, a per-face list of texture coords), uint8 count with
    // uint32 indices, float colours, a quad, an extra element, comments and obj_info.
    let text = "ply\r\nformat ascii 1.0\r\ncomment made by another tool\r\nobj_info scanner x\r\n\
        element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
        property float confidence\r\nproperty float red\r\nproperty float green\r\nproperty float blue\r\n\
        element face 1\r\nproperty list uint8 uint32 vertex_index\r\nproperty list uchar float texcoord\r\n\
        element camera 1\r\nproperty float view_px\r\nend_header\r\n\
        0 0 0 0.5 1 0 0\r\n1 0 0 0.5 0 1 0\r\n1 1 0 0.5 0 0 1\r\n0 1 0 0.5 1 1 1\r\n\
        4 0 1 2 3 8 0 0 1 0 1 1 0 1\r\n\r\n7.5\r\n";
    let f = parse_ply(Path::new("other.ply"), text.as_bytes()).unwrap();
    assert_eq!(f.mesh.positions.len(), 4);
    assert_eq!(f.mesh.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(f.mesh.colors.as_ref().unwrap()[1], [0, 255, 0]);
    assert!(f.mesh.normals.is_none());
    assert_eq!(f.comments[0], "made by another tool");

    // Binary big endian with double coordinates, short-indexed faces and an int property.
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
        property double z\nproperty int flags\nelement face 1\nproperty list uchar ushort vertex_indices\nend_header\n"
        .to_vec();
    for (i, p) in [[0.0f64, 0.0, 0.0], [2.5, 0.0, 0.0], [0.0, -3.25, 1.0]]
        .iter()
        .enumerate()
    {
        for x in p {
            b.extend_from_slice(&x.to_be_bytes());
        }
        b.extend_from_slice(&(i as i32).to_be_bytes());
    }
    b.push(3);
    for v in [0u16, 1, 2] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    let f = parse_ply(Path::new("be.ply"), &b).unwrap();
    assert_eq!(f.mesh.positions[2], Vec3::new(0.0, -3.25, 1.0));
    assert_eq!(f.mesh.faces, vec![[0, 1, 2]]);
}

#[test]
fn obj_from_other_writers_with_quads_and_texture_coordinates() {
    let text = "# exported\nmtllib a.mtl\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
        vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\ng top\nusemtl skin\ns off\n\
        f 1/1/1 2/2/1 3/3/1 4/4/1\nf -4/1 -2/3 -1/4\n";
    let m = parse_obj(Path::new("q.obj"), text.as_bytes()).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
    assert_eq!(m.normals.as_ref().unwrap()[3], Vec3::new(0.0, 0.0, 1.0));
}

fn err(r: bodyfit::Result<impl std::fmt::Debug>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn bad_ply_input_gives_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let m = awkward();
    // Truncated binary file.
    let path = dir.path().join("trunc.ply");
    write_ply(&path, &m, &PlyWriteOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 20]).unwrap();
    let e = err(read_ply(&path));
    assert!(e.contains("trunc.ply") && e.contains("truncated"), "{e}");

    // Wrong counts in an ASCII file: the header claims more vertices than there are lines.
    let ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n";
    let e = err(parse_ply(Path::new("counts.ply"), ascii.as_bytes()));
    assert!(e.contains("counts.ply") && e.contains("line"), "{e}");
    let few = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1\n";
    let e = err(parse_ply(Path::new("few.ply"), few.as_bytes()));
    assert!(
        e.contains("few.ply, line 9") && e.contains("fewer values"),
        "{e}"
    );

    // NaN coordinate in a mesh, with its line; a point cloud (no faces) reads it, for its
    // consumer to drop (scanner output has such points).
    let nan = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 1\n0 1 0\n3 0 1 2\n";
    let e = err(parse_ply(Path::new("nan.ply"), nan.as_bytes()));
    assert!(
        e.contains("nan.ply, line 11") && e.contains("non-finite"),
        "{e}"
    );
    let cloud = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 nan 1\n";
    let m = parse_ply(Path::new("cloud.ply"), cloud.as_bytes())
        .unwrap()
        .mesh;
    assert!(m.positions.len() == 2 && m.positions[1].y.is_nan());

    // A face pointing past the vertices.
    let face = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
    let e = err(parse_ply(Path::new("face.ply"), face.as_bytes()));
    assert!(e.contains("vertex 7"), "{e}");

    // Bad header, unknown type, a header claiming 10^12 vertices.
    let e = err(parse_ply(Path::new("h.ply"), b"plx\n"));
    assert!(
        e.contains("h.ply, line 1") && e.contains("not a PLY"),
        "{e}"
    );
    let e = err(parse_ply(
        Path::new("t.ply"),
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n",
    ));
    assert!(e.contains("t.ply, line 4") && e.contains("quux"), "{e}");
    let e = err(parse_ply(
        Path::new("big.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n",
    ));
    assert!(e.contains("big.ply, line 3") && e.contains("limit"), "{e}");
    let e = err(parse_ply(
        Path::new("big2.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
    ));
    assert!(e.contains("big2.ply") && e.contains("only 0 bytes"), "{e}");
    let e = err(read_ply(&dir.path().join("missing.ply")));
    assert!(e.contains("missing.ply"), "{e}");
}

#[test]
fn bad_obj_input_gives_clear_errors() {
    let e = err(parse_obj(
        Path::new("a.obj"),
        b"v 0 0 0\nv 1 0 0\nf 1 2 3\n",
    ));
    assert!(
        e.contains("a.obj, line 3") && e.contains("out of range"),
        "{e}"
    );
    let e = err(parse_obj(Path::new("b.obj"), b"v 0 0\n"));
    assert!(e.contains("b.obj, line 1"), "{e}");
    let e = err(parse_obj(Path::new("c.obj"), b"v 0 0 0\nv 1 inf 0\n"));
    assert!(
        e.contains("c.obj, line 2") && e.contains("non-finite"),
        "{e}"
    );
    let e = err(parse_obj(
        Path::new("d.obj"),
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
    ));
    assert!(e.contains("d.obj, line 4"), "{e}");
    let e = err(parse_obj(Path::new("e.obj"), b"\xff\xfe"));
    assert!(e.contains("e.obj") && e.contains("UTF-8"), "{e}");
}

#[test]
fn normals_and_adjacency() {
    let m = cube();
    let n = vertex_normals(&m.positions, &m.faces);
    // Vertex 6 is in two +z, one +y and two +x triangles of equal area: area weighting
    // gives (2, 1, 2) / 3.
    let d = Vec3::new(2.0, 1.0, 2.0) / 3.0;
    assert!((n[6] - d).norm() < 1e-12, "{:?}", n[6]);
    assert!((m.area() - 6.0).abs() < 1e-12);
    // 12 triangles of a cube: 18 edges (12 box edges + 6 diagonals).
    assert_eq!(edges(&m.faces).len(), 18);
    let adj = Adjacency::from_faces(8, &m.faces);
    let total: usize = (0..8).map(|i| adj.of(i).len()).sum();
    assert_eq!(total, 36);
    assert!(adj.of(0).contains(&1) && !adj.of(0).contains(&6));
    check_closed_manifold(&m.faces).unwrap();
    let mut open = m.faces.clone();
    open.pop();
    assert!(check_closed_manifold(&open)
        .unwrap_err()
        .contains("boundary"));
    let mut flipped = m.faces.clone();
    flipped[0].swap(1, 2);
    assert!(check_closed_manifold(&flipped).is_err());
}

#[test]
fn writes_are_atomic_and_leave_no_temp_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.ply");
    write_ply(&path, &cube(), &PlyWriteOptions::default()).unwrap();
    // An invalid mesh fails before touching the existing file.
    let mut bad = cube();
    bad.faces.push([0, 1, 99]);
    assert!(write_ply(&path, &bad, &PlyWriteOptions::default()).is_err());
    assert_eq!(read_ply(&path).unwrap().faces.len(), 12);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}
