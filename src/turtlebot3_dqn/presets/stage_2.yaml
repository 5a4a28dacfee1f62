# Reference stage 2: four fixed cylinders; the state adds obstacle_min_range and the index of the nearest beam.
extends: stage_1
description: "reference stage 2: four static cylinders"
stage: 2
world: stage_2
state: {extras: [heading, distance, obstacle_min_range, obstacle_angle]}
reward: {collision: -150.0}
termination: {max_steps: 502}  # stage 2's node tests `t > 500`: one step more
