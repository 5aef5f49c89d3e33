# The paper's silo in the DEM (docs/reports/paper_silo.md): (a) Q(t), (b) Q(M)
# with the paper's exponential fit, as the paper's Fig. 2, and the empirical law's and the
# theory's Q_end for the same scene (the theory's is off the scale and named in the key).
# Drawn by make.sh (bash docs/figures/paper_silo/make.sh) from the point CSVs of
# benchmarks/study/paper_silo/points, the fits of `grandis fit` and fits.gp.
set terminal pngcairo size 1400,560 enhanced font "DejaVu Sans,11"
set datafile separator ","
set grid lc rgb "#dddddd"
load "fits.gp"
forced = "../../../benchmarks/study/paper_silo/points/p30_Mp6.12466_s1.csv"
free = "../../../benchmarks/study/paper_silo/points/p30_Mp0_s1.csv"
set output "paper_silo.png"
set multiplot layout 1,2 title "The paper's silo in the DEM: D_s = 30 d, D_o = 6 d, glass, 3e4 grains (39 g), Y = 7e8 Pa"
set key top right box opaque font ",9"
set xlabel "t after the unplugging (s)"
set ylabel "Q (g/s)"
set title "(a) flow rate against time (log scale: the free discharge's trickle)"
set logscale y
set yrange [0.005:20]
p_t = NaN; p_m = NaN
plot forced using 1:($5 * 1000) with lines lw 1.5 lc rgb "#d95f02" title "85 kPa, Q smoothed", \
     "p30_Mp6.12466_s1.fit.csv" skip 1 using 1:($3 * 1000) with points pt 7 ps 0.6 lc rgb "#d95f02" title "85 kPa, windows of 0.05 s", \
     (have_free ? free : forced) using 1:(have_free ? $5 * 1000 : 1/0) with lines lw 1.5 lc rgb "#1b9e77" title (have_free ? "free, Q smoothed (its floor: one grain per 0.1 s)" : "free: not run"), \
     (have_free ? free : forced) every 100 using 1:(q1 = (have_free && p_t == p_t) ? ($3 - p_m) / ($1 - p_t) * 1000 : 1/0, p_t = $1, p_m = $3, q1 > 0 ? q1 : 1/0) \
        with linespoints pt 7 ps 0.5 lw 1 lc rgb "#000000" title "free, mass out per 1 s (the trickle)", \
     forced_beverloo with lines dt 3 lc rgb "#555555" title sprintf("Beverloo, C = 0.58, k = 1.72: %.2f g/s", forced_beverloo)
unset logscale y
set xlabel "M, mass in the silo (g)"
set title "(b) flow rate against the mass in the silo"
set xrange [42:0]
set yrange [0:17]
set key top left
set ylabel "Q (g/s)"
stats "p30_Mp6.12466_s1.fit.csv" skip 1 using ($2 * 1000) nooutput
forced_M_last = STATS_min
fit_Q(m) = (forced_Q_end - forced_Q_ini) * exp(-m / forced_M_decay) + forced_Q_ini
set samples 200
# the free discharge, once it exists: its windows and Q_free (the study's mean of the windows with M >= 0.25 M0)
# a fitted Q_end (the exponential fit identified) gives Q_end / Q_free; without one, neither is drawn
fitted = forced_Q_end == forced_Q_end
ratio_text = fitted ? sprintf("; Q_{end} / Q_{free} = %.2f", forced_Q_end / Q_free) : ""
free_b = have_free ? sprintf(', "p30_Mp0_s1.fit.csv" skip 1 using ($2 * 1000):($3 * 1000):($4 * 1000 * 1.96) with yerrorbars pt 6 ps 0.6 lc rgb "#1b9e77" title "free, windows (95 %%)", %.6g with lines lw 2 lc rgb "#1b9e77" title "Q_{free} %.2f [%.2f, %.2f] g/s%s"', Q_free, Q_free, Q_free_lo, Q_free_hi, ratio_text) : ""
fit_b = fitted ? sprintf(', [forced_M_last:39.4] fit_Q(x) with lines lw 2 lc rgb "#7f2704" title "fit: Q_{ini} %.2f [%.2f, %.2f], Q_{end} %.1f [%.1f, %.1f] g/s, M_{decay} %.1f g", [0:forced_M_last] fit_Q(x) with lines lw 2 dt 2 lc rgb "#7f2704" title "the fit beyond the last window (Q_{end}: its limit at M = 0)"', forced_Q_ini, forced_Q_ini_lo, forced_Q_ini_hi, forced_Q_end, forced_Q_end_lo, forced_Q_end_hi, forced_M_decay) \
               : ', NaN with lines lw 2 lc rgb "#7f2704" title "exponential fit not identifiable: M_{decay} beyond the measured column"'
plot "p30_Mp6.12466_s1.fit.csv" skip 1 using ($2 * 1000):($3 * 1000):($4 * 1000 * 1.96) with yerrorbars pt 7 ps 0.6 lc rgb "#d95f02" title "85 kPa, windows (95 %)" @fit_b, \
     forced_empirical_Q_end with lines dt 2 lw 1.5 lc rgb "#1f78b4" title sprintf("Q_{end}, Eq. (eq:scaling), chi = 0.25: %.2f g/s", forced_empirical_Q_end), \
     forced_empirical_Q_end * study_chi / 0.25 with lines dt 4 lw 1.5 lc rgb "#1f78b4" title sprintf("the same, the study's chi = %.3f: %.2f g/s", study_chi, forced_empirical_Q_end * study_chi / 0.25), \
     forced_beverloo with lines dt 3 lc rgb "#555555" title sprintf("Beverloo: %.2f g/s (the theory's Q_{end}, %.1f g/s, is off the scale)", forced_beverloo, forced_theory_Q_end) @free_b
unset multiplot
