"""Time bodyfit.reconstruct (Python, numpy frames) against `bodyfit reconstruct` (the CLI,
PNG files) on a fixture, alternating runs; prints the medians. The CLI's time is the whole
process (start, model, reading, segmenting, fitting, writing the outputs); the Python
time is one call with the frames already in memory, model loaded inside the call.

Usage: target/pyenv/bin/python scripts/python_overhead.py [RUNS] [SUBJECT]
"""
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image

import bodyfit

root = pathlib.Path(__file__).resolve().parents[1]
runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
d = root / "fixtures" / "kinect" / (sys.argv[2] if len(sys.argv) > 2 else "F1")
front, back = (np.array(Image.open(d / f"{s}.png")) for s in ("front", "back"))
m = json.loads((d / "intrinsics.json").read_text())["intrinsic_matrix"]
K = np.array(m).reshape(3, 3).T
cli_s, py_s = [], []
with tempfile.TemporaryDirectory() as tmp:
    for i in range(runs):
        t = time.perf_counter()
        subprocess.run([str(root / "target/release/bodyfit"), "reconstruct", "--front", str(d / "front.png"),
                        "--back", str(d / "back.png"), "--out", f"{tmp}/o{i}"], check=True, capture_output=True)
        cli_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        bodyfit.reconstruct(front, back, K)
        py_s.append(time.perf_counter() - t)
c, p = statistics.median(cli_s), statistics.median(py_s)
print(f"{d.name}: CLI {c:.3f} s, Python {p:.3f} s (median of {runs}); Python / CLI = {p / c:.3f}")
