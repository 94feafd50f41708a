# Error against time (issue 7's accuracy table): one point per
# configuration, RMSE vs the reference (log y) against median ms/frame
# (log x); the Pareto front as a staircase through the configurations no
# other beats in both; front points carry their label, the others their
# row number in the table. Set by shearbench report: datafile (index 0: ms rmse
# kind front "label" row; index 1: the front by time), plottitle, nkinds,
# kindnames (words), zerolevel and zeros (error 0 is drawn at zerolevel),
# the terminal and the output.
set title plottitle noenhanced
set xlabel 'ms/frame (median)'
set ylabel 'RMSE vs reference'
set logscale xy
set format y '%g'
set key outside right top noenhanced
set grid
set autoscale fix
set offsets graph 0.05, graph 0.25, graph 0.12, graph 0.08
if (zeros) { set arrow from graph 0, first zerolevel to graph 1, first zerolevel nohead dashtype 3 linecolor rgb '#aaaaaa' }
plot datafile index 1 using 1:2 with steps dashtype 2 linewidth 1.5 linecolor rgb '#555555' title 'Pareto front', \
     datafile index 0 using ($4 > 0 ? $1 : NaN):2 with points pointtype 6 pointsize 2.4 linewidth 1.5 linecolor rgb '#555555' notitle, \
     for [k=0:nkinds-1] datafile index 0 using ($3 == k ? $1 : NaN):2 with points pointtype 7 pointsize 1.2 title word(kindnames, k + 1), \
     datafile index 0 using 1:2:($4 > 0 ? stringcolumn(5) : '') with labels font ',8' left offset char 0.8, char 0.5 noenhanced notitle, \
     datafile index 0 using 1:2:($4 > 0 ? '' : sprintf('%d', int($6))) with labels font ',7' textcolor rgb '#777777' right offset char -0.6, char -0.6 notitle
