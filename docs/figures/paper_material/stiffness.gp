# The paper's material (Y = 7e7 Pa) against the stiff twin (Y = 7e8 Pa) on the 12 mm silo
# (D_o = 6 d, glass): the fitted Q_end and the measured rates at h = 1 and 1.5 D_s
# against P, every seed a point. Drawn from the tables grandis report writes; from the
# repository root: bash benchmarks/study/make_figures.sh
set terminal pngcairo size 1400,560 enhanced font "DejaVu Sans,11"
set datafile separator ","
set datafile columnheaders
set grid lc rgb "#dddddd"
set key top left box opaque font ",10"
set logscale xy
set xrange [1.8:140]
set xlabel "P = M_p g / A_s (kPa)"
soft = "points.csv"
stiff = "../study/points.csv"
ref(g) = g eq "g12"
P(c) = column("P_Pa") / 1e3
sel(v) = ref(strcol("geometry")) && column("P_Pa") > 0 ? v : NaN
set output "stiffness.png"
set multiplot layout 1,2
set title "Q_{end}: fitted (the exponential's limit) and measured (three fastest windows)"
set ylabel "Q (g/s)"
set yrange [2:60]
plot stiff using (P(0)):(sel(1e3 * column("Q_end_kg_per_s"))) with points pt 5 ps 0.9 lc rgb "#d95f02" title "Q_{end}, Y = 7e8 Pa", \
     soft using (P(0)):(sel(1e3 * column("Q_end_kg_per_s"))) with points pt 7 ps 0.9 lc rgb "#1b9e77" title "Q_{end}, Y = 7e7 Pa (paper)", \
     stiff using (P(0)):(sel(1e3 * column("Q_fast3_kg_per_s"))) with points pt 4 ps 0.9 lc rgb "#d95f02" title "Q_{fast3}, Y = 7e8 Pa", \
     soft using (P(0)):(sel(1e3 * column("Q_fast3_kg_per_s"))) with points pt 6 ps 0.9 lc rgb "#1b9e77" title "Q_{fast3}, Y = 7e7 Pa", \
     [10:120] 3.2 * (x / 16.0)**0.5 * 3 with lines dt 2 lc rgb "#555555" title "P^{1/2}"
set title "measured Q at fixed column heights h"
set yrange [2:30]
plot stiff using (P(0)):(sel(1e3 * column("Q_at_1_Ds_kg_per_s"))) with points pt 5 ps 0.9 lc rgb "#d95f02" title "h = 1 D_s, Y = 7e8 Pa", \
     soft using (P(0)):(sel(1e3 * column("Q_at_1_Ds_kg_per_s"))) with points pt 7 ps 0.9 lc rgb "#1b9e77" title "h = 1 D_s, Y = 7e7 Pa", \
     stiff using (P(0)):(sel(1e3 * column("Q_at_1p5_Ds_kg_per_s"))) with points pt 4 ps 0.9 lc rgb "#7570b3" title "h = 1.5 D_s, Y = 7e8 Pa", \
     soft using (P(0)):(sel(1e3 * column("Q_at_1p5_Ds_kg_per_s"))) with points pt 6 ps 0.9 lc rgb "#e7298a" title "h = 1.5 D_s, Y = 7e7 Pa", \
     [10:120] 7.5 * (x / 40.0)**0.5 with lines dt 2 lc rgb "#555555" title "P^{1/2}"
unset multiplot
