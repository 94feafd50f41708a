# Stacked breakdown bars (the paper's Figures 5, 14): cumulative seconds
# summed over threads, one bar per variant x P. Set by shearbench report:
# datafile (a header row with the column titles, then one row per bar),
# ncols (columns including the label), plottitle, the terminal and output.
set title plottitle
set ylabel 'seconds, summed over threads'
set style data histograms
set style histogram rowstacked
set style fill solid 0.8 border -1
set boxwidth 0.7
set key outside right top
set xtics rotate by -30
set yrange [0:*]
plot for [c=2:ncols] datafile using c:xtic(1) title columnheader(c)
