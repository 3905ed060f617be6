#!/usr/bin/env bash
# The paper's registration findings on fixtures/scans (16 generated scans with truth):
#   1. S-SCAPE initialisation + NRD beats plain NRD (static template) in the 10-20 mm range;
#   2. relaxed weights (b, g *= 0.25 per pass) beat constant weights (CW).
# Usage: bash scripts/registration_experiment.sh [OUT_DIR]   (about 2 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/registration_experiment}
rm -rf "$out"   # a fresh run (register-batch would otherwise resume)
cargo build --release --locked -q
for v in "sscape relax" "static relax" "sscape constant" "static constant"; do
  set -- $v
  ./target/release/bodyfit register-batch fixtures/scans/manifest.txt \
    --template fixtures/models/narrow.npz --init "$1" --schedule "$2" \
    --out "$out/$1-$2" > /dev/null 2>&1 || echo "note: some items of $1-$2 failed"
done
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
rows = []
print("| variant | scans | <5 mm | <10 mm | <15 mm | <20 mm | 10-20 mm band | quality mean mm | true corr. error mm | over the surface mm | s/scan |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
res = {}
for v in ["sscape-relax", "static-relax", "sscape-constant", "static-constant"]:
    d = os.path.join(out, v)
    reps = []
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name, "report.json")
        if os.path.isfile(p):
            reps.append(json.load(open(p)))
    n = len(reps)
    m = lambda f: sum(f(r) for r in reps) / max(n, 1)
    fb = lambda t: m(lambda r: r["quality"]["fraction_below_mm"][t])
    c = [m(lambda r, t=t: r["quality"]["curve"][t]) for t in range(51)]
    band = sum(c[10:21]) / 11
    res[v] = dict(b10=fb("10"), b20=fb("20"), band=band, truth=m(lambda r: r["truth_error"]["mean_mm"]), reps=reps)
    surface = m(lambda r: r.get("truth_error_surface_mm") or float("nan"))
    print(f"| {v} | {n} | {100*fb('5'):.1f}% | {100*fb('10'):.1f}% | {100*fb('15'):.1f}% | {100*fb('20'):.1f}% | {100*band:.1f}% | {m(lambda r: r['quality']['mean_mm']):.2f} | {res[v]['truth']:.2f} | {surface:.2f} | {m(lambda r: r['seconds_total']):.2f} |")
# Where the default (sscape-relax) is weak: the quality measure and the true error by region.
reps = res["sscape-relax"]["reps"]
if reps and reps[0]["quality"].get("regions"):
    print("\n| sscape-relax, region | vertices | < 10 mm | quality mean mm | true corr. error mm |")
    print("|---|---|---|---|---|")
    for k, q in enumerate(reps[0]["quality"]["regions"]):
        n = len(reps)
        f = lambda key: sum(r["quality"]["regions"][k][key] for r in reps) / n
        t = sum(r["truth_error_regions"][k]["mean_mm"] for r in reps if r.get("truth_error_regions")) / n
        print(f"| {q['region']} | {q['vertices']} | {100*f('below_10_mm'):.1f}% | {f('mean_mm'):.2f} | {t:.2f} |")
a, b = res["sscape-relax"], res["static-relax"]
print(f"\nFinding 1 (S-SCAPE + NRD beats plain NRD in 10-20 mm): {'reproduced' if a['band'] > b['band'] else 'not reproduced'} "
      f"(mean curve over 10-20 mm {100*a['band']:.1f}% vs {100*b['band']:.1f}%; true correspondence error {a['truth']:.2f} vs {b['truth']:.2f} mm)")
c = res["sscape-constant"]
print(f"Finding 2 (relaxed beats constant weights): {'reproduced' if a['band'] > c['band'] else 'not reproduced'} "
      f"(10-20 mm band {100*a['band']:.1f}% vs {100*c['band']:.1f}%; true correspondence error {a['truth']:.2f} vs {c['truth']:.2f} mm)")
PY
