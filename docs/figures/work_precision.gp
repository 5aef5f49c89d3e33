# Renders docs/figures/work_precision.png from work_precision.csv (written by
# bench_dynamics_work_precision). Run from the repository root:
#   gnuplot docs/figures/work_precision.gp
set terminal pngcairo size 1400,1000 font ",11"
if (!exists("dir")) dir = "docs/figures"  # another run: gnuplot -e "dir='FOLDER'" docs/figures/work_precision.gp
set output dir . "/work_precision.png"
set datafile separator ","
set logscale xy
set format x "10^{%T}"
set format y "10^{%T}"
set grid
set xlabel "relative error (solid: discharge time; dashed: max |M(t) - M_{ref}(t)| / M_0 on 50 points)"
set ylabel "time per solve (us), solver re-used"
set xrange [1e-15:1e-1]
set key top right
solvers = "quadrature cvode-bdf cvode-adams dopri5 rk4 auto"
f(col, s) = (strcol(2) eq s) ? column(col) : 1/0
titles = "'quasi-static, free discharge (Ds=30mm, Do=6mm, Mp=0, M0=1kg)' 'quasi-static, forced (Ds=30mm, Do=6mm, Mp=6kg, M0=1kg)' 'inertial, forced, from rest (Ds=30mm, Do=6mm, Mp=6kg, M0=1kg)' 'inertial, free, from rest (Ds=30mm, Do=6mm, Mp=0, M0=0.2kg)'"
set multiplot layout 2,2 title "grandis::dynamics work-precision (reference: long-double tanh-sinh; inertial: dopri5 at rtol 1e-13)"
do for [c=0:3] {
    set title word(titles, c+1)
    plot for [k=1:6] (dir . "/work_precision.csv") index c using (f(6, word(solvers,k))):(f(4, word(solvers,k))) \
             with linespoints lw 2 pt 7 ps 0.8 lc k title word(solvers,k), \
         for [k=1:6] (dir . "/work_precision.csv") index c using (f(7, word(solvers,k))):(f(5, word(solvers,k))) \
             with linespoints lw 1 dt 2 pt 6 ps 0.8 lc k notitle
}
unset multiplot
