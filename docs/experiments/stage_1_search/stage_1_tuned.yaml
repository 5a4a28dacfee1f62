# stage_1_tuned: stage_1 with the fields a search chose (2026-12-21, spec src/tb3_studies/tune/stage_1.yaml), found by
#   python -m tb3_studies.tune src/tb3_studies/tune/stage_1.yaml
# The candidates stage_1_ros2 (dqn) as they are, and 5 points drawn at random (Ray Tune's BasicVariantGenerator, seed
# 0) over the algorithms d2qn, d3qn and learning.optimizer.lr, learning.discount, learning.batch_size, network.hidden,
# learning.epsilon.decay, learning.target.copy_every_episodes; each trained with 3 seeds (seeds 0-2) under ASHA (grace
# 100, reduction factor 3, up to episode 300), reported every 100 episodes as the IQM over its seeds of the validation
# success of each seed's chosen checkpoint; the best 2 re-run with 5 fresh seeds (seeds 3-7) to episode 300.
# Winner: d2qn, validation success IQM 100.0 % (seed 3 100.0 %, seed 4 100.0 %, seed 5 100.0 %, seed 6 100.0 %, seed 7
# 100.0 %; 40 goals of the stage_1 respawn sampler, seed 1; the test goals were never used to choose). Train it with
# --algo d2qn (the search trained with train_multi's fast update, the confirmation with train.py's).
# Confirm it with 10 fresh seeds (seeds 8-17) on the test goals:
#   python -m tb3_studies.sweep training/tune/stage_1/confirm.yaml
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
