# Seed 003, reward case 3 (case 2 + the exploration points) with the wandering settings of seed003_case1_wander;
# the same task as seed003_case3_fast_rotation_gamma099, named beside the other two cases.
extends: seed003_case2_wander
description: "seed 003 case 3, wandering settings: rotations at +-1.5 rad/s, discount 0.99"
reward:
  exploration_points: 40
  exploration_reward: 10.0
  exploration_radius: 0.3
