# The validation study's figures (docs/reports/validation_study.md, "The study's results"), drawn from
# the tables `grandis report` writes. From the repository root:
#   bash benchmarks/study/make_figures.sh
# (or: cd docs/figures/study && gnuplot study.gp, after grandis report --out docs/figures/study)
set terminal pngcairo size 1400,560 enhanced font "DejaVu Sans,11"
set datafile separator ","
set grid lc rgb "#dddddd"
set key top left box opaque font ",9"
set style line 1 lc rgb "#1b9e77" pt 7 ps 0.8
set style line 2 lc rgb "#d95f02" pt 5 ps 0.8
set style line 3 lc rgb "#555555" pt 6 ps 1.0

# ---- Fig. 2: Q(t) and Q/Q_free against M, reference geometry, one seed per pressure
stats "fig2_dem.csv" skip 1 using 1 nooutput
nblocks = STATS_blocks
array pressure[nblocks]
do for [i = 1:nblocks] {
    stats "fig2_dem.csv" skip 1 index (i - 1) using 1 nooutput
    pressure[i] = STATS_min
}
label(p) = p == 0 ? "free" : sprintf("%.3g kPa", p / 1000)
set output "study_fig2.png"
# darker colours than gnuplot's default cycle (its yellow is faint on white)
set linetype 1 lc rgb "#6a3d9a"
set linetype 2 lc rgb "#1b9e77"
set linetype 3 lc rgb "#1f78b4"
set linetype 4 lc rgb "#d95f02"
set linetype 5 lc rgb "#e7298a"
set linetype 6 lc rgb "#66a61e"
set linetype 7 lc rgb "#a6761d"
set linetype 8 lc rgb "#333333"
set multiplot layout 1,2 title "grandis DEM, D_s = 12 d, D_o = 6 d, one seed per pressure"
set xlabel "t (s)"
set ylabel "Q (g/s)"
set xrange [0:4]
set yrange [0:16]
set title "Q(t): DEM (points); theory: quasi-static Eq. (diff) (solid), inertial from rest (dashed)"
plot for [i = 1:nblocks] "fig2_dem.csv" skip 1 index (i - 1) using 2:($4 * 1000) with points pt 7 ps 0.5 lc i title label(pressure[i]), \
     NaN with lines lw 1.5 lc rgb "black" title "theory, quasi-static", NaN with lines lw 1.5 dt 2 lc rgb "black" title "theory, inertial", \
     for [i = 1:nblocks] "fig2_theory.csv" skip 1 index (i - 1) using 2:($4 > 0 ? $4 * 1000 : 1/0) with lines lw 1.5 lc i notitle, \
     for [i = 1:nblocks] "fig2_theory.csv" skip 1 index (i - 1) using 2:($5 > 0 ? $5 * 1000 : 1/0) with lines lw 1.5 dt 2 lc i notitle
set xrange [0:*]
set yrange [0:*]
set xlabel "M (g)"
set ylabel "Q / Q_{free}"
set key top right
set title "Q/Q_{free} against M: DEM (points) and its exponential fits (lines)"
plot for [i = 1:nblocks] "fig2_dem.csv" skip 1 index (i - 1) using ($3 * 1000):5 with points pt 7 ps 0.5 lc i title label(pressure[i]), \
     for [i = 1:nblocks] "fig2_dem.csv" skip 1 index (i - 1) using ($3 * 1000):($6 / ($4 / $5)) with lines lw 2 lc i notitle
unset multiplot
unset title
set xrange [*:*]
set yrange [*:*]

