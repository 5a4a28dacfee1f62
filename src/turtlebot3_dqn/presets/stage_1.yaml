# Reference stage 1 (ROBOTIS turtlebot3_machine_learning, environment_stage_1.py + turtlebot3_dqn_stage_1):
# empty 4 x 4 m arena, 24 beams + heading + distance, 5 actions at 0.15 m/s, goal +200 / collision -200.
# Every other reference preset extends this one and names only what differs.
description: "reference stage 1: empty arena"
stage: 1
robot: burger
world: stage_1
lidar: {beams: 24}
state:
  kind: beams
  clip: 3.5
  extras: [heading, distance]
# (v m/s, w rad/s) by action index; action 0 = +1.5 rad/s, the hardest left (CCW) turn, as in the reference code
actions:
  - [0.15, 1.5]
  - [0.15, 0.75]
  - [0.15, 0.0]
  - [0.15, -0.75]
  - [0.15, -1.5]
reward:
  name: reference          # round(5 * yaw triangle, 2) * 2^(d / d0) (+ proximity penalty), see rewards.py
  goal: 200.0
  collision: -200.0
  yaw_scale: 5.0
  proximity_penalty: 0.0
  proximity_range: 0.5
termination:
  collision_range: 0.13    # 0 < min(scan) < 0.13
  goal_range: 0.2          # rounded distance < 0.2
  max_steps: 501           # the reference's `t >= 500` after the 0-based step t: 501 steps
  goal_ends_episode: false # a new goal is spawned and the episode goes on
goals:
  sampler: grid
  first: [0.6, 0.0]
  test_file: goals.txt
network:
  hidden: [64, 64]
  activation: relu
  dropout: 0.2
  dueling: {trunk: null, value: [], advantage: [], aggregation: mean}
learning:
  optimizer: {name: rmsprop, lr: 0.00025, alpha: 0.9, eps: 1.0e-6}
  discount: 0.99
  epsilon: {start: 1.0, decay: 0.99, min: 0.05}
  batch_size: 64
  train_start: 64
  memory_size: 1000000
  target: {online_until_step: 2000, copy_every_episodes: 1}
  extra_terminal_rows: false
