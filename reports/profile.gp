# Per-row profile and its cumulative curve with the partition boundaries
# (the paper's Figures 10, 11), from a --dump-profile CSV turned into
# columns: row cost cumulative thread. Set by shearbench report: datafile,
# bounds (space-separated rows where a new thread's range starts),
# plottitle, the terminal and the output.
set title plottitle
set xlabel 'intermediate image row'
set ylabel 'work units per row'
set y2label 'cumulative work units'
set ytics nomirror
set y2tics
set key top left
set grid
do for [i=1:words(bounds)] {
    set arrow from word(bounds, i) + 0, graph 0 to word(bounds, i) + 0, graph 1 nohead dashtype 2 linecolor rgb '#cc0000'
}
plot datafile using 1:2 with impulses linecolor rgb '#3366aa' title 'profile', \
     datafile using 1:3 axes x1y2 with lines linewidth 2 linecolor rgb '#000000' title 'cumulative', \
     NaN with lines dashtype 2 linecolor rgb '#cc0000' title 'partition boundaries'
