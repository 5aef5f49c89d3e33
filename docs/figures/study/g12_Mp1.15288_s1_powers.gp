# Renders docs/figures/study/g12_Mp1.15288_s1_powers.png (arXiv:2509.04368, Fig. energies) from the CSVs of
# grandis fields. Run from the folder grandis fields ran in (the repository root):
#   grandis fields --point benchmarks/study/results/points/g12_Mp1.15288_s1 --out docs/figures/study
set terminal pngcairo size 1800,900 font ",10"
set output "docs/figures/study/g12_Mp1.15288_s1_powers.png"
set datafile separator ","
set multiplot layout 2,4 title "g12\\_Mp1.15288\\_s1: D_s = 12 mm, D_o = 6 mm, d = 1 mm, P = 100 kPa, rho_b = 1506 kg/m^3 (DEM, measured)\nDEM (grey: every 10 ms; black: window mean) and Eq. (energy-balance) at the measured M(t), Q, dQ/dt (red)"
set xlabel "t (s) from the unplug"
set grid
set key top left font ",9"
set ylabel "W"
f = "docs/figures/study/g12_Mp1.15288_s1_powers.csv"
set title "(a) W_g, Eq. (wg)"
plot f skip 1 using 1:7 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:8 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:21 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(b) W_p, Eq. (eq:wp1)"
plot f skip 1 using 1:9 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:10 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:22 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(c) W_{out}, Eq. (wout)"
plot f skip 1 using 1:11 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:12 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:23 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(d) W_d, Eq. (wd)"
plot f skip 1 using 1:13 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:14 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:24 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(e) dK/dt, Eq. (k-in) (DEM: translation + rotation)"
plot f skip 1 using 1:15 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:16 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:28 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(f) dE_{el}/dt (theory: neglected)"
plot f skip 1 using 1:17 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:18 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:29 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(g) residual W_g + W_p - W_{out} - W_{el} - W_d - dK/dt"
plot f skip 1 using 1:19 with points pt 7 ps 0.3 lc rgb "#aaaaaa" notitle, \
     f skip 1 using 1:20 with lines lw 2 lc rgb "black" title "DEM", \
     f skip 1 using 1:30 with lines lw 2 lc rgb "#d62728" title "theory"
set title "(h) W_d: DEM; theory's terms (eq:wd1), (wd), (eq:wd3)"
plot f skip 1 using 1:14 with lines lw 2 lc rgb "black" title "DEM W_d", \
     f skip 1 using 1:25 with lines lw 2 lc rgb "#1f77b4" title "side wall", \
     f skip 1 using 1:26 with lines lw 2 lc rgb "#2ca02c" title "cone", \
     f skip 1 using 1:27 with lines lw 2 lc rgb "#ff7f0e" title "piston"
unset multiplot
