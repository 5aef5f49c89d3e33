# Figures of docs/dem.md (dem_janssen.png, dem_forced.png, dem_beverloo.png) from the
# committed data docs/figures/dem_*.dat. Run from the repository root:
#   gnuplot benchmarks/dem/plots.gp
# make_figures.sh copies fresh runs' data to OUT/dem_*.dat and calls it with
#   gnuplot -e "data='OUT'; out='OUT'" benchmarks/dem/plots.gp
if (!exists("data")) data = 'docs/figures'
if (!exists("out")) out = 'docs/figures'
set terminal pngcairo size 900,620 font ",12"
set key top left
set grid

# The Janssen curve p = rho_b g lambda (1 - exp(-h/lambda)) through the fitted values of
# dem_janssen_poured.dat (column 3; column 4 is rho_b g h): lambda recovered by a 1-parameter fit.
stats data.'/dem_janssen_poured.dat' u ($4/$1) nooutput
rho_g = STATS_mean
lambda = 0.02
janssen(h) = rho_g * lambda * (1 - exp(-h / lambda))
set fit quiet
set fit logfile '/dev/null'
fit janssen(x) data.'/dem_janssen_poured.dat' u 1:3 via lambda
set samples 200
set output out.'/dem_janssen.png'
set title 'Static base pressure after filling (D_s = 12 d): grandis DEM vs Janssen'
set xlabel 'fill height h (mm)'
set ylabel 'base pressure (Pa)'
set xrange [0:80]
plot data.'/dem_janssen_poured.dat' u ($1*1e3):2 w p pt 7 ps 1.5 t 'grandis DEM, poured', \
     [0:0.08] '+' u ($1*1e3):(janssen($1)) w l lw 2 t 'Janssen fit (poured)', \
     [0:0.08] '+' u ($1*1e3):(rho_g*$1) w l dt 2 lw 2 t 'hydrostatic {/Symbol r}_b g h (poured)', \
     data.'/dem_janssen_lattice.dat' u ($1*1e3):2 w p pt 4 ps 1.5 t 'grandis DEM, whole lattice dropped'
set xrange [*:*]

set output out.'/dem_forced.png'
set title 'Forced (M_p = 0.05 kg, P = 4.3 kPa) and free discharge, D_s = 12 d, D_o = 5 d'
set xlabel 'mass in the silo M (g)'
set ylabel 'flow rate Q (g/s)'
set xrange [*:*] reverse
plot data.'/dem_forced.dat' u ($2*1e3):($3*1e3) w lp pt 7 ps 0.6 t 'forced (piston)', \
     data.'/dem_free.dat' u ($1*1e3):($2*1e3) w lp pt 5 ps 0.6 t 'free'
set xrange [*:*] noreverse

set output out.'/dem_beverloo.png'
set title 'Steady free discharge (re-insertion), D_s = 12 d: grandis DEM vs Beverloo'
set xlabel 'D_o / d'
set ylabel 'Q (g/s)'
plot data.'/dem_beverloo.dat' u 1:($2*1e3) w p pt 7 ps 1.5 t 'grandis DEM', \
     data.'/dem_beverloo.dat' u 1:($3*1e3) w lp lw 2 t 'Beverloo fit (C, k)', \
     data.'/dem_beverloo.dat' u 1:($4*1e3) w lp dt 2 t 'Beverloo C = 0.58, k = 1.72'
