# Renders docs/figures/final_stage.png: the final-stage variants of the balance against the
# DEM study's points (docs/reports/final_stage.md). Regenerate
# everything (points, fits, CSV, this figure) from the repository root with
#   sh docs/figures/final_stage.sh
# Inputs: final_stage.csv (one row per DEM point), final_stage_curves.csv (the models'
# collapse curves); the first line of each is its header.
set terminal pngcairo size 1300,560 font ",11"
set output "docs/figures/final_stage.png"
set datafile separator ","
set multiplot layout 1,2 title "Final stage of a forced discharge: Q_{end} of the balance's variants against DEM (95 % intervals)"
set logscale xy
set grid
set key top left font ",9"

set title "collapse: Q_{end} / (sqrt(rho_b P) D_e^2) against D_e/D_s"
set xlabel "D_e / D_s"
set ylabel "Q_{end} / (sqrt(rho_b P) D_e^2)"
set xrange [0.15:0.75]
set xtics (0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.75)
set key bottom right
F(q, rho, p, de) = q / (sqrt(rho * p) * de * de)
plot "docs/figures/final_stage_curves.csv" skip 1 u 1:2 w l lw 2 lc rgb "#1f77b4" t "paper, Eq. (eq-q-inf): slope 1/2", \
     "" skip 1 u 1:3 w l lw 2 dt 2 lc rgb "#17becf" t "A: plug-flow K_{in}", \
     "" skip 1 u 1:4 w l lw 2 lc rgb "#2ca02c" t "B: fluctuations carried out (theta fitted)", \
     "" skip 1 u 1:5 w l lw 2 lc rgb "#d62728" t "C: flat base (lambda fitted)", \
     "" skip 1 u 1:6 w l lw 2 dt 4 lc rgb "#9467bd" t "C with lambda = 1 (no constant fitted): slope 1", \
     "" skip 1 u 1:7 w l lw 2 dt 3 lc rgb "black" t "Eq. (eq:scaling), chi = 0.25: slope 1", \
     "docs/figures/final_stage.csv" skip 1 u 6:(F($7, $19, $5, $4)):(F($8, $19, $5, $4)):(F($9, $19, $5, $4)) w yerrorbars pt 7 ps 1.2 lc rgb "#ff7f0e" t "DEM points"

set title "parity: model against DEM (filled: fit half, open: test half)"
set xlabel "DEM Q_{end} (g/s)"
set xtics auto
set key top left
set ylabel "model Q_{end} (g/s)"
set autoscale x
set xrange [5:100]
set yrange [5:100]
plot x w l lc rgb "gray" t "equal", \
     "docs/figures/final_stage.csv" skip 1 u ($7*1000):($10*1000):($8*1000):($9*1000) w xerrorbars pt 6 lc rgb "#1f77b4" t "paper", \
     "" skip 1 u ($7*1000):($12*1000):($8*1000):($9*1000) w xerrorbars pt 8 lc rgb "#2ca02c" t "B", \
     "" skip 1 u ($7*1000):((strcol(2) eq "fit") ? $13*1000 : 1/0) w p pt 7 ps 1.4 lc rgb "#d62728" t "C, fit half", \
     "" skip 1 u ($7*1000):((strcol(2) eq "test") ? $13*1000 : 1/0) w p pt 6 ps 1.4 lc rgb "#d62728" t "C, test half", \
     "" skip 1 u ($7*1000):($14*1000) w p pt 12 ps 1.4 lc rgb "#9467bd" t "C, lambda = 1", \
     "" skip 1 u ($7*1000):($15*1000) w p pt 4 lc rgb "black" t "Eq. (eq:scaling)"
unset multiplot
