# Stage 4 (the plaza, inner walls, two moving cylinders): the search for stage_4_tuned, a preset whose training
# solves the stage for 10 of 10 seeds. 6 points (d2qn or d3qn, and six preset fields) x 3 seeds under ASHA (rungs at
# episodes 100 and 300, the last at 500), the best 2 re-run with 5 fresh seeds to episode 500 and chosen by the IQM
# of validation success; the winner is written as OUT/stage_4_tuned.yaml with OUT/confirm.yaml, its sweep of 10 fresh
# seeds on the test goals (goals_stage_4.txt).
# Goals: the base is stage_4_free, stage 4 with its training goals drawn anywhere in the free space (goals.sampler
# free) instead of the reference's 13 points, so the search validates on 40 free-space draws (seed 1). The winner is
# still named stage_4_tuned (`tuned:`). goals_stage_4_free.txt (99 free-space points, seed 0) and goals_stage_4.txt
# stay tests the search never sees. The cost below was measured with the 13-point list; free-space goals can be
# farther apart, so the episodes may be longer.
# Cost, 5,544 s of one core = 0.77 h on 2 cores: screen 6 points x 3 seeds x 188.9 episodes (ASHA's expectation:
# 100 + 200 / 3 + 200 / 9) = 3,400 seed-episodes; re-run 2 x 5 x 500 = 5,000; 8,400 x 0.51 s per episode = 4,284 s;
# 84 validations (40 goals) x 15 s = 1,260 s. 0.51 s per episode = 200 steps (132 measured over the first 100
# episodes) / 393 env steps/s, measured: train_multi, 3 seeds in one process on one core, 100 episodes, 2026-12-21,
# the 2-core machine at load 7; a validation took 5-27 s. The confirmation (10 x 500 episodes of train.py): ~0.8 h.
# Run: python -m tb3_studies.tune src/tb3_studies/tune/stage_4.yaml
# Points: the candidate stage_4_ros2 (the ROS 2 branch's agent and reward, with its DQN, as it is) and 5 drawn
# ones: the 6 the arithmetic counts. Measured beside the test suite and a CPU hog (load 5.3, 2026-12-21,
# train_multi, 3 seeds, 80 episodes of stage 1): stage_1_ros2 ran 455 env steps per CPU-second against
# stage_1's 1,890 (4.2x slower a step: 512-256-128, batch 128), but its episodes averaged 88 steps against
# 396 (a goal ends its episode), so an episode cost the same (0.19 against 0.21 s of CPU); if its episodes
# grow to the drawn points' length, the candidate costs up to 4x a drawn point.
preset: stage_4_free
tuned: stage_4_tuned
algorithms: [d2qn, d3qn]
space:
  learning.optimizer.lr: {loguniform: [1.0e-4, 2.0e-3]}   # the reference: 2.5e-4
  learning.discount: {uniform: [0.95, 0.995]}             # 0.99
  learning.batch_size: {choice: [64, 128]}                # 64
  network.hidden: {choice: [[64, 64], [128, 128]]}        # [64, 64]
  learning.epsilon.decay: {uniform: [0.98, 0.994]}        # 0.99: epsilon at its floor 0.05 by episode 148-498
  learning.target.copy_every_episodes: {choice: [1, 2, 4]}  # 1
samples: 5
candidates: [{preset: stage_4_ros2, algorithm: dqn}]   # ROBOTIS' ROS 2 branch's agent and reward, as it is
searcher: random
search_seed: 0
asha: {max_episodes: 500, grace_period: 100, reduction_factor: 3, report_every: 100}
seeds: {screen: 3, rerun: 5, confirm: 10}
validation_goals: 40
extra_test_goals: [goals_stage_4_free.txt]   # the confirmation also tests there
out: training/tune/stage_4
