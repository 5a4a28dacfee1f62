# Seed 004 in its own complex world (worlds/seed004_complex.yaml: a 6 x 6 m room, furniture boxes, one moving box):
# the seed004 task, with training goals drawn from that world's list and its own test goals.
extends: seed004
description: "seed 004 in its complex world (furniture, a moving box); goals of that world"
world: seed004_complex
goals: {sampler: list, train_file: goals_seed004_complex_train.txt, test_file: goals_seed004_complex.txt}
