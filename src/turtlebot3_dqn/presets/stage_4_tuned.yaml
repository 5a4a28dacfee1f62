# stage_4_tuned: stage 4 with training goals drawn from the whole free space (stage_4_free) and the learning fields a
# Ray Tune search chose on validation goals (2026-12-21). The search's report, its output file and both
# confirmations: docs/experiments/stage_4_search/ (the output file there is this preset's fields, as written).
#   search:  python -m tb3_studies.tune src/tb3_studies/tune/stage_4.yaml
#   confirm: python -m tb3_studies.sweep docs/experiments/stage_4_search/confirm_d3qn/confirm_d3qn_fast.yaml (and
#            confirm_d2qn/confirm_d2qn_fast.yaml): 10 fresh seeds (8-17) x 500 episodes, fast, each checkpoint
#            chosen on 40 validation goals (the free sampler, seed 1); goals_stage_4.txt and
#            goals_stage_4_free.txt are tests, never used to choose.
# D3QN (the search's winner): goals_stage_4.txt 100.0 % [100.0, 100.0], 10 of 10 seeds at 95 %;
#   goals_stage_4_free.txt 96.5 % [95.3, 97.5] (IQM over seeds, 95 % stratified bootstrap).
# D2QN on the same fields: goals_stage_4.txt 100.0 % [90.9, 100.0], 8 of 10 seeds at 95 % (seeds 8 and 9: 79.8 %
#   and 81.8 %); goals_stage_4_free.txt 94.3 % [88.6, 96.5].
# Those tests drive each goal from the spawn point. Chained (each goal from where the last one ended, the
#   reference's protocol): D3QN 86.4 % [83.5, 88.2], D2QN 82.2 % [80.8, 83.3], no seed at 95 %; most collisions are
#   with a moving cylinder (docs/experiments/stage_4_search/README.md).
# Train: python -m turtlebot3_dqn.train --preset stage_4_tuned --algo d3qn --episodes 500 --fast
# The reward, robot, sensor, actions, world and episode rules are stage 4's.
extends: stage_4_free
description: stage_4_free with the fields a search chose (train with --algo d3qn)
learning:
  optimizer: {lr: 0.0006155329991455287}
  discount: 0.98282734524428
  batch_size: 128
  epsilon: {decay: 0.9930910139330288}
  target: {copy_every_episodes: 2}
network:
  hidden: [128, 128]
