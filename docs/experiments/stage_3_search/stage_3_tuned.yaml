# stage_3_tuned: stage_3 with the fields a search chose (2026-12-21, spec src/tb3_studies/tune/stage_3.yaml), found by
#   python -m tb3_studies.tune src/tb3_studies/tune/stage_3.yaml
# The candidates stage_3_ros2 (dqn) as they are, and 5 points drawn at random (Ray Tune's BasicVariantGenerator, seed
# 0) over the algorithms d2qn, d3qn and learning.optimizer.lr, learning.discount, learning.batch_size, network.hidden,
# learning.epsilon.decay, learning.target.copy_every_episodes; each trained with 3 seeds (seeds 0-2) under ASHA (grace
# 100, reduction factor 3, up to episode 600), reported every 100 episodes as the IQM over its seeds of the validation
# success of each seed's chosen checkpoint; the best 2 re-run with 5 fresh seeds (seeds 3-7) to episode 600.
# Winner: d3qn, validation success IQM 95.0 % (seed 3 100.0 %, seed 4 100.0 %, seed 5 92.5 %, seed 6 92.5 %, seed 7
# 82.5 %; 40 goals of the stage_3 respawn sampler, seed 1; the test goals were never used to choose). Train it with
# --algo d3qn (the search trained with train_multi's fast update, the confirmation with train.py's).
# Confirm it with 10 fresh seeds (seeds 8-17) on the test goals:
#   python -m tb3_studies.sweep training/tune/stage_3/confirm.yaml
extends: stage_3
description: stage_3 with the fields a search chose (train with --algo d3qn)
learning:
  optimizer: {lr: 0.001327460691192436}
  discount: 0.9743657549112091
  batch_size: 64
  epsilon: {decay: 0.9863403083179648}
  target: {copy_every_episodes: 1}
network:
  hidden: [64, 64]
