shearbench: commit f58fdf172131, gcc 12.2.0, -O2 -march=native; build b5ce846310f3
