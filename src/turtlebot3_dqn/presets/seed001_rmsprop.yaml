# Seed 001 ("Autonomous Navigation of Robots: Optimization with DQN"): the 13-value state (11 beams, distance,
# angle), the actions of Table 1, R = R_d * R_theta with +200 / -100 (Eq. 9-18), Table 2's hyper-parameters
# (the ROBOTIS values) and RMSprop. Scenario S1 (the empty stage-1 arena). Open choices: presets/README.md.
extends: stage_1
description: "seed 001: 13 values (11 beams, distance, angle), R_d * R_theta, +200 / -100, RMSprop"
stage: null
lidar: {beams: 11}
state: {extras: [distance, heading]}
actions:           # Table 1 as printed: 0 = -1.5 rad/s ... 4 = +1.5 rad/s (ROS: negative turns right)
  - [0.15, -1.5]
  - [0.15, -0.75]
  - [0.15, 0.0]
  - [0.15, 0.75]
  - [0.15, 1.5]
reward:
  name: seed001
  goal: 200.0
  collision: -100.0
  distance_term: paper   # R_d = 2^(Da / Dc), Da = distance of the goal from the world origin
network: {hidden: [64, 64], activation: relu, dropout: 0.2}
learning:
  optimizer: {name: rmsprop, lr: 0.00025, alpha: 0.9, eps: 1.0e-6}
