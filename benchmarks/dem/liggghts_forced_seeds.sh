#!/bin/bash
# grandis and LIGGGHTS 3.8 on one forced discharge, three seeds per code
# (docs/reports/dem_liggghts.md, "grandis and LIGGGHTS on a forced discharge, three seeds").
#
#   benchmarks/dem/liggghts_forced_seeds.sh [BUILD_DIR] [DO_D] [RUNS] [RESULTS]
#
# BUILD_DIR (default build/release) holds bin/grandis; DO_D the orifice in grain diameters
# (default 6); RUNS (default /tmp/runs/liggghts_forced_seeds/Do<DO_D>) the runs; RESULTS
# (default benchmarks/dem/results/liggghts_forced_seeds/Do<DO_D>) the compact results: per
# run the fit (fit_<code>_s<seed>.csv, the windowed Q(M) with the fitted curve, and its
# .json; fit_<code>_s<seed>.failed.txt where the log cannot be fitted, e.g. a clog), and
# runs.csv + summary.json (means over the seeds whose fit converged, 95 % Student-t
# intervals, grandis - LIGGGHTS); for DO_D = 6 also the figure
# docs/figures/dem_vs_liggghts_forced_seeds.png.
#
# Per seed: grandis dem --fill lattice (the inserted lattice dropped at once, as the deck),
# then the deck of the same scene and seed (`grandis liggghts`: the same inserted grains)
# with grandis' settling time, piston settling time and discharge duration (+ 0.05 s), run
# serially by Debian's liggghts. Both logs are fitted by `grandis fit` with the same window,
# skip and M_min. Resumable: a run whose wall_s.txt exists is not run again; the fits and
# the summary are always redone (seconds). One core: the runs go one after the other.
set -euo pipefail
BUILD=${1:-build/release}
DO_D=${2:-6}
RUNS=${3:-/tmp/runs/liggghts_forced_seeds/Do$DO_D}
RESULTS=${4:-benchmarks/dem/results/liggghts_forced_seeds/Do$DO_D}
GRANDIS=$BUILD/bin/grandis
SEEDS="1 2 3"
# The scene: 10 mm silo, D_o = 6 d (5 d: LIGGGHTS clogged one seed of three), 3000 glass grains
# of 1 mm (M0 = 3.9 g, a settled column of 3.3 D_s), piston of 0.2402 kg: M_p g / A_s = 30.0 kPa.
# Y = 7e7 Pa, grandis' default dt.
DO=$(echo "$DO_D * 0.001" | bc -l)
GEOMETRY=(--Ds 0.01 --Do "$DO" --d 0.001 --Mp 0.2402)
SCENE=(--grains 3000 "${GEOMETRY[@]}")
SAMPLE=0.001
# The fit: windows of 0.02 s at D_o = 6 d, 0.05 s at 5 d (some 25 windows over the discharge),
# the first 0.05 s of the discharge left out, windows below 0.6 g (15 % of M0: the last
# layers, which the piston crushes) left out.
if [[ $DO_D == 5 ]]; then WINDOW=0.05; else WINDOW=0.02; fi
SKIP=0.05
MMIN=0.0006
mkdir -p "$RUNS" "$RESULTS"
now() { date +%s.%N; }
log() { echo "[$(date -u +%T)] $*" >&2; }

# first time of a phase in series.csv
phase_t() { awk -F, -v p="$2" 'NR>1 && $2==p {print $1; exit}' "$1/series.csv"; }

