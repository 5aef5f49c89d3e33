# Renders scaling_laws.png, the theory's scaling plots (paper Figs. 3-6), from the CSV files
# of the scaling_laws example (the first line of each CSV is its header) in the folder `dir`.
# Run from the repository root:
#   build/release/bin/scaling_laws --out /tmp/scaling && gnuplot -e "dir='/tmp/scaling'" docs/figures/scaling_laws.gp
# The committed docs/figures/scaling_*.csv, scaling_laws.{json,png}: bash docs/figures/make_theory.sh
set terminal pngcairo size 1200,900 font ",11"
if (!exists("dir")) dir = "docs/figures"
set output dir . "/scaling_laws.png"
set datafile separator ","
set multiplot layout 2,2 title "grandis: flow rates from the theory, normalised by Q_{free} (Hagen), reference silo D_s = 30 d, M_0 = 0.5 kg"
set logscale xy
set key top left font ",9"
set ylabel "Q / Q_{free}"
set grid

set title "pressure (paper Fig. 3)"
set xlabel "P (Pa)"
plot (dir . "/scaling_pressure.csv") skip 1 u 1:($5/$2) w l lw 2 t "Q_{end} (eq-q-inf)", \
     "" skip 1 u 1:($7/$2) w l lw 2 dt 2 t "Q_{end} empirical (eq:scaling)", \
     "" skip 1 u 1:($3/$2) w l lw 2 t "Q_{ini}, Jenike closure", \
     "" skip 1 u 1:($4/$2) w l lw 2 t "Q_{ini}, Hagen closure"

set title "material density at P = 85 kPa (paper Fig. 4), Q over Q_{free} of glass"
set xlabel "rho / rho_{glass}"
set ylabel "Q / Q_{free}(glass)"
plot (dir . "/scaling_density.csv") skip 1 u 1:($5*$1/$2) w l lw 2 t "Q_{end}: slope 1/2", \
     "" skip 1 u 1:($7*$1/$2) w l lw 2 dt 2 t "Q_{end} empirical: slope 1/2", \
     "" skip 1 u 1:($4*$1/$2) w l lw 2 t "Q_{ini}, Hagen closure: slope 1"

set title "effective orifice at P = 85 kPa (paper Fig. 5), Q over Q_{free} at D_o = 6 d"
set xlabel "(D_o - k d)/d"
set ylabel "Q / Q_{free}(D_o = 6 d)"
n(x) = (x/4.28)**2.5
plot (dir . "/scaling_orifice.csv") skip 1 u 1:($5/$2*n($1)) w l lw 2 t "Q_{end}: slope 5/2", \
     "" skip 1 u 1:($7/$2*n($1)) w l lw 2 dt 2 t "Q_{end} empirical: slope 3", \
     "" skip 1 u 1:($4/$2*n($1)) w l lw 2 t "Q_{ini}, Hagen closure: slope 5/2"

set title "silo diameter at P = 85 kPa (paper Fig. 6)"
set xlabel "D_s / D_o"
set ylabel "Q / Q_{free}"
plot (dir . "/scaling_silo.csv") skip 1 u 1:($5/$2) w l lw 2 t "Q_{end}: slope -1/2", \
     "" skip 1 u 1:($7/$2) w l lw 2 dt 2 t "Q_{end} empirical: slope -1", \
     "" skip 1 u 1:($4/$2) w l lw 2 t "Q_{ini}, Hagen closure"
unset multiplot
