#!/bin/bash
# The effect of the rate window on the study's fitted Q_end, Q_ini and M_decay: every
# committed forced point fitted by `grandis fit` with windows of 0.03, 0.05 (the study's,
# Figs. 2-7) and 0.07 s after the same 0.1 s skip. Writes
# docs/figures/study/window_sensitivity.csv (one row per point and window) and prints a
# summary in Markdown: per point, Q_end at each window, the spread (max/min - 1) and
# whether the 0.03 s and 0.07 s intervals overlap. A fit that resolves no rise has nan in
# its cells and converged_flag 0. No DEM run; about 20 s.
# From the repository root, after building grandis_cli:
#   bash benchmarks/study/window_sensitivity.sh > docs/figures/study/window_sensitivity.md
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH (find_grandis.sh).
set -euo pipefail
source "$(dirname "$0")/find_grandis.sh"
cd "$root"
points=benchmarks/study/results/points
out=docs/figures/study/window_sensitivity.csv
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
echo "id,P_Pa,window_s,Q_ini_kg_per_s,Q_ini_lower_95_kg_per_s,Q_ini_upper_95_kg_per_s,Q_end_kg_per_s,Q_end_lower_95_kg_per_s,Q_end_upper_95_kg_per_s,M_decay_kg,converged_flag" > "$tmp"
for j in "$points"/*.json; do
    id=$(basename "$j" .json)
    for w in 0.03 0.05 0.07; do
        "$bin" fit --log "$points/$id.csv" --window $w --skip 0.1 --json 2>/dev/null |
            python3 -c '
import json, sys
r = json.load(sys.stdin)
point = json.load(open(sys.argv[1]))
P = point["scene"]["P_Pa"]
if P == 0:
    sys.exit(0)  # free discharges have no Q_end
f = r.get("fit", {})
def cells(q):
    x = f.get(q)
    if not x or x.get("value") is None:
        return ["nan", "nan", "nan"]
    return [repr(x["value"]), repr(x["lower_95"]), repr(x["upper_95"])]
md = f.get("M_decay_kg")
ok = all(f.get(q) and f[q].get("value") is not None for q in ("Q_ini_kg_per_s", "Q_end_kg_per_s"))
print(",".join([sys.argv[2], repr(P), sys.argv[3]] + cells("Q_ini_kg_per_s") + cells("Q_end_kg_per_s")
               + [repr(md["value"]) if md and md.get("value") is not None else "nan", "1" if ok else "0"]))' "$j" "$id" "$w" >> "$tmp"
    done
done
mv "$tmp" "$out"
trap - EXIT
python3 - "$out" <<'EOF'
import csv, sys, statistics
rows = list(csv.DictReader(open(sys.argv[1])))
by = {}
for r in rows:
    by.setdefault(r["id"], {})[r["window_s"]] = r
print("Q_end (g/s, 95 %) of each forced point fitted with rate windows of 0.03, 0.05 and 0.07 s")
print("(`bash benchmarks/study/window_sensitivity.sh`; '-': no decay resolved). spread: the largest")
print("over the smallest of the three; overlap: whether the 0.03 s and 0.07 s intervals overlap.\n")
print("| point | P (kPa) | 0.03 s | 0.05 s | 0.07 s | spread | overlap |")
print("|---|---|---|---|---|---|---|")
spreads, apart, fitted = [], [], 0
for pid in sorted(by):
    w = by[pid]
    def q(k):
        r = w.get(k)
        if not r or r["converged_flag"] != "1":
            return None
        return tuple(float(r[c]) * 1e3 for c in ("Q_end_kg_per_s", "Q_end_lower_95_kg_per_s", "Q_end_upper_95_kg_per_s"))
    qs = {k: q(k) for k in ("0.03", "0.05", "0.07")}
    txt = {k: ("%.3g [%.3g, %.3g]" % v if v else "-") for k, v in qs.items()}
    vals = [v[0] for v in qs.values() if v]
    spread = "%.0f %%" % (100 * (max(vals) / min(vals) - 1)) if len(vals) == 3 else "-"
    if len(vals) == 3:
        spreads.append(max(vals) / min(vals) - 1)
        fitted += 1
    a, b = qs["0.03"], qs["0.07"]
    overlap = "-" if not (a and b) else ("yes" if a[1] <= b[2] and b[1] <= a[2] else "no")
    if overlap == "no":
        apart.append(pid)
    P = float(next(iter(w.values()))["P_Pa"]) / 1e3
    print("| %s | %.3g | %s | %s | %s | %s | %s |" % (pid, P, txt["0.03"], txt["0.05"], txt["0.07"], spread, overlap))
if spreads:
    print("\nOver the %d points fitted at all three windows: median spread %.0f %%, largest %.0f %%;" %
          (fitted, 100 * statistics.median(spreads), 100 * max(spreads)))
    print("the 0.03 s and 0.07 s intervals do not overlap for %d: %s." % (len(apart), ", ".join(apart) if apart else "none"))
EOF
