# Seed 004 with the mean-subtracted dueling head (Wang et al.; seed 000 Eq. 10) instead of Eq. 5's V + A.
extends: seed004
description: "seed 004 with Q = V + A - mean(A)"
network:
  dueling: {aggregation: mean}
