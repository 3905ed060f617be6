"""The Python package against the command line on the committed fixtures: the same bodies,
the same registrations, the same error messages. Run by scripts/test.sh after it builds and
installs the wheel (BODYFIT_BIN names the release binary; the repository root is found from
this file)."""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import bodyfit

ROOT = pathlib.Path(__file__).resolve().parents[2]
F1 = ROOT / "fixtures" / "kinect" / "F1"
BIN = os.environ.get("BODYFIT_BIN", str(ROOT / "target" / "release" / "bodyfit"))


def cli(*args):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def read_ply_vertices(path):
    """The vertex block of a binary little-endian PLY with float properties (bodyfit's
    own meshes and scans): an (N, P) float64 array of x, y, z[, nx, ny, nz]."""
    data = pathlib.Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header
    n, props, in_vertex = 0, [], False
    for line in header:
        w = line.split()
        if w[:2] == ["element", "vertex"]:
            n, in_vertex = int(w[2]), True
        elif w[:1] == ["element"]:
            in_vertex = False
        elif w[:1] == ["property"] and in_vertex:
            assert w[1] == "float", line
            props.append(w[2])
    v = np.frombuffer(data[end:end + 4 * n * len(props)], dtype="<f4").reshape(n, len(props))
    return v.astype(np.float64)


def frames(d=F1):
    front = np.array(Image.open(d / "front.png"))
    back = np.array(Image.open(d / "back.png"))
    k = json.loads((d / "intrinsics.json").read_text())
    m = k["intrinsic_matrix"]  # Open3D: column-major
    K = np.array([[m[0], m[3], m[6]], [m[1], m[4], m[7]], [m[2], m[5], m[8]]])
    return front, back, K


