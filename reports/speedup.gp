# Speedup curves (the paper's Figures 4, 6, 12): one series per variant row.
# Set by shearbench report: datafile (blocks, one per series, separated by
# two blank lines; each block's first line is its title), nseries, maxp,
# plottitle, the terminal and the output.
set title plottitle
set xlabel 'threads (P)'
set ylabel 'speedup'
set key top left
set grid
set xrange [0.8:maxp * 1.1]
set yrange [0:*]
if (maxp > 4) { set logscale x 2; set xtics 2 } else { set xtics 1 }
plot x title 'ideal' with lines dashtype 2 linecolor rgb '#999999', \
     for [i=0:nseries-1] datafile index i using 1:2 with linespoints pointtype 7 linewidth 2 title columnheader(1)
