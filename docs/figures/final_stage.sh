#!/bin/sh
# Regenerates docs/figures/final_stage_points.csv, final_stage.csv, final_stage.md and
# final_stage.png: the final-stage variants of the balance against the DEM study's points.
# From the repository root, after building grandis_cli and final_stage_dem:
#   sh docs/figures/final_stage.sh            (POINTS=dir overrides benchmarks/study/results/points;
#                                              HELD_OUT=dir, benchmarks/study/paper_silo/points: points
#                                              predicted with the study's constants, not fitted:
#                                              final_stage_held_out*.csv and a table in final_stage.md)
# Each point: `grandis fit --log ID.csv --window 0.05 --min-windows 12 --skip 0.1 --json` (the
# windows of grandis report: 0.05 s, shorter where fewer than 12 fit) gives Q_end and Q_ini
# with their 95 % intervals (the exponential fit of Fig. 2); the DEM's own power terms give
# over the rows with M < 0.2 M0 (the final stage) the shares of the piston's power
# sum W_out / sum W_p, sum W_d / sum W_p, sum dE_el/dt / sum W_p and sum dK/dt / sum W_p, and
# the mean base and side-wall pressures; sum W_out and sum Q_smooth^3 there and over
# 0.5 M0 <= M < 0.9 M0 (the start), for the outflow's kinetic coefficient. A share with no
# piston power (a free discharge), of a power not tallied (energy_balance=off: nan in the
# point's CSV) and a mean over no rows (no final stage) are null.
set -e
points=${POINTS:-benchmarks/study/results/points}
held=${HELD_OUT:-benchmarks/study/paper_silo/points}
bin=build/release/bin
fig=docs/figures
# points_table DIR FILE: the table of the points in DIR (their JSON and CSV), as above.
points_table() {
dir=$1
out=$2
echo "id,Ds_m,Do_m,d_m,rho_kg_per_m3,packing_fraction_relative,Mp_kg,g_m_per_s2,M0_kg,Q_end_kg_per_s,Q_end_lower_95_kg_per_s,Q_end_upper_95_kg_per_s,Q_ini_kg_per_s,Q_ini_lower_95_kg_per_s,Q_ini_upper_95_kg_per_s,W_out_over_W_p_end,W_d_over_W_p_end,dEel_dt_over_W_p_end,dK_dt_over_W_p_end,base_pressure_end_Pa,wall_pressure_end_Pa,W_out_end_J,Q3_end_kg3_per_s3,W_out_start_J,Q3_start_kg3_per_s3,P_Pa" > "$out"
for j in "$dir"/*.json; do
    id=$(basename "$j" .json)
    [ -f "$dir/$id.csv" ] || continue
    shares=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
                   { m[NR] = $col["M_kg"]; wo[NR] = $col["W_out_W"]; wp[NR] = $col["W_p_W"]; wd[NR] = $col["W_d_W"]
                     el[NR] = $col["dE_el_dt_W"]; k[NR] = $col["dK_dt_W"]
                     pb[NR] = $col["base_pressure_Pa"]; pw[NR] = $col["wall_pressure_mean_Pa"]; q[NR] = $col["Q_smooth_kg_per_s"]; if ($col["M_kg"] > m0) m0 = $col["M_kg"] }
                   function cell(f, a, b,    s) { if (b == 0) return "null"; s = sprintf(f, a / b); return s ~ /nan|inf/ ? "null" : s }
                   function share(a, b) { return cell("%.4g", a, b) }
                   function mean(a, c) { return cell("%.6g", a, c) }
                   END { for (r in m) if (m[r] < 0.2 * m0) { so += wo[r]; sp += wp[r]; sd += wd[r]; se += el[r]; sk += k[r]; b += pb[r]; w += pw[r]; ++n; q3 += q[r]^3 }
                         for (r in m) if (m[r] >= 0.5 * m0 && m[r] < 0.9 * m0 && q[r] > 0) { so0 += wo[r]; q30 += q[r]^3 }
                         printf "%s,%s,%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g", share(so, sp), share(sd, sp), share(se, sp), share(sk, sp), mean(b, n), mean(w, n), so, q3, so0, q30 }' "$dir/$id.csv")
    "$bin/grandis" fit --log "$dir/$id.csv" --window 0.05 --min-windows 12 --skip 0.1 --json |
        python3 -c '
import json, sys
r = json.load(sys.stdin)
point = json.load(open(sys.argv[1]))
f = r["fit"]
def v(x, k):
    return "null" if x is None or x.get(k) is None else repr(x[k])
cells = [sys.argv[2]] + [repr(r[k]) for k in ("Ds", "Do", "d", "rho", "packing_fraction", "Mp", "g", "M0")]
cells += [v(f.get(q), k) for q in ("Q_end_kg_per_s", "Q_ini_kg_per_s") for k in ("value", "lower_95", "upper_95")]
print(",".join(cells + [sys.argv[3], repr(point["scene"]["P_Pa"])]))' "$j" "$id" "$shares" >> "$out"
done
}
points_table "$points" $fig/final_stage_points.csv
# The paper's silo (or HELD_OUT=dir): predicted with the constants of the study, not fitted.
if ls "$held"/*.json > /dev/null 2>&1; then
    points_table "$held" $fig/final_stage_held_out_points.csv
    "$bin/final_stage_dem" $fig/final_stage_points.csv $fig $fig/final_stage_held_out_points.csv > $fig/final_stage.md
else
    "$bin/final_stage_dem" $fig/final_stage_points.csv $fig > $fig/final_stage.md
fi
gnuplot $fig/final_stage.gp
