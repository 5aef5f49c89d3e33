# Q(M) of the forced discharge, grandis and LIGGGHTS, three seeds each, with the fitted
# exponential Q(M) of each run (benchmarks/dem/liggghts_forced_seeds.sh writes the data).
#   gnuplot -e "res='benchmarks/dem/results/liggghts_forced_seeds'" benchmarks/dem/liggghts_forced_seeds.gp
# from the repository root; writes docs/figures/dem_vs_liggghts_forced_seeds.png.
if (!exists("res")) res = 'benchmarks/dem/results/liggghts_forced_seeds'
if (!exists("png")) png = 'docs/figures/dem_vs_liggghts_forced_seeds.png'
if (!exists("Do_d")) Do_d = 6
if (!exists("window")) window = 0.02
set terminal pngcairo size 900,600 font ",11"
set output png
set datafile separator ","
set key top left
set yrange [0:*]
set xlabel "mass in the silo M (g)"
set ylabel "flow rate Q (g/s)"
set title sprintf("Forced discharge, D_s = 10 mm, D_o = %g d, 3000 grains, P = 30 kPa: Q(M) in windows of %g s\n(filled: the windows fitted; open: below M_{min}; lines: the fitted exponential Q(M))", Do_d, window)
set grid
set xrange [*:*] reverse
f(code, s) = sprintf("%s/fit_%s_s%d.csv", res, code, s)
# columns: t_s,M_kg,Q_kg_per_s,Q_standard_error_kg_per_s,samples_count,fitted_flag,Q_quasi_static_kg_per_s,Q_fit_kg_per_s
fitted(flag, v) = flag == 1 ? v : NaN
left(flag, v) = flag == 1 ? NaN : v
plot for [s=1:3] f("grandis", s) every ::1 using ($2*1e3):(fitted($6, $3*1e3)):($4*1e3) with yerrorbars pt 7 ps 0.7 lc rgb word("#1f4e9c #3f7fd0 #86b1ea", s) title sprintf("grandis, seed %d", s), \
     for [s=1:3] f("grandis", s) every ::1 using ($2*1e3):(left($6, $3*1e3)):($4*1e3) with yerrorbars pt 6 ps 0.7 lc rgb word("#1f4e9c #3f7fd0 #86b1ea", s) notitle, \
     for [s=1:3] f("grandis", s) every ::1 using ($2*1e3):(fitted($6, $8*1e3)) with lines lw 2 lc rgb word("#1f4e9c #3f7fd0 #86b1ea", s) notitle, \
     for [s=1:3] f("liggghts", s) every ::1 using ($2*1e3):(fitted($6, $3*1e3)):($4*1e3) with yerrorbars pt 5 ps 0.7 lc rgb word("#9c1f1f #d03f3f #ea8686", s) title sprintf("LIGGGHTS, seed %d", s), \
     for [s=1:3] f("liggghts", s) every ::1 using ($2*1e3):(left($6, $3*1e3)):($4*1e3) with yerrorbars pt 4 ps 0.7 lc rgb word("#9c1f1f #d03f3f #ea8686", s) notitle, \
     for [s=1:3] f("liggghts", s) every ::1 using ($2*1e3):(fitted($6, $8*1e3)) with lines lw 2 dt 2 lc rgb word("#9c1f1f #d03f3f #ea8686", s) notitle
