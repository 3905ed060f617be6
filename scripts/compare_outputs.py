#!/usr/bin/env python3
"""Compare two output snapshots of scripts/outputs_snapshot.sh: every file byte for byte,
except JSON (compared as values, with timing fields and the snapshot's own path ignored),
.npz models (member by member, the path ignored), and the stdout/stderr of each command
(times in seconds masked; progress lines, which finish in any order, sorted)."""
import io, json, os, re, sys, zipfile

TIMING = re.compile(r"(time|seconds|elapsed|_s$|_ms_wall|wall)", re.I)
SECS = re.compile(r"\d+(\.\d+)? ?(s|ms)\b")
PROGRESS = re.compile(r"^\[\d+/\d+\] ")
# Seconds columns of the tables commands print (the last column of the demo's and the
# batch's rows, the register summary's stage times).
TIME_COLUMN = re.compile(r"(\s)\d+\.\d+$")


def text_lines(data, root):
    lines = []
    for l in data.decode().splitlines():
        l = SECS.sub("T", l).replace(root, "@")
        l = PROGRESS.sub("[k/n] ", l)
        l = re.sub(r"\(align [^)]*\)", "(stage times)", l)
        lines.append(TIME_COLUMN.sub(r"\1T", l))
    progress = sorted(l for l in lines if l.startswith("[k/n] "))
    return [l for l in lines if not l.startswith("[k/n] ")] + progress


def npz_equal(da, db, a, b):
    za, zb = zipfile.ZipFile(io.BytesIO(da)), zipfile.ZipFile(io.BytesIO(db))
    if za.namelist() != zb.namelist():
        return False
    return all(
        za.read(n).replace(a.encode(), b"@") == zb.read(n).replace(b.encode(), b"@")
        for n in za.namelist()
    )


def strip(v, old, new):
    if isinstance(v, dict):
        return {k: strip(x, old, new) for k, x in v.items() if not TIMING.search(k)}
    if isinstance(v, list):
        return [strip(x, old, new) for x in v]
    if isinstance(v, str):
        return v.replace(new, old)
    return v


ADDED = True


def keys(v, prefix=""):
    out = set()
    if isinstance(v, dict):
        for k, x in v.items():
            out.add(prefix + k)
            out |= keys(x, prefix + k + ".")
    elif isinstance(v, list):
        for x in v:
            out |= keys(x, prefix)
    return out


def main(a, b):
    bad = 0
    files = set()
    for root, _, fs in os.walk(a):
        for f in fs:
            files.add(os.path.relpath(os.path.join(root, f), a))
    for root, _, fs in os.walk(b):
        for f in fs:
            files.add(os.path.relpath(os.path.join(root, f), b))
    for rel in sorted(files):
        pa, pb = os.path.join(a, rel), os.path.join(b, rel)
        if not (os.path.exists(pa) and os.path.exists(pb)):
            print(f"only in one: {rel}")
            bad += 1
            continue
        da, db = open(pa, "rb").read(), open(pb, "rb").read()
        if da == db:
            continue
        if rel.endswith(".json") or da.lstrip().startswith(b"{"):
            try:
                ja = strip(json.loads(da), os.path.abspath(a), os.path.abspath(b))
                jb = strip(json.loads(db), os.path.abspath(a), os.path.abspath(b))
                jb = strip(jb, a, b)
                if ja == jb:
                    continue
                if ADDED and isinstance(ja, dict):
                    print(f"  {rel}: keys only in the second: {sorted(keys(jb) - keys(ja))}")
            except ValueError:
                pass
        if rel.endswith(".npz") and npz_equal(da, db, os.path.abspath(a), os.path.abspath(b)):
            continue
        if rel.endswith((".stdout", ".stderr", ".txt", ".md")):
            if text_lines(da, a) == text_lines(db, b):
                continue
        print(f"differs: {rel}")
        bad += 1
    print(f"{len(files)} files, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
