# Figures of docs/dem.md. gnuplot -e "dir='THEORY_DIR'; jdir='POURED_JANSSEN_DIR'; out='docs/figures'" benchmarks/dem/plots.gp
set terminal pngcairo size 900,620 font ",12"
set key top left
set grid

set output out.'/dem_janssen.png'
set title 'Static base pressure after filling (D_s = 12 d): grandis DEM vs Janssen'
set xlabel 'fill height h (mm)'
set ylabel 'base pressure (Pa)'
set xrange [0:80]
plot jdir.'/janssen.dat' u ($1*1e3):2 w p pt 7 ps 1.5 t 'grandis DEM, poured', \
     jdir.'/janssen_curve.dat' u ($1*1e3):2 w l lw 2 t 'Janssen fit (poured)', \
     jdir.'/janssen_curve.dat' u ($1*1e3):3 w l dt 2 lw 2 t 'hydrostatic {/Symbol r}_b g h (poured)', \
     dir.'/janssen.dat' u ($1*1e3):2 w p pt 4 ps 1.5 t 'grandis DEM, whole lattice dropped'
set xrange [*:*]

set output out.'/dem_forced.png'
set title 'Forced (M_p = 0.05 kg, P = 4.3 kPa) and free discharge, D_s = 12 d, D_o = 5 d'
set xlabel 'mass in the silo M (g)'
set ylabel 'flow rate Q (g/s)'
set xrange [*:*] reverse
plot dir.'/forced.dat' u ($2*1e3):($3*1e3) w lp pt 7 ps 0.6 t 'forced (piston)', \
     dir.'/free.dat' u ($1*1e3):($2*1e3) w lp pt 5 ps 0.6 t 'free'
set xrange [*:*] noreverse

set output out.'/dem_beverloo.png'
set title 'Steady free discharge (re-insertion), D_s = 12 d: grandis DEM vs Beverloo'
set xlabel 'D_o / d'
set ylabel 'Q (g/s)'
plot dir.'/beverloo.dat' u 1:($2*1e3) w p pt 7 ps 1.5 t 'grandis DEM', \
     dir.'/beverloo.dat' u 1:($3*1e3) w lp lw 2 t 'Beverloo fit (C, k)', \
     dir.'/beverloo.dat' u 1:($4*1e3) w lp dt 2 t 'Beverloo C = 0.58, k = 1.72'

