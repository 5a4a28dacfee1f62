# Seed 004 in its own simple world (worlds/seed004_simple.yaml: a 5 x 5 m room, 8 boxes on a ring, the robot in the
# middle): the seed004 task, with training goals drawn from that world's list and its own test goals.
extends: seed004
description: "seed 004 in its simple world (8 boxes); goals of that world"
world: seed004_simple
goals: {sampler: list, train_file: goals_seed004_simple_train.txt, test_file: goals_seed004_simple.txt}
