# Seed 003, reward case 2 (Table 5.2's action rewards) with the wandering settings of seed003_case1_wander.
extends: seed003_case1_wander
description: "seed 003 case 2, wandering settings: rotations at +-1.5 rad/s, discount 0.99"
reward:
  action_rewards: [0.5, 0.25, 0.25, -0.25, -0.25, -0.5]
