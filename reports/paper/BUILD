shearbench: commit a796ceadd58f (dirty 341dcda8fb54), gcc 12.2.0, -O2 -march=native; build 4644b202aef5
