#!/usr/bin/env python3
"""Write fixtures/ansur/ansur2.csv.gz: the ANSUR II columns bodyfit uses, from the public release.

Usage: python3 scripts/ansur_fixture.py DIR_WITH_THE_TWO_CSVS [OUT]
  DIR holds "ANSUR II MALE Public.csv" and "ANSUR II FEMALE Public.csv" (the US Army's public
  release, Latin-1); OUT defaults to fixtures/ansur/ansur2.csv.gz.
The output is byte-for-byte deterministic (gzip without a time stamp or a file name).
"""
import csv
import gzip
import io
import os
import sys

# Kept as in the release (mm, integers), except: sex (male/female), age (years), mass_kg
# (the release's weightkg is in 0.1 kg).
COLUMNS = [
    "stature", "chestcircumference", "chestbreadth", "chestdepth", "chestheight",
    "waistcircumference", "waistbreadth", "waistdepth", "waistheightomphalion",
    "buttockcircumference", "buttockdepth", "buttockheight", "hipbreadth",
    "thighcircumference", "lowerthighcircumference", "calfcircumference",
    "neckcircumference", "neckcircumferencebase", "shouldercircumference",
    "biacromialbreadth", "bideltoidbreadth", "crotchheight", "acromialheight",
    "cervicaleheight", "suprasternaleheight", "tenthribheight", "iliocristaleheight",
    "trochanterionheight", "kneeheightmidpatella", "lateralmalleolusheight",
    "acromionradialelength", "radialestylionlength",
]


def main():
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else "fixtures/ansur/ansur2.csv.gz"
    text = io.StringIO()
    w = csv.writer(text, lineterminator="\n")
    w.writerow(["subjectid", "sex", "age", "mass_kg"] + COLUMNS)
    for sex, name in [("male", "ANSUR II MALE Public.csv"), ("female", "ANSUR II FEMALE Public.csv")]:
        with open(os.path.join(src, name), encoding="latin-1", newline="") as f:
            for row in csv.DictReader(f):
                # The male file names its id column "subjectid", the female "SubjectId".
                sid = row.get("subjectid") or row.get("SubjectId")
                mass = int(row["weightkg"]) / 10
                w.writerow([sid, sex, row["Age"], f"{mass:.1f}"] + [row[c] for c in COLUMNS])
    data = text.getvalue().encode("ascii")
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0, compresslevel=9) as g:
        g.write(data)
    with open(out, "wb") as f:
        f.write(buf.getvalue())
    people = data.count(b"\n") - 1
    print(f"wrote {out}: {people} people, {len(buf.getvalue())} bytes")


if __name__ == "__main__":
    main()
