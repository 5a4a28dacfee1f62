# Seed 003, reward case 2 (Table 5.2): forward 0.5, turns 0.25, rotations -0.25, stop -0.5; no exploration term.
extends: seed003_case1
description: "seed 003 case 2: wander, r_a 0.5 / 0.25 / -0.25 / -0.5 (forward / turn / rotate / stop)"
reward:
  action_rewards: [0.5, 0.25, 0.25, -0.25, -0.25, -0.5]
