# stage_2_tuned: stage_2 with the fields a search chose (2026-12-21, spec src/tb3_studies/tune/stage_2.yaml), found by
#   python -m tb3_studies.tune src/tb3_studies/tune/stage_2.yaml
# The candidates stage_2_ros2 (dqn) as they are, and 5 points drawn at random (Ray Tune's BasicVariantGenerator, seed
# 0) over the algorithms d2qn, d3qn and learning.optimizer.lr, learning.discount, learning.batch_size, network.hidden,
# learning.epsilon.decay, learning.target.copy_every_episodes; each trained with 3 seeds (seeds 0-2) under ASHA (grace
# 100, reduction factor 3, up to episode 400), reported every 100 episodes as the IQM over its seeds of the validation
# success of each seed's chosen checkpoint; the best 2 re-run with 5 fresh seeds (seeds 3-7) to episode 400.
# Winner: d2qn, validation success IQM 100.0 % (seed 3 97.5 %, seed 4 100.0 %, seed 5 100.0 %, seed 6 100.0 %, seed 7
# 100.0 %; 40 goals of the stage_2 respawn sampler, seed 1; the test goals were never used to choose). Train it with
# --algo d2qn (the search trained with train_multi's fast update, the confirmation with train.py's).
# Confirm it with 10 fresh seeds (seeds 8-17) on the test goals:
#   python -m tb3_studies.sweep training/tune/stage_2/confirm.yaml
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
