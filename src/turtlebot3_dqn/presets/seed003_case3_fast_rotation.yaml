# Seed 003 wander fixes: case 3 with the rotations at 1.5 rad/s instead of Table 4.1's 0.3. At 0.3 rad/s turning away
# from a wall (90 degrees) takes 26 steps of -0.25, and the +0.5 of driving on after it is 0.8^26 = 0.003 away at
# Table 4.3's discount: turning away and dithering in place are worth the same (-1.25), so the greedy policy stops or
# dithers beside the first obstacle (tools/wander_probe.py). At 1.5 rad/s the turn takes 5 steps, inside the
# discount's horizon. 1.5 rad/s is under the Waffle Pi's 1.82 rad/s (Table 3.1) and is the reference's fastest turn.
extends: seed003_case3
description: "seed 003 case 3, rotations at +-1.5 rad/s (Table 4.1: 0.3)"
actions:
  - [0.26, 0.0]          # forward
  - [0.1, 0.1]           # left turn
  - [0.1, -0.1]          # right turn
  - [0.0, 1.5]           # rotate left
  - [0.0, -1.5]          # rotate right
  - [0.0, 0.0]           # stop