for s in $SEEDS; do
  g=$RUNS/grandis_s$s
  if [[ ! -f $g/wall_s.txt ]]; then
    log "grandis seed $s"
    rm -rf "$g"; mkdir -p "$g"
    t0=$(now)
    rc=0
    "$GRANDIS" dem "${SCENE[@]}" --seed "$s" --fill lattice --threads 1 --sample-interval $SAMPLE \
      --out "$g" --json > "$g/stdout.json" 2> "$g/stderr.txt" || rc=$?
    # exit 1 with a series: the kernel stopped the run (a contact beyond 0.1 d, the piston
    # crushing the last layers); the log up to there is kept, its reason in outcome.txt
    if [[ $rc -ne 0 && ( $rc -ne 1 || -z $(phase_t "$g" discharging) ) ]]; then
      log "grandis seed $s failed (rc $rc), see $g/stderr.txt"; exit 1
    fi
    if [[ -f $g/summary.json ]]; then
      /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["outcome"])' "$g/summary.json" > "$g/outcome.txt"
    else
      echo "stopped: $(grep -o 'overlaps .*beyond [0-9.]*' "$g/stderr.txt" | tail -1)" > "$g/outcome.txt"
    fi
    echo "$(now) - $t0" | bc -l > "$g/wall_s.txt"
  fi
  t_static=$(phase_t "$g" static)
  t_piston=$(phase_t "$g" piston_settling)
  t_unplug=$(phase_t "$g" discharging)
  t_last=$(tail -1 "$g/series.csv" | cut -d, -f1)
  settle=$t_static
  piston_settle=$(echo "$t_unplug - $t_piston" | bc -l)
  discharge=$(echo "$t_last - $t_unplug + 0.05" | bc -l)
  # a grandis run that clogged gives no duration for the LIGGGHTS run of its lattice (which
  # may flow): the longest of the other grandis runs that did not clog, else 2 s
  if grep -q '^clogged' "$g/outcome.txt"; then
    discharge=2
    longest=0
    for o in "$RUNS"/grandis_s*; do
      [[ -f $o/outcome.txt && -f $o/series.csv ]] && ! grep -q '^clogged' "$o/outcome.txt" || continue
      d=$(echo "$(tail -1 "$o/series.csv" | cut -d, -f1) - $(phase_t "$o" discharging) + 0.05" | bc -l)
      longest=$(echo "if ($d > $longest) $d else $longest" | bc -l)
    done
    if [[ $(echo "$longest > 0" | bc -l) == 1 ]]; then discharge=$longest; fi
  fi
  l=$RUNS/liggghts_s$s
  if [[ ! -f $l/wall_s.txt ]]; then
    log "LIGGGHTS seed $s (settle $settle s, piston settle $piston_settle s, discharge $discharge s)"
    rm -rf "$l"
    "$GRANDIS" liggghts "${SCENE[@]}" --seed "$s" --sample-interval $SAMPLE --settle-time "$settle" \
      --piston-settle-time "$piston_settle" --t-max "$discharge" --out "$l" > "$l.deck.txt"
    mv "$l.deck.txt" "$l/deck.txt"
    t0=$(now)
    (cd "$l" && liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1) || { log "LIGGGHTS seed $s failed, see $l/stdout.txt"; exit 1; }
    echo "$(now) - $t0" | bc -l > "$l/wall_s.txt"
  fi
  for code in grandis liggghts; do
    dir=$RUNS/${code}_s$s
    fit=$RESULTS/fit_${code}_s$s
    rm -f "$fit.csv" "$fit.csv.json" "$fit.failed.txt"
    # the scene flags: for the theory columns (the fit of the log does not use them)
    "$GRANDIS" fit --log "$dir" "${GEOMETRY[@]}" --window $WINDOW --skip $SKIP --M-min $MMIN \
      --csv "$fit.csv" > /dev/null 2> "$fit.err" || { mv "$fit.err" "$fit.failed.txt"; log "no fit of ${code} seed $s: $(cat "$fit.failed.txt")"; }
    rm -f "$fit.err"
  done
done

/usr/bin/python3 - "$RUNS" "$RESULTS" "$SEEDS" "$MMIN" "$WINDOW" "$SKIP" "$DO" <<'EOF'
import csv, json, math, os, sys
runs, results, seeds = sys.argv[1], sys.argv[2], sys.argv[3].split()
m_min, window, skip, orifice = map(float, sys.argv[4:8])
# two-sided 95 % Student-t quantiles t_{0.975, nu} (nu = 1..30; beyond, 1.96 + 2.4/nu)
T975 = [12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157, 2.228139,
        2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922, 2.093024, 2.085963,
        2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272]
try:
    from scipy.stats import t as student_t  # exact for a fractional (Welch) nu
except ImportError:
    student_t = None
def t975(nu):  # without scipy: linear in 1/nu between the integers (0.3 % high at nu = 3.3, 18 % at 1.5)
    if student_t is not None: return float(student_t.ppf(0.975, nu))
    if nu >= 30: return 1.959964 + 2.4 / nu
    lo = max(1, int(math.floor(nu)))
    if nu == lo: return T975[lo - 1]
    f = (1 / lo - 1 / nu) / (1 / lo - 1 / (lo + 1))
    return (1 - f) * T975[lo - 1] + f * T975[lo]

def discharge_rows(code, s):
    """(t after unplugging, M in the silo) of a run's discharge."""
    d = os.path.join(runs, f"{code}_s{s}")
    out = []
    if code == "grandis":
        with open(os.path.join(d, "series.csv")) as f:
            for r in csv.DictReader(f):
                if r["phase"] == "discharging": out.append((float(r["t_s"]), float(r["M_kg"])))
    else:
        with open(os.path.join(d, "out_discharge.txt")) as f:
            for line in f:
                c = line.split()
                if len(c) >= 4: out.append((float(c[0]), float(c[3])))
    t0 = out[0][0]
    return [(t - t0, m) for t, m in out]

