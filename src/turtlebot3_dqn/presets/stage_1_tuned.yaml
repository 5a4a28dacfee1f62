# stage_1_tuned: stage 1 (the empty arena) with the learning fields a Ray Tune search chose on validation goals
# (2026-12-21). The search's report, its output file and the confirmation: docs/experiments/stage_1_search/ (the
# output file there is this preset's fields, as written).
#   search:  python -m tb3_studies.tune src/tb3_studies/tune/stage_1.yaml
#   confirm: python -m tb3_studies.sweep docs/experiments/stage_1_search/confirm/confirm_fast.yaml: 10 fresh seeds
#            (8-17) x 300 episodes per algorithm, fast, each checkpoint chosen on 40 validation goals (stage 1's
#            respawn sampler, seed 1); goals.txt is the test, never used to choose.
# D2QN (the search's winner; four points tied at 100 % of the validation goals and the rule's last key, the label,
#   chose it): goals.txt 100.0 % [100.0, 100.0], 10 of 10 seeds at 95 %, each goal from the spawn point; chained
#   (each goal from where the last one ended) 100.0 % [99.5, 100.0], 10 of 10 seeds.
# D3QN on the same fields: goals.txt 100.0 % [100.0, 100.0] and chained 100.0 % [100.0, 100.0], 10 of 10 seeds.
#   (IQM over seeds, 95 % stratified bootstrap.)
# Train: python -m turtlebot3_dqn.train --preset stage_1_tuned --algo d2qn --episodes 300 --fast
# The reward, robot, sensor, actions, world, goals and episode rules are stage 1's.
extends: stage_1
description: stage_1 with the fields a search chose (train with --algo d2qn)
learning:
  optimizer: {lr: 0.00014510964200795787}
  discount: 0.9801780986612133
  batch_size: 64
  epsilon: {decay: 0.982307702229625}
  target: {copy_every_episodes: 2}
network:
  hidden: [128, 128]
