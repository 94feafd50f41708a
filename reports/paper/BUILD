shearbench: commit 864c57b4e4eb, gcc 12.2.0, -O2 -march=native; build d806945810e4
