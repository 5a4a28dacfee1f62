# Stage 4 with its training goals drawn from the whole free space of the plaza (goals.sampler: free; tasks/goals.py
# FreeGoals: 0.3 m from every shape, >= 0.5 m from the spawn, >= 1 m from the last goal) instead of the reference's
# 13 points. The base of stage 4's search (src/tb3_studies/tune/stage_4.yaml): trained on 13 points, the reference
# presets reach 50-80 % on goals they never saw; a search that validates on the respawn sampler's goals would pick
# for those 13 points too. Not a reference preset: the test goals stay goals_stage_4.txt; report goals_stage_4_free.txt
# beside them (drawn from the same free space with seed 0; the validation goals are the sampler's with seed 1).
extends: stage_4
description: "stage 4 (plaza, walls, moving cylinders) with training goals anywhere in its free space"
goals: {sampler: free}
