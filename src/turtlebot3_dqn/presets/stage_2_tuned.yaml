# stage_2_tuned: stage 2 (four static cylinders) with the learning fields a Ray Tune search chose on validation goals
# (2026-12-21). The search's report, its output file and the confirmation: docs/experiments/stage_2_search/ (the
# output file there is this preset's fields, as written).
#   search:  python -m tb3_studies.tune src/tb3_studies/tune/stage_2.yaml
#   confirm: python -m tb3_studies.sweep docs/experiments/stage_2_search/confirm/confirm_fast.yaml: 10 fresh seeds
#            (8-17) x 400 episodes per algorithm, fast, each checkpoint chosen on 40 validation goals (stage 2's
#            respawn sampler, seed 1); goals.txt is the test, never used to choose.
# D2QN (the search's winner, tied with a D3QN point at 100 % and chosen by the rule's last key, the label):
#   goals.txt 100.0 % [98.8, 100.0], 9 of 10 seeds at 95 % (seed 12: 94.9 %), each goal from the spawn point;
#   chained (each goal from where the last one ended) 98.5 % [94.3, 99.8], 8 of 10 seeds.
# D3QN on the same fields: goals.txt 100.0 % [99.5, 100.0], 10 of 10 seeds; chained 99.0 % [97.5, 100.0], 10 of 10.
#   (IQM over seeds, 95 % stratified bootstrap.)
# Train: python -m turtlebot3_dqn.train --preset stage_2_tuned --algo d2qn --episodes 400 --fast
# The reward, robot, sensor, actions, world, goals and episode rules are stage 2's.
extends: stage_2
description: stage_2 with the fields a search chose (train with --algo d2qn)
learning:
  optimizer: {lr: 0.00010082375568294876}
  discount: 0.9885831924464407
  batch_size: 128
  epsilon: {decay: 0.9874041425893091}
  target: {copy_every_episodes: 1}
network:
  hidden: [128, 128]