@pytest.fixture(scope="module")
def cli_f1(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "F1"
    cli("reconstruct", "--front", F1 / "front.png", "--back", F1 / "back.png", "--out", out)
    return out


@pytest.fixture(scope="module")
def py_f1():
    front, back, K = frames()
    assert front.dtype == np.uint16 and front.shape == (480, 640)
    return bodyfit.reconstruct(front, back, K)


def test_model_pose_is_the_cli_body(cli_f1):
    params = json.loads((cli_f1 / "params.json").read_text())
    model = bodyfit.load_model(params["model"])
    assert model.path == "builtin:broad" and model.n_vertices == 6500
    assert model.n_pose == 6 + len(model.joint_names) - 1
    v, f = model.pose(params["shape"], scale=params["scale"])
    ply = read_ply_vertices(cli_f1 / "shape.ply")[:, :3]
    # The PLY holds float32: agreement to its precision.
    assert np.abs(v - ply).max() < 1e-3
    assert f.shape == (12996, 3) and f.dtype == np.int64 and f.max() == 6499
    # Each frame's pose from params.json, as the CLI posed fit_front.ply and fit_back.ply.
    for side in ["front", "back"]:
        pose = dict(params["poses"][side], scale=params["scale"])
        v, _ = model.pose(params["shape"], pose)
        ply = read_ply_vertices(cli_f1 / f"fit_{side}.ply")[:, :3]
        assert np.abs(v - ply).max() < 1e-3, side
    # A flat pose vector gives the same body as the dict.
    p = params["poses"]["front"]
    flat = p["rotation"] + p["translation"] + p["angles"]
    a, _ = model.pose(params["shape"], flat, scale=params["scale"])
    b, _ = model.pose(params["shape"], dict(p, scale=params["scale"]))
    assert np.array_equal(a, b)


def test_reconstruct_gives_the_cli_body(cli_f1, py_f1):
    params = json.loads((cli_f1 / "params.json").read_text())
    r = py_f1
    # The same fit, to the last bit of the JSON numbers (shortest round-trip floats).
    assert np.abs(r["shape"] - np.array(params["shape"])).max() <= 1e-9
    assert abs(r["scale"] - params["scale"]) <= 1e-12
    for side in ["front", "back"]:
        for key in ["rotation", "translation", "angles"]:
            a, b = np.array(r["poses"][side][key]), np.array(params["poses"][side][key])
            assert np.abs(a - b).max() <= 1e-9, (side, key)
    model = bodyfit.load_model()
    v, _ = model.pose(params["shape"], scale=params["scale"])
    assert np.abs(r["standard"] - v).max() <= 1e-9
    for side in ["front", "back"]:
        v, _ = model.pose(params["shape"], dict(params["poses"][side], scale=params["scale"]))
        assert np.abs(r[f"fit_{side}"] - v).max() <= 1e-9, side
    file = json.loads((cli_f1 / "measurements.json").read_text())
    for key in ["measurements", "ansur"]:
        m = file[key]
        assert r[key].keys() == m.keys()
        for k in m:
            assert abs(r[key][k] - m[k]) <= 1e-9, (key, k)
    # Mass from the volume at 1.02 kg/L, BMI from the mass and the stature.
    a = r["ansur"]
    assert abs(a["mass_kg"] - 1.02 * a["volume_l"]) <= 1e-9
    assert abs(a["bmi"] - a["mass_kg"] / (a["stature"] / 1000) ** 2) <= 1e-9
    rep = json.loads((cli_f1 / "report.json").read_text())
    assert r["report"]["points"] == rep["points"]
    assert r["warnings"] == rep["warnings"] == []
    assert r["faces"].shape == (12996, 3)


def test_float_metres_and_masks(py_f1):
    front, back, K = frames()
    # Float depth in metres (an EXR's or Open3D's float image) is the same frame.
    r = bodyfit.reconstruct(front.astype(np.float32) / 1000.0, back.astype(np.float32) / 1000.0, K)
    assert np.abs(r["standard"] - py_f1["standard"]).max() < 1e-6
    # A transposed view is read in its logical order.
    r2 = bodyfit.reconstruct(np.ascontiguousarray(front.T).T, back, K, model=bodyfit.load_model())
    assert np.array_equal(r2["standard"], py_f1["standard"])
    # The renderer's person masks (as --mask-front / --mask-back).
    mf = np.array(Image.open(F1 / "front_mask.png")) > 0
    mb = np.array(Image.open(F1 / "back_mask.png")) > 0
    r3 = bodyfit.reconstruct(front, back, K, mask_front=mf, mask_back=mb)
    gap = np.linalg.norm(r3["standard"] - py_f1["standard"], axis=1).mean()
    assert gap < 4.0, gap
    # Float masks with NaN as background (numpy's astype(bool) makes NaN person): the same.
    nf = np.where(mf, 1.0, np.nan)
    nb = np.where(mb, 1.0, np.nan)
    r4 = bodyfit.reconstruct(front, back, K, mask_front=nf, mask_back=nb)
    assert np.array_equal(r4["standard"], r3["standard"])


def test_errors_are_python_exceptions_with_the_cli_messages(tmp_path):
    front, back, K = frames()
    with pytest.raises(bodyfit.BodyfitError, match="looks transposed"):
        bodyfit.reconstruct(front, back, K.T)
    with pytest.raises(bodyfit.BodyfitError, match="both must come from one sensor"):
        bodyfit.reconstruct(front, back[:424, :512], K)
    with pytest.raises(bodyfit.BodyfitError, match="2-D depth array"):
        bodyfit.reconstruct(front[None], back, K)
    with pytest.raises(bodyfit.BodyfitError, match="depth scale must be positive"):
        bodyfit.reconstruct(front, back, K, depth_scale=0.0)
    with pytest.raises(bodyfit.BodyfitError, match="the front and back views are the same reading"):
        bodyfit.reconstruct(front, front, K)
    with pytest.raises(bodyfit.BodyfitError, match="no such built-in model"):
        bodyfit.load_model("builtin:tall")
    missing = tmp_path / "missing.npz"
    with pytest.raises(bodyfit.BodyfitError, match="missing.npz"):
        bodyfit.load_model(str(missing))
    # An empty frame: the message the CLI prints for it.
    empty = np.zeros_like(front)
    Image.fromarray(empty).save(tmp_path / "empty.png")
    r = subprocess.run(
        [BIN, "reconstruct", "--front", tmp_path / "empty.png", "--back", F1 / "back.png",
         "--intrinsics", F1 / "intrinsics.json", "--out", tmp_path / "o"],
        capture_output=True, text=True)
    assert r.returncode != 0
    with pytest.raises(bodyfit.BodyfitError) as e:
        bodyfit.reconstruct(empty, back, K)
    cli_msg = r.stderr.strip().split(": ", 3)[-1]
    assert cli_msg in str(e.value), (cli_msg, str(e.value))
    model = bodyfit.load_model()
    with pytest.raises(bodyfit.BodyfitError, match="101 coefficients"):
        model.pose(np.zeros(101))
    with pytest.raises(bodyfit.BodyfitError, match="the model needs 30"):
        model.pose(None, np.zeros(7))


def test_measure_checks_units_frame_order_and_types(py_f1):
    body = py_f1["standard"]
    want = bodyfit.measure(body)
    assert want["warnings"] == []
    # Metres, a nested list, a body stored y up: the same measurements, each with a warning.
    with pytest.warns(UserWarning, match="looks like metres"):
        m = bodyfit.measure(body / 1000.0)
    assert abs(m["stature_mm"] - want["stature_mm"]) < 1e-6
    assert bodyfit.measure(body.tolist())["stature_mm"] == want["stature_mm"]
    yup = body[:, [0, 2, 1]] * np.array([1.0, 1.0, -1.0])
    with pytest.warns(UserWarning, match="turned (89|90|91) degrees from the model"):
        m = bodyfit.measure(yup)
    assert abs(m["stature_mm"] - want["stature_mm"]) < 10.0
    assert abs(m["chest_girth_mm"] - want["chest_girth_mm"]) < 10.0
    # A shuffled vertex order, NaN, the wrong types: errors naming the argument.
    with pytest.raises(bodyfit.BodyfitError, match="not in the template's vertex order"):
        bodyfit.measure(np.random.default_rng(1).permutation(body))
    nan = body.copy()
    nan[7] = np.nan
    with pytest.raises(bodyfit.BodyfitError, match="1 of 6500 vertices are not finite"):
        bodyfit.measure(nan)
    with pytest.raises(TypeError, match="vertices: expected an \\(N, 3\\) array of numbers, got None"):
        bodyfit.measure(None)
    with pytest.raises(TypeError, match="complex"):
        bodyfit.measure(body.astype(complex))
    with pytest.raises(TypeError, match="8-bit"):
        bodyfit.measure(body.astype(np.int8))


def test_reconstruct_argument_errors_name_the_argument():
    front, back, K = frames()
    with pytest.raises(ValueError, match="components: -1"):
        bodyfit.reconstruct(front, back, K, components=-1)
    with pytest.raises(TypeError, match="front: expected a 2-D numpy array"):
        bodyfit.reconstruct(None, back, K)
    with pytest.raises(bodyfit.BodyfitError, match="the frame is empty"):
        bodyfit.reconstruct(np.zeros((0, 0), np.uint16), back, K)
    bad = K.copy()
    bad[0, 0] = -bad[0, 0]
    with pytest.raises(bodyfit.BodyfitError, match="focal lengths must be positive"):
        bodyfit.reconstruct(front, back, bad)


def test_up_is_checked_and_a_floor_in_view_wins():
    front, back, K = frames()
    with pytest.raises(bodyfit.BodyfitError, match="up: expected three numbers"):
        bodyfit.reconstruct(front, back, K, up=[0.0, -1.0])
    with pytest.raises(bodyfit.BodyfitError, match="is not a direction"):
        bodyfit.reconstruct(front, back, K, up=[0.0, 0.0, 0.0])
    r = bodyfit.reconstruct(front, back, K, up=np.array([1.0, 0.0, 0.0]))
    assert any("the floor in view stands 90 degrees" in w for w in r["warnings"]), r["warnings"]


def test_register_gives_the_cli_registration(tmp_path):
    scan = F1 / "laser" / "scan.ply"
    lms = json.loads((F1 / "laser" / "landmarks.json").read_text())["landmarks"]
    out = tmp_path / "reg"
    cli("register", "--scan", scan, "--scan-landmarks", F1 / "laser" / "landmarks.json", "--out", out)
    pts = read_ply_vertices(scan)
    r = bodyfit.register(pts[:, :3], pts[:, 3:6], lms)
    reg = read_ply_vertices(out / "registered.ply")[:, :3]
    assert np.abs(r["vertices"] - reg).max() < 1e-3
    affines = np.load(out / "affines.npy")
    assert affines.shape == r["affines"].shape == (6500, 3, 4)
    # The command line reads the JSON file's numbers correctly rounded (serde_json's
    # float_roundtrip), as Python does: with a last bit off, a registration's correspondences
    # can flip (6 mm at a head vertex of F1, measured on template v2).
    assert np.abs(affines - r["affines"]).max() <= 1e-6
    assert r["report"]["landmarks_used"] == json.loads((out / "report.json").read_text())["landmarks_used"]
    with pytest.raises(bodyfit.BodyfitError, match="no landmark names in common"):
        bodyfit.register(pts[:, :3], pts[:, 3:6], {"Nowhere": [0, 0, 0]})


def test_the_readme_example_runs_as_shown():
    import re

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Python"):]
    code = section[section.index("```python\n") + 10:section.index("\n```\n")]
    said = re.search(r"prints `([^`]*)`, `([^`]*)` and `([^`]*)`", section).groups()
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == list(said)
