# Reference stage 4: the plaza with inner walls and two moving cylinders; goals from the reference's list.
extends: stage_3
description: "reference stage 4: plaza, walls and two moving cylinders"
stage: 4
world: stage_4
reward: {goal: 1000.0, collision: -500.0, proximity_penalty: -5.0}
goals: {sampler: list, test_file: goals_stage_4.txt}
