# Seed 003 ("Autonomous Wandering of Mobile Robot using Deep Q Learning"), reward case 1 (Table 5.1): a wander task
# (no goal) for a Waffle Pi; state = the minimum of each of 8 sectors of 45 degrees of a 360-beam LDS (+inf reads as
# 6 m, Table 4.2); 6 actions (Table 4.1); reward r_a + r_l + r_e + r_c (Eq. 4.9-4.13) with r_a 0.5 for every action;
# collision at 0.2 m; 8-32-32-6 ELU, Adam 1e-3, gamma 0.8, batch 64, replay 20000, target copy every 10 episodes,
# epsilon 1 x 0.998 per episode down to 0.3 (Table 4.3). Trained in a seeded random room of boxes and cylinders,
# tested in an unseen hexagonal arena. Open choices: presets/README.md.
extends: stage_1
description: "seed 003 case 1: wander, 8 sector minima, 6 actions, r_a 0.5 for all actions"
stage: null
objective: wander
robot: waffle_pi
world: wander_train
lidar: {beams: 360}
state: {kind: sectors, sectors: 8, clip: 6.0, extras: []}
actions:                 # (v m/s, w rad/s); Table 4.1's 0.3 m/s forward capped at the Waffle Pi's 0.26 m/s
  - [0.26, 0.0]          # forward
  - [0.1, 0.1]           # left turn
  - [0.1, -0.1]          # right turn
  - [0.0, 0.3]           # rotate left
  - [0.0, -0.3]          # rotate right
  - [0.0, 0.0]           # stop
reward:
  name: seed003
  collision: -100.0
  action_rewards: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  laser_scale: 0.127
  laser_offset: -0.0345
  exploration_points: 0
termination:
  collision_range: 0.2   # Table 4.2 "Minimum range to consider collision"
  max_steps: 500         # not given: 100 s of sim time at 5 scans/s
network:
  hidden: [32, 32]
  activation: elu
  dropout: 0.0
learning:
  optimizer: {name: adam, lr: 0.001, betas: [0.9, 0.999], eps: 1.0e-7}
  discount: 0.8
  epsilon: {start: 1.0, decay: 0.998, min: 0.3}
  batch_size: 64
  train_start: 64
  memory_size: 20000
  target: {online_until_step: 0, copy_every_episodes: 10}
