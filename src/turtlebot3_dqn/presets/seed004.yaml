# Seed 004 ("Deep Reinforcement Learning Based Mobile Robot Navigation in Unknown Indoor Environments"): 39 values
# (37 ranges, distance, angle), 7 actions from {0.2, 0.4} m/s x 5 rates, +2 / -1.5 / v cos(theta) - 0.01 (Eq. 6),
# goal and collision end the episode, 5000 steps; Table II DQN (128-128) and Table I dueling (shared 128, heads
# 64 -> 1 and 64 -> 7, Q = V + A as in Eq. 5); epsilon 1 / 0.99 / 0.01 (Table III). Until seed 004's own worlds
# exist it runs in the stage-4 plaza. Open choices: presets/README.md.
extends: stage_1
description: "seed 004: 39 values, 7 actions, +2 / -1.5 / v cos(theta) - 0.01, Tables I-III (dueling: V + A)"
stage: null
world: stage_4
lidar: {beams: 37}
state: {extras: [distance, heading]}
actions:           # sharp turns slow, gentle turns and straight fast (the mapping the paper leaves open)
  - [0.2, 0.7853981633974483]    # pi/4
  - [0.2, 0.39269908169744814]   # pi/8
  - [0.4, 0.39269908169744814]
  - [0.4, 0.0]
  - [0.4, -0.39269908169744814]
  - [0.2, -0.39269908169744814]
  - [0.2, -0.7853981633974483]
reward:
  name: seed004
  goal: 2.0
  collision: -1.5
  step_cost: 0.01
termination: {max_steps: 5000, goal_ends_episode: true}
goals: {sampler: list, test_file: goals_stage_4.txt}
network:
  hidden: [128, 128]     # Table II (dqn, d2qn)
  activation: relu
  dropout: 0.0
  dueling: {trunk: [128], value: [64], advantage: [64], aggregation: sum}   # Table I (d3qn, dueling_dqn)
learning:
  epsilon: {start: 1.0, decay: 0.99, min: 0.01}
  batch_size: 64
  memory_size: 1000000
