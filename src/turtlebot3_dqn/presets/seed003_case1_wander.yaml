# Seed 003, reward case 1 with the settings that make the trained robot wander (make experiment
# NAME=seed003_wander_fixes, docs/experiments.md): rotations at +-1.5 rad/s instead of Table 4.1's 0.3 (a 90-degree
# turn away from a wall in 5 steps instead of 26) and the discount 0.99 instead of Table 4.3's 0.8 (a return that
# looks about 100 steps ahead instead of 5). Either alone left every seed stopped or dithering beside the first
# obstacle; together they made 2 of 5 seeds of case 3 cover 36-40 % of wander_test. Everything else as case 1.
extends: seed003_case1
description: "seed 003 case 1, wandering settings: rotations at +-1.5 rad/s, discount 0.99"
actions:
  - [0.26, 0.0]          # forward
  - [0.1, 0.1]           # left turn
  - [0.1, -0.1]          # right turn
  - [0.0, 1.5]           # rotate left
  - [0.0, -1.5]          # rotate right
  - [0.0, 0.0]           # stop
learning:
  discount: 0.99
