#!/bin/bash
# The paper's silo in the DEM (benchmarks/study/paper_silo.study; docs/validation.md, "The
# paper's silo"): each finished point of benchmarks/study/paper_silo/points fitted by the
# paper's exponential Q(M) with `grandis fit` (windows of 0.05 s, at least 12, after a 0.1 s start-up: the
# study's report settings), next to the theory for the same scene, and drawn by
# paper_silo.gp. No DEM run. From the repository root, after building:
#   bash docs/figures/paper_silo/make.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH.
set -euo pipefail
source "$(dirname "$0")/../../../benchmarks/study/find_grandis.sh"
cd "$root"
out=docs/figures/paper_silo
for csv in benchmarks/study/paper_silo/points/*.csv; do
    [[ -e $csv ]] || { echo "make.sh: no finished point in benchmarks/study/paper_silo/points" >&2; exit 2; }
    id=$(basename "$csv" .csv)
    "$bin" fit --log "$csv" --summary "${csv%.csv}.json" --window 0.05 --skip 0.1 --min-windows 12 --csv "$out/$id.fit.csv" > "$out/$id.fit.txt"
done
# Q_free, once the free discharge exists: the study's convention (grandis report: the mean of
# the windows with M >= 0.25 M0, Student t), and Q_end / Q_free; the report's own files are
# not kept.
report=""
if [[ -e benchmarks/study/paper_silo/points/p30_Mp0_s1.json ]]; then
    report=$(mktemp -d)
    trap 'rm -rf "$report"' EXIT
    "$bin" report --study benchmarks/study/paper_silo --reference p30 --out "$report" > /dev/null
fi
# The fits and the theory's rates as gnuplot variables (g/s, g), for paper_silo.gp.
python3 - "$out" "$report" <<'PY'
import csv, json, os, sys
out, report = sys.argv[1], sys.argv[2]
lines = []
if report:
    r = json.load(open(os.path.join(report, "fits.json")))["Q_free_kg_per_s"]
    lines += [f"Q_free = {1000 * r['value']!r}", f"Q_free_lo = {1000 * r['lower_95']!r}", f"Q_free_hi = {1000 * r['upper_95']!r}"]
    rows = {row["id"]: row for row in csv.DictReader(open(os.path.join(report, "points.csv")))}
    ratio = rows.get("p30_Mp6.12466_s1", {}).get("Q_end_over_Q_free")
    lines.append(f"forced_Q_end_over_Q_free = {ratio if ratio is not None else 'NaN'}")
    json.dump({"Q_free_kg_per_s": r, "Q_end_over_Q_free": float(ratio) if ratio is not None else None,
               "convention": "grandis report --reference p30: the mean of the windows with M >= 0.25 M0, Student t 95 %"},
              open(os.path.join(out, "p30_Q_free.json"), "w"), indent=1)
else:
    lines += ["Q_free = NaN", "Q_free_lo = NaN", "Q_free_hi = NaN", "forced_Q_end_over_Q_free = NaN"]
# chi of Eq. (eq:scaling) fitted on the whole study (grandis report of benchmarks/study/results)
chi = json.load(open("docs/figures/study/fits.json"))["fig7_scaling"]["all"]["chi"]
lines += [f"study_chi = {chi['value']!r}", f"study_chi_lo = {chi['lower_95']!r}", f"study_chi_hi = {chi['upper_95']!r}"]
for name, key in (("forced", "p30_Mp6.12466_s1"), ("free", "p30_Mp0_s1")):
    path = os.path.join(out, key + ".fit.csv.json")
    if not os.path.exists(path):
        lines.append(f"have_{name} = 0")
        continue
    r = json.load(open(path))
    f, t = r["fit"], r["theory"]
    lines.append(f"have_{name} = 1")
    def val(q, k="value"):
        return repr(1000 * f[q][k]) if q in f and f[q] and f[q].get(k) is not None else "NaN"  # gnuplot's NaN
    for q, v in (("Q_ini", "Q_ini_kg_per_s"), ("Q_end", "Q_end_kg_per_s"), ("M_decay", "M_decay_kg")):
        lines += [f"{name}_{q} = {val(v)}", f"{name}_{q}_lo = {val(v, 'lower_95')}", f"{name}_{q}_hi = {val(v, 'upper_95')}"]
    lines += [f"{name}_theory_Q_end = {1000 * t['Q_end_kg_per_s']}", f"{name}_theory_Q_ini = {1000 * t['Q_ini_kg_per_s']}",
              f"{name}_empirical_Q_end = {1000 * t['Q_end_empirical_kg_per_s']}", f"{name}_beverloo = {1000 * t['Q_beverloo_kg_per_s']}"]
open(os.path.join(out, "fits.gp"), "w").write("# written by make.sh from the .fit.csv.json files (g/s, g)\n" + "\n".join(lines) + "\n")
PY
cd "$out" && gnuplot paper_silo.gp
