# Working-set curves (the paper's Figures 9, 18): miss rate against the
# per-processor cache size, one series per variant x P. Set by shearbench
# report: datafile (blocks separated by two blank lines, each starting with
# its title), nseries, plottitle, the terminal and the output.
set title plottitle noenhanced
set xlabel 'cache size per processor (bytes)'
set ylabel 'miss rate (%)'
set logscale x 2
set format x '%.0s%cB'
set key top right noenhanced
set grid
set yrange [0:*]
plot for [i=0:nseries-1] datafile index i using 1:2 with linespoints pointtype 7 linewidth 2 title columnheader(1)
