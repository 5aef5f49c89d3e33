#!/bin/bash
# Does a window's rate scatter as shot noise (variance ~ Q) in the study's discharges? For
# every committed forced point whose fit converges: `grandis fit --csv` at the study's
# window (0.05 s, 0.1 s skip) gives each window's Q and the fitted Q(M); the windows the
# fit used are sorted by the fitted Q and cut in thirds; the script prints, per point, the
# ratio of the fastest third's mean fitted Q to the slowest third's and the same ratio of
# their mean squared residuals (Q - Q_fit)^2, then the medians. Equal noise in every
# window gives a variance ratio near 1; shot noise gives about the Q ratio. No DEM run;
# about 10 s. From the repository root, after building grandis_cli:
#   bash benchmarks/study/noise_scaling.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH (find_grandis.sh).
set -euo pipefail
source "$(dirname "$0")/find_grandis.sh"
cd "$root"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf "| point | windows fitted | Q ratio (fast/slow third) | residual variance ratio |\n|---|---|---|---|\n"
for j in benchmarks/study/results/points/*.json; do
    id=$(basename "$j" .json)
    grep -q '"Mp_kg": 0,' "$j" && continue
    "$bin" fit --log "benchmarks/study/results/points/$id.csv" --window 0.05 --skip 0.1 --csv "$tmp/q.csv" > /dev/null 2>&1 || continue
    head -1 "$tmp/q.csv" | grep -q Q_fit_kg_per_s || continue  # no converged fit
    awk -F, -v id="$id" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
        $c["fitted_flag"] == 1 { n++; q[n] = $c["Q_fit_kg_per_s"]; r[n] = $c["Q_kg_per_s"] - $c["Q_fit_kg_per_s"] }
        END {
            if (n < 6) exit
            for (i = 1; i <= n; ++i) for (k = i + 1; k <= n; ++k) if (q[k] < q[i]) { t = q[i]; q[i] = q[k]; q[k] = t; t = r[i]; r[i] = r[k]; r[k] = t }
            h = int(n / 3)
            for (i = 1; i <= h; ++i) { qs += q[i] / h; vs += r[i] ^ 2 / h; qf += q[n + 1 - i] / h; vf += r[n + 1 - i] ^ 2 / h }
            printf "| %s | %d | %.2f | %.2f |\n", id, n, qf / qs, vf / vs
        }' "$tmp/q.csv"
done | tee "$tmp/rows"
median() { sort -g | awk '{ v[NR] = $1 } END { print (v[int((NR + 1) / 2)] + v[int(NR / 2) + 1]) / 2 }'; }
printf "\n%d points: median Q ratio %s, median residual variance ratio %s\n" "$(wc -l < "$tmp/rows")" \
    "$(awk -F'|' '{ print $4 }' "$tmp/rows" | median)" "$(awk -F'|' '{ print $5 }' "$tmp/rows" | median)"
