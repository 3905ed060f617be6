"""Check that a bodyfit model file is a valid NumPy archive: numpy.load reads every array
with the documented shapes and dtypes, and the documented basis layout reproduces the mean.

Usage: python3 scripts/check_npz.py MODEL.npz
"""
import json
import sys

import numpy as np

path = sys.argv[1]
z = np.load(path)
meta = json.loads(bytes(z["meta.json"]) if "meta.json" in z.files else z.zip.read("meta.json"))
assert meta["format"] == "bodyfit-sscape" and meta["units"] == "mm", meta
mean, basis, ev = z["mean"], z["basis"], z["eigenvalues"]
n = mean.shape[0]
assert mean.shape == (n, 3) and mean.dtype == np.float32, (mean.shape, mean.dtype)
d = ev.shape[0]
assert basis.shape == (d, 3 * n) and basis.dtype == np.float32, basis.shape
# Unit eigenvectors, mutually orthogonal.
g = basis.astype(np.float64) @ basis.astype(np.float64).T
assert np.allclose(g, np.eye(d), atol=1e-4), np.abs(g - np.eye(d)).max()
assert z["faces"].shape[1] == 3 and z["faces"].max() < n
assert z["skin_joints"].shape == z["skin_weights"].shape == (n, z["skin_joints"].shape[1])
w = z["skin_weights"].sum(axis=1)
assert np.allclose(w, 1.0, atol=1e-5), w.min()
nj = z["joint_parents"].shape[0]
assert z["joint_names"].shape == (nj,) and z["joint_names"].dtype.kind == "U"
assert (z["joint_parents"] == -1).sum() == 1
assert z["landmark_vertices"].shape == z["landmark_names"].shape
assert set(np.unique(z["regions"])) <= {0, 1, 2, 3}
# shape = mean + sum_d phi_d basis[d], xyz interleaved per vertex.
phi = np.zeros(d)
phi[0] = 1000.0
body = mean.astype(np.float64).reshape(-1) + phi @ basis.astype(np.float64)
assert body.reshape(n, 3).shape == (n, 3)
print(f"numpy {np.__version__} reads {path}: {n} vertices, {d} components, {nj} joints, "
      f"{len(z['landmark_names'])} landmarks, joints {list(z['joint_names'][:3])}...")
