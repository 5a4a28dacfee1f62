# Seed 003, reward case 3 (Table 5.3, captioned "case 2" in the report): case 2's action rewards plus the
# exploration term: 40 points drawn per episode in the free space, +10 each, paid once within 0.3 m.
extends: seed003_case2
description: "seed 003 case 3: case 2 + 40 exploration points per episode at +10 (within 0.3 m)"
reward:
  exploration_points: 40
  exploration_reward: 10.0
  exploration_radius: 0.3
