# Seed 001 with Adam (Keras defaults: beta 0.9 / 0.999, epsilon 1e-7) at Table 2's learning rate.
extends: seed001_rmsprop
description: "seed 001: 13 values, R_d * R_theta, +200 / -100, Adam"
learning:
  optimizer: {name: adam, lr: 0.00025, betas: [0.9, 0.999], eps: 1.0e-7}
