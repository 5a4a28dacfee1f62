# Seed 002, env 2: more walls and moving obstacles (the stage-4 plaza), its goal list and test goals.
extends: seed002_env1
description: "seed 002 env 2: as env 1 in the plaza with walls and two moving obstacles"
world: stage_4
goals: {sampler: list, test_file: goals_stage_4.txt}