QTY = ["Q_ini_kg_per_s", "Q_end_kg_per_s", "M_decay_kg"]
rows = []
for code in ["grandis", "liggghts"]:
    for s in seeds:
        name = os.path.join(results, f"fit_{code}_s{s}.csv.json")
        fit = json.load(open(name)) if os.path.exists(name) else {"fit": {"outcome": "no_fit"}, "windows": 0}
        d = os.path.join(runs, f"{code}_s{s}")
        series = discharge_rows(code, s)
        # discharge time: from unplugging until the mass in the silo first falls below M_min
        t_dis = next((t for t, m in series if m < m_min), float("nan"))
        row = {"code": code, "seed_index": int(s), "outcome": fit["fit"]["outcome"],
               "M0_kg": series[0][1], "discharged_kg": series[0][1] - series[-1][1], "windows_count": fit["windows"],
               "discharge_time_to_M_min_s": t_dis,
               "wall_s": float(open(os.path.join(d, "wall_s.txt")).read())}
        for q in QTY:
            p = fit["fit"].get(q)
            row[q] = p["value"] if p else float("nan")
            row[q.replace("_kg", "_lower95_kg")] = p["lower_95"] if p else float("nan")
            row[q.replace("_kg", "_upper95_kg")] = p["upper_95"] if p else float("nan")
        if code == "grandis":
            row["run_end"] = open(os.path.join(d, "outcome.txt")).read().strip().replace(",", ";")  # one CSV cell
        else:
            # a flow that stops: no grain out in the last half of the fixed discharge time
            stopped = all(m == series[-1][1] for t, m in series if t >= series[-1][0] / 2)
            row["run_end"] = (f"clogged after {row['discharged_kg']:.3g} kg" if stopped
                              else f"fixed discharge time {series[-1][0]:.4g} s")
        rows.append(row)

keys = list(rows[0].keys())
with open(os.path.join(results, "runs.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=keys); w.writeheader(); w.writerows(rows)

def stats(vals):
    vals = [v for v in vals if not math.isnan(v)]  # the runs whose fit converged
    n = len(vals)
    if n < 2: return None
    m = sum(vals) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (n - 1))
    se = sd / math.sqrt(n)
    return {"mean": m, "sd": sd, "standard_error": se, "half_width_95": t975(n - 1) * se, "n": n}

summary = {"scene": {"Ds_m": 0.01, "Do_m": orifice, "d_m": 0.001, "grains": 3000, "Mp_kg": 0.2402,
                     "pressure_Pa": 0.2402 * 9.81 / (math.pi * 0.005 ** 2), "Y_Pa": 7e7,
                     "rho_kg_per_m3": 2500, "fill": "lattice", "seeds": [int(s) for s in seeds]},
           "fit": {"window_s": window, "skip_s": skip, "M_min_kg": m_min},
           "interval": "95 % Student-t from the seed scatter of the runs whose fit converged; "
                       "difference: Welch (unpaired) and paired by seed",
           "runs": [{k: r[k] for k in ("code", "seed_index", "outcome", "run_end")} for r in rows],
           "quantities": {}}
for q in QTY + ["discharge_time_to_M_min_s", "wall_s"]:
    per = {c: [r[q] for r in rows if r["code"] == c] for c in ["grandis", "liggghts"]}
    sg, sl = stats(per["grandis"]), stats(per["liggghts"])
    if sg is None or sl is None:
        summary["quantities"][q] = {"grandis": sg, "liggghts": sl, "difference": None}
        continue
    diff = sg["mean"] - sl["mean"]
    se = math.hypot(sg["standard_error"], sl["standard_error"])
    nu = se ** 4 / (sg["standard_error"] ** 4 / (sg["n"] - 1) + sl["standard_error"] ** 4 / (sl["n"] - 1))
    paired = stats([a - b for a, b in zip(per["grandis"], per["liggghts"])]) or {"half_width_95": float("nan")}
    summary["quantities"][q] = {
        "grandis": sg, "liggghts": sl,
        "difference": {"value": diff, "relative_to_liggghts": diff / sl["mean"],
                       "welch_df": nu, "welch_half_width_95": t975(nu) * se,
                       "paired_half_width_95": paired["half_width_95"],
                       "within_welch_95": abs(diff) <= t975(nu) * se,
                       "within_sum_of_half_widths": abs(diff) <= sg["half_width_95"] + sl["half_width_95"]}}
with open(os.path.join(results, "summary.json"), "w") as f:
    json.dump(summary, f, indent=1); f.write("\n")
for r in rows:
    print(f"{r['code']:9s} seed {r['seed_index']}: fit {r['outcome']}, {r['run_end']}, wall {r['wall_s']:.0f} s")
for q, v in summary["quantities"].items():
    g, l, d = v["grandis"], v["liggghts"], v["difference"]
    if d is None:
        print(f"{q:28s} fewer than 2 converged fits in one code"); continue
    print(f"{q:28s} grandis {g['mean']:.5g} +- {g['half_width_95']:.3g}   LIGGGHTS {l['mean']:.5g} +- {l['half_width_95']:.3g}"
          f"   diff {d['value']:+.4g} ({100*d['relative_to_liggghts']:+.1f} %) +- {d['welch_half_width_95']:.3g} (Welch), "
          f"+- {d['paired_half_width_95']:.3g} (paired)")
EOF
if [[ $DO_D == 6 ]]; then
  gnuplot -e "res='$RESULTS'; Do_d=$DO_D; window=$WINDOW" benchmarks/dem/liggghts_forced_seeds.gp
fi
