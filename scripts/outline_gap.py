#!/usr/bin/env python3
"""Where the trunk's true outline lies beyond the last pixel the sensor read, and where the
fit's lies (pixels, along the image row, outwards), on `bodyfit validate` subjects.

    python3 scripts/outline_gap.py target/validate [--model fixtures/models/broad.npz]

For every image row between the bust points and the trochanters of each frame: the true
posed body's and the fit's trunk sections through that row's plane of rays (their
triangles cut by it; arms, legs, head, hands and feet left out by the model's regions and
dominant skinning joints), each section's leftmost and rightmost point, and the outermost
person pixel of the frame's mask within 6 px inside the true one. Printed by sensor and by
what the pixel beyond it holds (no reading, or a background reading); rows where an arm's
pixels lie beside the trunk's are left out (docs/true-body.md, "The outline's 0.8 pixel").
Needs numpy and Pillow (target/pyenv has both once scripts/test.sh has run).
"""
import argparse
import json
import pathlib

import numpy as np
from PIL import Image


def read_ply_vertices(path):
    """The vertex positions (N x 3, mm) of a binary little-endian PLY written by bodyfit."""
    with open(path, "rb") as f:
        props, n, element = [], 0, None
        while True:
            line = f.readline().decode().strip()
            if line.startswith("element vertex"):
                n, element = int(line.split()[2]), "vertex"
            elif line.startswith("element"):
                element = "other"
            elif line.startswith("property float") and element == "vertex":
                props.append(line.split()[2])
            elif line == "end_header":
                break
        v = np.frombuffer(f.read(n * 4 * len(props)), dtype="<f4").reshape(n, len(props))
    return v[:, :3].astype(float)


def section_u(pos, faces, k, v):
    """The image columns where the triangles `faces` of the mesh `pos` (camera frame, mm)
    cross the plane of the rays through row `v`."""
    fx, fy, cx, cy = k
    s = pos[:, 1] * fy - (v - cy) * pos[:, 2]
    sf = s[faces]
    us = []
    for a, b in [(0, 1), (1, 2), (2, 0)]:
        m = sf[:, a] * sf[:, b] < 0
        t = sf[m, a] / (sf[m, a] - sf[m, b])
        x = pos[faces[m, a]] + (pos[faces[m, b]] - pos[faces[m, a]]) * t[:, None]
        us.append(fx * x[:, 0] / x[:, 2] + cx)
    return np.concatenate(us)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="bodyfit validate --out directories")
    ap.add_argument("--model", default="fixtures/models/broad.npz")
    args = ap.parse_args()
    z = np.load(args.model)
    dom = z["skin_joints"][np.arange(len(z["skin_joints"])), z["skin_weights"].argmax(1)]
    names = [str(n) for n in z["joint_names"]]
    limb = np.array([any(w in names[j] for w in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle")) for j in dom])
    trunk = (z["regions"] == 0) & ~limb
    faces = z["faces"][trunk[z["faces"]].all(1)]
    lm = {str(n): int(i) for n, i in zip(z["landmark_names"], z["landmark_vertices"])}
    bust = [lm["Rt. Thelion/Bustpoint"], lm["Lt. Thelion/Bustpoint"]]
    troch = [lm["Rt. Trochanterion"], lm["Lt. Trochanterion"]]
    rows = {}
    for root in args.dirs:
        for sub in sorted(pathlib.Path(root).glob("V*")):
            subject = json.loads((sub / "data" / "subject.json").read_text())
            sensor = subject["sensor"]["profile"]["version"]
            intr = json.loads((sub / "data" / "intrinsics.json").read_text())["intrinsic_matrix"]
            k = (intr[0], intr[4], intr[6], intr[7])
            for frame in ["front", "back"]:
                mask = np.array(Image.open(sub / "data" / f"{frame}_mask.png")) > 0
                depth = np.array(Image.open(sub / "data" / f"{frame}.png"))
                truth = read_ply_vertices(sub / "data" / f"truth_{frame}.ply")
                fit = read_ply_vertices(sub / "fit" / f"fit_{frame}.ply")
                vrow = lambda p: (k[1] * p[:, 1] / p[:, 2] + k[3]).mean()
                for v in range(int(vrow(truth[bust])), int(vrow(truth[troch]))):
                    ut, uf = section_u(truth, faces, k, v), section_u(fit, faces, k, v)
                    if len(ut) < 4 or len(uf) < 4:
                        continue
                    for side, edge, fedge in [(-1, ut.min(), uf.min()), (1, ut.max(), uf.max())]:
                        u0 = int(round(edge))
                        cand = [u for u in range(u0 - 6, u0 + 4) if 0 <= u < mask.shape[1] and mask[v, u]]
                        if not cand:
                            continue
                        up = min(cand) if side < 0 else max(cand)
                        beyond = up + side
                        if not 0 <= beyond < mask.shape[1] or mask[v, beyond]:
                            continue
                        what = "no reading" if depth[v, beyond] == 0 else "background"
                        rows.setdefault((sensor, what), []).append(((edge - up) * side, (fedge - up) * side))
    print("sensor  pixel beyond   rows  true outline px  fit outline px  (beyond the last person pixel's centre)")
    for (sensor, what), r in sorted(rows.items()):
        a = np.array(r)
        print(f"{sensor:7s} {what:12s} {len(a):6d} {a[:, 0].mean():15.2f} {a[:, 1].mean():15.2f}")


if __name__ == "__main__":
    main()
