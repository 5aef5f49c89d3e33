# docs/figures/dem_vs_liggghts_TAG.png from a dem_compare run's REF_DIR/grandis.dat and
# REF_DIR/liggghts.dat (make_figures.sh writes them). From the repository root:
#   gnuplot -e "ref='REF_DIR'; tag='Do4'" benchmarks/dem/plot_compare.gp
if (!exists("out")) out = 'docs/figures'
set terminal pngcairo size 900,620 font ",12"
set grid
set output out.'/dem_vs_liggghts_'.tag.'.png'
set title 'Mass in the silo during free discharge ('.tag.'), same initial grains'
set xlabel 't after unplugging (s)'
set ylabel 'M (g)'
set key top right
plot ref.'/grandis.dat' u 1:($2*1e3) w l lw 2 t 'grandis', \
     ref.'/liggghts.dat' u 1:($2*1e3) w l lw 2 t 'LIGGGHTS 3.8'
