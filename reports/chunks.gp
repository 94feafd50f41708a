# Chunk tuning curve (section 4.4 of the paper): chunk size against median
# ms/frame, the p25-p75 spread of the per-frame times as error bars.
# Set by shearbench report: datafile (columns chunk median p25 p75 chosen
# model fastest, 0/1 flags), plottitle, xname, nchosen, nmodel,
# chosenname, xmin, xmax, the terminal and the output.
set title plottitle noenhanced
set xlabel xname noenhanced
set ylabel 'ms/frame (median, p25-p75)'
set logscale x 2
set xrange [xmin / 1.6 : xmax * 1.6]
set xtics 2
set yrange [0:*]
set key top center noenhanced
set grid
plot datafile using 1:2:3:4 with yerrorlines pointtype 7 pointsize 1.2 linewidth 2 linecolor rgb '#1f77b4' title 'median, p25-p75', \
     datafile using 1:($7 > 0 ? $2 : NaN) with points pointtype 9 pointsize 2.2 linecolor rgb '#2ca02c' title 'fastest', \
     datafile using 1:($6 > 0 ? $2 : NaN) with points pointtype 12 pointsize 3.2 linewidth 2 linecolor rgb '#ff7f0e' title (nmodel ? 'model default' : ''), \
     datafile using 1:($5 > 0 ? $2 : NaN) with points pointtype 6 pointsize 4 linewidth 3 linecolor rgb '#d62728' title (nchosen ? chosenname : ''), \
     datafile using 1:($5 > 0 ? $4 : NaN):(sprintf('%d', int($1))) with labels offset 0,1.2 textcolor rgb '#d62728' notitle
