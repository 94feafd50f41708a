shearbench: commit a8f1c9e6e7b7, gcc 12.2.0, -O2 -march=native; build a396fb2079ca