# ---- Fig. 3: Q_ini and Q_end against P
set output "study_fig3.png"
set terminal pngcairo size 900,640 enhanced font "DejaVu Sans,11"
set logscale xy
set xrange [200:3e5]
set key inside top left font ",9"
set xlabel "P (Pa)"
set ylabel "Q / Q_{free}"
set key top left
set title "Q_{ini} and Q_{end} against the piston pressure (D_s = 12 d, D_o = 6 d, glass)"
plot "fig3_pressure.csv" skip 1 using 1:($9 > 0 ? $6 : 1/0):7:8 with yerrorbars ls 2 title "DEM Q_{end} (95 %)", \
     "fig3_pressure.csv" skip 1 using 1:($9 > 0 ? $3 : 1/0):4:5 with yerrorbars ls 1 title "DEM Q_{ini} (95 %)", \
     "fig3_pressure.csv" skip 1 using 1:($9 > 0 ? 1/0 : $3):4:5 with yerrorbars ls 3 title "DEM mean rate, no rise resolved (95 %)", \
     "fig3_theory.csv" skip 1 using 1:3 with lines lw 2 lc rgb "#d95f02" title "theory Q_{end}, Eq. (eq-q-inf)", \
     "fig3_theory.csv" skip 1 using 1:2 with lines lw 2 lc rgb "#1b9e77" title "theory Q_{ini}, Eq. (eq-q-asint-inf)", \
     "fig3_theory.csv" skip 1 using 1:4 with lines lw 1.5 dt 2 lc rgb "#7570b3" title "Eq. (eq:scaling), {/Symbol c} = 0.25", \
     "fig3_theory.csv" skip 1 using 1:($5 > 0 ? $5 : 1/0) with lines lw 1.5 dt 3 lc rgb "#e6ab02" title "Peng et al., Q_{free} + a P (a fitted at low P)", \
     "fig3_theory.csv" skip 1 using 1:($6 > 0 ? $6 : 1/0) with lines lw 3 lc rgb "#666666" title "power law fitted at high P"
unset title
set key inside top left

# ---- Figs. 4-6: the sweeps at 40 kPa
set output "study_fig456.png"
set terminal pngcairo size 1500,520 enhanced font "DejaVu Sans,11"
set multiplot layout 1,3 title "Q_{ini} and Q_{end} at P = 40 kPa: grandis DEM (points, 95 %), power laws fitted (thick grey), the theory (lines), Eq. (eq:scaling) (dashed)"
set key top left font ",8"
set xrange [800:15000]
set xlabel "{/Symbol r} (kg/m^3)"
set xtics (1000, 2000, 3000, 5000, 10000)
plot "fig4_density.csv" skip 1 using 1:($9 > 0 ? $6 : 1/0):7:8 with yerrorbars ls 2 title "Q_{end}", \
     "fig4_density.csv" skip 1 using 1:($9 > 0 ? $3 : 1/0):4:5 with yerrorbars ls 1 title "Q_{ini}", \
     "fig4_density.csv" skip 1 using 1:($9 > 0 ? 1/0 : $3):4:5 with yerrorbars ls 3 title "mean rate (no rise resolved; not fitted)", \
     NaN with lines lw 2 lc rgb "#d95f02" title "theory Q_{end}", NaN with lines lw 2 lc rgb "#1b9e77" title "theory Q_{ini}", \
     NaN with lines lw 1.5 dt 2 lc rgb "#7570b3" title "Eq. (eq:scaling)", NaN with lines lw 3 lc rgb "#666666" title "fitted power laws", \
     "fig4_density_theory.csv" skip 1 using 1:3 with lines lw 2 lc rgb "#d95f02" notitle, \
     "fig4_density_theory.csv" skip 1 using 1:2 with lines lw 2 lc rgb "#1b9e77" notitle, \
     "fig4_density_theory.csv" skip 1 using 1:4 with lines lw 1.5 dt 2 lc rgb "#7570b3" notitle, \
     "fig4_density_theory.csv" skip 1 using 1:($5 > 0 ? $5 : 1/0) with lines lw 3 lc rgb "#666666" notitle, \
     "fig4_density_theory.csv" skip 1 using 1:($6 > 0 ? $6 : 1/0) with lines lw 3 lc rgb "#aaaaaa" notitle
