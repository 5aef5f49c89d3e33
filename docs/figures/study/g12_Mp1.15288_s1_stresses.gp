# Renders docs/figures/study/g12_Mp1.15288_s1_stresses.png (arXiv:2509.04368, Figs. szz and srr) from the CSVs of
# grandis fields. Run from the folder grandis fields ran in (the repository root):
#   grandis fields --point benchmarks/study/results/points/g12_Mp1.15288_s1 --out docs/figures/study
set terminal pngcairo size 1400,560 font ",11"
set output "docs/figures/study/g12_Mp1.15288_s1_stresses.png"
set datafile separator ","
set multiplot layout 1,2 title "g12\\_Mp1.15288\\_s1: D_s = 12 mm, D_o = 6 mm, d = 1 mm, P = 100 kPa, rho_b = 1506 kg/m^3 (DEM, measured)"
set xlabel "M (kg), mass in the silo"
set logscale y
set format y "10^{%T}"
set grid
set key bottom left spacing 1.1 font ",10"
set title "(a) base: DEM base force / A_s; Walters sigma^0_{zz}, Eq. (eq-walters2)"
set ylabel "pressure (Pa)"
plot "docs/figures/study/g12_Mp1.15288_s1_stresses.csv" skip 1 using 2:5 with points pt 7 ps 0.4 lc rgb "#aaaaaa" title "DEM, every 10 ms", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses.csv" skip 1 using 2:6 with lines lw 2 lc rgb "black" title "DEM, window mean", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:3 with lines lw 2 lc rgb "#1f77b4" title "Walters, {/Symbol b} = 1", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:4 with lines lw 2 lc rgb "#d62728" title "Walters, {/Symbol b} = 0.7", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:7 with lines lw 1.5 dt 2 lc rgb "#2ca02c" title "Janssen (static, Jaky K)", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:8 with lines lw 1 dt 3 lc rgb "#555555" title "P = g M_p / A_s"
set title "(b) side wall: DEM wall force / (2{/Symbol p} R_s z); Walters <{/Symbol s}_{rr}>, Eq. (eq-walters3)"
plot "docs/figures/study/g12_Mp1.15288_s1_stresses.csv" skip 1 using 2:8 with points pt 7 ps 0.4 lc rgb "#aaaaaa" title "DEM, every 10 ms", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses.csv" skip 1 using 2:9 with lines lw 2 lc rgb "black" title "DEM, window mean", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:5 with lines lw 2 lc rgb "#1f77b4" title "Walters, {/Symbol b} = 1", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:6 with lines lw 2 lc rgb "#d62728" title "Walters, {/Symbol b} = 0.7", \
     "docs/figures/study/g12_Mp1.15288_s1_stresses_theory.csv" skip 1 using 1:8 with lines lw 1 dt 3 lc rgb "#555555" title "P"
unset multiplot
