shearbench: commit 7a6ef54e213b, gcc 12.2.0, -O2 -march=native; build b9d6e12e7756
