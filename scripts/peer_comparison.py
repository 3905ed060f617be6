#!/usr/bin/env python3
"""Peer comparison: bodyfit's NRD against trimesh's nricp_amberg on the same template/scan
pairs from fixtures/scans, both scored with `bodyfit quality` (the paper's measure).

For each scan, two starting meshes are made by `bodyfit register` itself and written as its
initial.ply: the S-SCAPE initialisation (--init sscape) and the rest-posture template
aligned by the landmark similarity (--init static, "plain NRD"). trimesh's nricp_amberg then
deforms the same initial mesh to the same scan points with the same landmarks (default
steps, in metres as its defaults assume; distance threshold 20 mm). Timed: the NRD alone
(bodyfit: its NRD stage from report.json; trimesh: the nricp_amberg call), and bodyfit's
whole registration.

Usage (from the repository root, after `cargo build --release`):
    python3 -m venv target/peerenv
    target/peerenv/bin/pip install trimesh==4.8.3 scipy==1.15.3 numpy==2.2.6
    target/peerenv/bin/python scripts/peer_comparison.py [--scans S01,S02,...] [--out DIR]
"""
import argparse, json, os, subprocess, sys, time
import numpy as np
import trimesh
from trimesh.registration import nricp_amberg

ap = argparse.ArgumentParser()
ap.add_argument("--scans", default="S01,S02,S03,S04,S05")
ap.add_argument("--out", default="target/peer")
ap.add_argument("--bodyfit", default="./target/release/bodyfit")
args = ap.parse_args()


def run(*a):
    r = subprocess.run([args.bodyfit, *a], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"bodyfit {' '.join(a)} failed:\n{r.stderr}")
    return r.stdout


def read_ply(path):
    m = trimesh.load(path, process=False)
    return m


def read_lnd(path):
    out = {}
    inside = False
    for line in open(path):
        if line.startswith("AUX ="):
            inside = True
            continue
        if line.startswith("END ="):
            break
        if inside:
            f = line.split()
            if len(f) >= 8 and f[4] != "-999":
                out[" ".join(f[7:])] = np.array([float(f[4]), float(f[5]), float(f[6])])
    return out


def quality(reg_path, scan_path, qdir):
    run("quality", "--registered", reg_path, "--scan", scan_path, "--out", qdir)
    return json.load(open(os.path.join(qdir, "quality.json")))


model_landmarks = None
rows = []
for name in args.scans.split(","):
    d = f"fixtures/scans/{name}"
    scan_ply = f"{d}/scan.ply"
    scan = read_ply(scan_ply)
    pts = np.asarray(scan.vertices)
    lnd = read_lnd(f"{d}/scan.lnd")
    for init in ["sscape", "static"]:
        o = f"{args.out}/{name}/bodyfit-{init}"
        run("register", "--scan", scan_ply, "--scan-landmarks", f"{d}/scan.lnd", "--init", init,
            "--truth", f"{d}/truth.ply", "--out", o)
        rep = json.load(open(f"{o}/report.json"))
        q = quality(f"{o}/registered.ply", scan_ply, f"{o}/q")
        rows.append(dict(scan=name, init=init, tool="bodyfit", nrd_s=rep["seconds_nrd"],
                         total_s=rep["seconds_total"], q10=q["fraction_below_mm"]["10"],
                         q20=q["fraction_below_mm"]["20"], mean=q["mean_mm"],
                         truth=rep["truth_error"]["mean_mm"]))
        # The same start for trimesh.
        src = read_ply(f"{o}/initial.ply")
        if model_landmarks is None:
            z = np.load("fixtures/models/narrow.npz")
            model_landmarks = dict(zip([str(n) for n in z["landmark_names"]], z["landmark_vertices"].tolist()))
        names = [n for n in lnd if n in model_landmarks]
        src_idx = np.array([model_landmarks[n] for n in names], dtype=np.int64)
        tgt = np.array([lnd[n] for n in names]) / 1000.0
        src_m = trimesh.Trimesh(np.asarray(src.vertices) / 1000.0, np.asarray(src.faces), process=False)
        t0 = time.perf_counter()
        res = nricp_amberg(src_m, pts / 1000.0, source_landmarks=src_idx, target_positions=tgt,
                           distance_threshold=0.02, use_faces=False)
        dt = time.perf_counter() - t0
        t_out = f"{args.out}/{name}/trimesh-{init}"
        os.makedirs(t_out, exist_ok=True)
        trimesh.Trimesh(np.asarray(res) * 1000.0, np.asarray(src.faces), process=False).export(f"{t_out}/registered.ply")
        q = quality(f"{t_out}/registered.ply", scan_ply, f"{t_out}/q")
        truth = np.asarray(read_ply(f"{d}/truth.ply").vertices)
        terr = float(np.linalg.norm(np.asarray(res) * 1000.0 - truth, axis=1).mean())
        rows.append(dict(scan=name, init=init, tool="trimesh nricp_amberg", nrd_s=dt, total_s=None,
                         q10=q["fraction_below_mm"]["10"], q20=q["fraction_below_mm"]["20"],
                         mean=q["mean_mm"], truth=terr))
        print(f"{name} {init}: bodyfit NRD {rows[-2]['nrd_s']:.2f} s q10 {rows[-2]['q10']:.3f} | "
              f"trimesh {dt:.2f} s q10 {rows[-1]['q10']:.3f}", file=sys.stderr)

json.dump(rows, open(f"{args.out}/peer.json", "w"), indent=1)
print("| start | tool | scans | NRD time s (mean) | whole registration s | < 10 mm | < 20 mm | quality mean mm | true corr. error mm |")
print("|---|---|---|---|---|---|---|---|---|")
for init in ["sscape", "static"]:
    for tool in ["bodyfit", "trimesh nricp_amberg"]:
        r = [x for x in rows if x["init"] == init and x["tool"] == tool]
        m = lambda k: sum(x[k] for x in r) / len(r)
        tot = f"{m('total_s'):.2f}" if tool == "bodyfit" else "-"
        label = "S-SCAPE fit" if init == "sscape" else "template, landmark similarity"
        print(f"| {label} | {tool} | {len(r)} | {m('nrd_s'):.2f} | {tot} | {100*m('q10'):.1f}% | {100*m('q20'):.1f}% | {m('mean'):.2f} | {m('truth'):.2f} |")
