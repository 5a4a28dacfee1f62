# Seed 002 ("Research and Apply Deep Reinforcement Learning Technology to Control Mobile Robot"): 26 values
# (24 beams, distance, angle), +100 / -100 / 5 r_d cos(theta) (Eq. 6), 26-64-64-5. Env 1: four fixed obstacles
# (the stage-2 arena). Open choices: presets/README.md.
extends: stage_1
description: "seed 002 env 1: 26 values, +100 / -100 / 5 r_d cos(theta), 26-64-64-5, four fixed obstacles"
stage: null
world: stage_2
state: {extras: [distance, heading]}
actions:
  - [0.15, -1.5]
  - [0.15, -0.75]
  - [0.15, 0.0]
  - [0.15, 0.75]
  - [0.15, 1.5]
reward:
  name: seed002
  goal: 100.0
  collision: -100.0
  yaw_scale: 5.0
termination: {max_steps: 501}
network: {hidden: [64, 64], activation: relu, dropout: 0.0}
