"""Write .npy/.npz files with numpy's own writer in the layouts numpy users produce:
Fortran order (a transposed or np.asfortranarray array), big-endian and bool dtypes, and a
model archive re-saved with every 2-D array in Fortran order and its floats big-endian.
The Rust test `tests/numpy_files.rs` reads them (scripts/test.sh sets
BODYFIT_NUMPY_CASES to the output folder).

Usage: python scripts/numpy_cases.py OUT_DIR MODEL.npz
"""
import json
import os
import sys
import zipfile

import numpy as np

out, model = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)

a = np.arange(24, dtype=np.float64).reshape(2, 3, 4) * 0.5 - 3.0
np.save(os.path.join(out, "c_f8.npy"), a)
np.save(os.path.join(out, "fortran_f8.npy"), np.asfortranarray(a))
np.save(os.path.join(out, "transposed_f4.npy"), a[0].astype(np.float32).T)
np.save(os.path.join(out, "big_f8.npy"), a.astype(">f8"))
np.save(os.path.join(out, "big_i4.npy"), (a * 2).astype(">i4"))
np.save(os.path.join(out, "big_fortran_u2.npy"), np.asfortranarray((a + 4).astype(">u2")))
np.save(os.path.join(out, "bool.npy"), a > 0)
np.save(os.path.join(out, "big_U.npy"), np.array(["hip", "knee_l"], dtype=">U6"))

# The model, every member re-saved by numpy: 2-D arrays in Fortran order, floats big-endian.
z = np.load(model)
members = {}
for name in z.files:
    if name.endswith(".json"):
        continue
    v = z[name]
    if v.dtype.kind == "f":
        v = v.astype(v.dtype.newbyteorder(">"))
    if v.ndim == 2:
        v = np.asfortranarray(v)
    members[name] = v
path = os.path.join(out, "model_fortran.npz")
np.savez(path, **members)
with zipfile.ZipFile(model) as src, zipfile.ZipFile(path, "a") as dst:
    for info in src.infolist():
        if info.filename.endswith(".json"):
            dst.writestr(info.filename, src.read(info.filename))
print(json.dumps({"out": out, "members": len(members)}))
