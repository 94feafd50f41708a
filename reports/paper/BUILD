shearbench: commit 2debb22cce5f, gcc 12.2.0, -O2 -march=native; build 8cc70d81e227
