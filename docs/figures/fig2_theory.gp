# Renders fig2_theory.png from fig2_theory.csv (written by the fig2_discharge example; the
# first line is the header, skipped) in the folder `dir`. Run from the repository root:
#   build/release/bin/fig2_discharge --out /tmp/fig2 && gnuplot -e "dir='/tmp/fig2'" docs/figures/fig2_theory.gp
# The committed docs/figures/fig2_theory.{csv,json,png}: bash docs/figures/make_theory.sh
set terminal pngcairo size 1300,520 font ",11"
if (!exists("dir")) dir = "docs/figures"
set output dir . "/fig2_theory.png"
set datafile separator ","
set multiplot layout 1,2 title "Fig. 2 from the theory, Hagen closure (Ds = 30 mm, Do = 6 mm, d = 1 mm, glass, M0 = 0.5 kg): quasi-static (solid), inertial from rest (dashed)"
masses = "0 1 2 4 6 8"
set key top left title "M_p (kg)"
set xlabel "t (s)"
set ylabel "Q (kg/s)"
set title "(a) Q(t)"
set logscale y
set yrange [1e-3:0.1]
plot for [i=0:5] (dir . "/fig2_theory.csv") index i using 3:5 with lines lw 2 lc i+1 title word(masses, i+1), \
     for [i=6:11] (dir . "/fig2_theory.csv") index i using 3:5 with lines lw 1.5 dt 2 lc i-5 notitle
set xlabel "M (kg)"
set ylabel "Q / Q_{free}"
set title "(b) Q/Q_{free} against the mass in the silo"
set xrange [0:0.5]
set yrange [0.1:20]
plot for [i=0:5] (dir . "/fig2_theory.csv") index i using 4:6 with lines lw 2 lc i+1 title word(masses, i+1), \
     for [i=6:11] (dir . "/fig2_theory.csv") index i using 4:6 with lines lw 1.5 dt 2 lc i-5 notitle
unset multiplot
