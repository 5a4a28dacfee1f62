# Seed 003 wander fixes: the fast rotations (seed003_case3_fast_rotation) with discount 0.99 instead of 0.8, whose
# return looks about 100 steps ahead instead of 5 (seed003_case3_gamma099 alone did not make the robot wander).
extends: seed003_case3_fast_rotation
description: "seed 003 case 3, rotations at +-1.5 rad/s and discount 0.99"
learning:
  discount: 0.99
