shearbench: commit 847164b50c03, gcc 12.2.0, -O2 -march=native; build ce8f89164119
