# Seed 001 with plain SGD (Keras default: no momentum) at Table 2's learning rate.
extends: seed001_rmsprop
description: "seed 001: 13 values, R_d * R_theta, +200 / -100, SGD"
learning:
  optimizer: {name: sgd, lr: 0.00025, momentum: 0.0}