set xrange [2:10]
set xtics (2, 3, 4, 5, 6, 8, 10)
set xlabel "D_o - k d (mm)"
plot "fig5_orifice.csv" skip 1 using ($1 * 1000):($9 > 0 ? $6 : 1/0):7:8 with yerrorbars ls 2 title "Q_{end}", \
     "fig5_orifice.csv" skip 1 using ($1 * 1000):($9 > 0 ? $3 : 1/0):4:5 with yerrorbars ls 1 title "Q_{ini}", \
     "fig5_orifice.csv" skip 1 using ($1 * 1000):($9 > 0 ? 1/0 : $3):4:5 with yerrorbars ls 3 title "mean rate (no rise resolved; not fitted)", \
     "fig5_orifice_theory.csv" skip 1 using ($1 * 1000):3 with lines lw 2 lc rgb "#d95f02" notitle, \
     "fig5_orifice_theory.csv" skip 1 using ($1 * 1000):2 with lines lw 2 lc rgb "#1b9e77" notitle, \
     "fig5_orifice_theory.csv" skip 1 using ($1 * 1000):4 with lines lw 1.5 dt 2 lc rgb "#7570b3" notitle, \
     "fig5_orifice_theory.csv" skip 1 using ($1 * 1000):($5 > 0 ? $5 : 1/0) with lines lw 3 lc rgb "#666666" notitle, \
     "fig5_orifice_theory.csv" skip 1 using ($1 * 1000):($6 > 0 ? $6 : 1/0) with lines lw 3 lc rgb "#aaaaaa" notitle
set xrange [6:25]
set xtics (6, 8, 10, 12, 16, 20, 25)
set xlabel "D_s (mm)"
plot "fig6_silo.csv" skip 1 using ($1 * 1000):($9 > 0 ? $6 : 1/0):7:8 with yerrorbars ls 2 title "Q_{end}", \
     "fig6_silo.csv" skip 1 using ($1 * 1000):($9 > 0 ? $3 : 1/0):4:5 with yerrorbars ls 1 title "Q_{ini}", \
     "fig6_silo.csv" skip 1 using ($1 * 1000):($9 > 0 ? 1/0 : $3):4:5 with yerrorbars ls 3 title "mean rate (no rise resolved; not fitted)", \
     "fig6_silo_theory.csv" skip 1 using ($1 * 1000):3 with lines lw 2 lc rgb "#d95f02" notitle, \
     "fig6_silo_theory.csv" skip 1 using ($1 * 1000):2 with lines lw 2 lc rgb "#1b9e77" notitle, \
     "fig6_silo_theory.csv" skip 1 using ($1 * 1000):4 with lines lw 1.5 dt 2 lc rgb "#7570b3" notitle, \
     "fig6_silo_theory.csv" skip 1 using ($1 * 1000):($5 > 0 ? $5 : 1/0) with lines lw 3 lc rgb "#666666" notitle, \
     "fig6_silo_theory.csv" skip 1 using ($1 * 1000):($6 > 0 ? $6 : 1/0) with lines lw 3 lc rgb "#aaaaaa" notitle
unset multiplot

set xrange [*:*]
set xtics autofreq

# ---- Fig. 7: every Q_end against Eq. (eq:scaling)
set output "study_fig7.png"
set terminal pngcairo size 800,640 enhanced font "DejaVu Sans,11"
set key top left
set xlabel "{/Symbol r}_b^{1/2} P^{1/2} (D_o - k d)^3 / D_s (kg/s)"
set ylabel "Q_{end} (kg/s)"
set title "Q_{end} of every forced point against Eq. (eq:scaling) with {/Symbol c} = 1"
stats "fig7_scaling.csv" skip 1 using 2:3 nooutput
set xrange [STATS_min_x / 1.5 : STATS_max_x * 1.5]
stats "fig7_scaling.csv" skip 1 using 4 nooutput
y_lo = STATS_min
stats "fig7_scaling.csv" skip 1 using 6 nooutput
set yrange [y_lo / 1.5 : STATS_max * 1.5]
set xtics (0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.2, 0.3)
set ytics (0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.2)
plot "fig7_scaling.csv" skip 1 using 2:3:4:5 with yerrorbars ls 2 title "grandis DEM Q_{end} (95 %)", \
     "fig7_scaling.csv" skip 1 using 2:6 with points pt 6 ps 1 lc rgb "#666666" title "theory Q_{end}, Eq. (eq-q-inf)", \
     "fig7_scaling.csv" skip 1 using 2:($8 > 0 ? $8 : 1/0) smooth unique with lines lw 3 lc rgb "#666666" title "{/Symbol c} fitted (fits.json)", \
     0.25 * x with lines lw 1.5 dt 2 lc rgb "#7570b3" title "{/Symbol c} = 0.25 (the paper)"
