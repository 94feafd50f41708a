# Stacked miss-type bars (the paper's Figures 7, 8, 16, 17), one bar per
# variant x P (or x line size); upgrades are stacked on top but are not
# misses. Set by shearbench report: datafile (a header row with the column
# titles, then one row per bar), ncols, plottitle, ylab, the terminal and
# the output.
set title plottitle noenhanced
set ylabel ylab
set style data histograms
set style histogram rowstacked
set style fill solid 0.8 border -1
set boxwidth 0.7
set key outside right top noenhanced
set xtics rotate by -30 noenhanced
set yrange [0:*]
plot for [c=2:ncols] datafile using c:xtic(1) title columnheader(c)
