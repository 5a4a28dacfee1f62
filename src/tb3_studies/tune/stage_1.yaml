# Stage 1 (the empty arena): the search for stage_1_tuned, a preset whose training solves the stage for 10 of 10
# seeds. 6 points (d2qn or d3qn, and six preset fields) x 3 seeds under ASHA (rungs at episodes 100 and 300), the
# best 2 re-run with 5 fresh seeds to episode 300 and chosen by the IQM of validation success; the winner is written
# as OUT/stage_1_tuned.yaml with OUT/confirm.yaml, its sweep of 10 fresh seeds on the test goals (goals.txt).
# Cost, 6,000 s of one core = 0.83 h on 2 cores: screen 6 points x 3 seeds x 166.7 episodes (ASHA's expectation:
# 100 + 200 / 3) = 3,000 seed-episodes; re-run 2 x 5 x 300 = 3,000; 6,000 x 0.85 s per episode = 5,100 s; 60
# validations (40 goals) x 15 s = 900 s. 0.85 s per episode = 450 steps (415 measured over the first 100 episodes,
# later ones run to the 501-step cap) / 530 env steps/s, measured: train_multi, 3 seeds in one process on one core,
# 100 episodes, 2026-12-21, the 2-core machine at load 7; a validation took 5-27 s. The four specs: 0.83 + 0.65 +
# 1.2 + 0.77 = 3.5 h, about 4 h with the processes' starts. The confirmation (10 x 300 episodes of train.py): ~0.8 h.
# Run: python -m tb3_studies.tune src/tb3_studies/tune/stage_1.yaml (--smoke first: a pipeline check of minutes)
# Points: the candidate stage_1_ros2 (the ROS 2 branch's agent and reward, with its DQN, as it is) and 5 drawn
# ones: the 6 the arithmetic counts. Measured beside the test suite and a CPU hog (load 5.3, 2026-12-21,
# train_multi, 3 seeds, 80 episodes of stage 1): stage_1_ros2 ran 455 env steps per CPU-second against
# stage_1's 1,890 (4.2x slower a step: 512-256-128, batch 128), but its episodes averaged 88 steps against
# 396 (a goal ends its episode), so an episode cost the same (0.19 against 0.21 s of CPU); if its episodes
# grow to the drawn points' length, the candidate costs up to 4x a drawn point.
preset: stage_1
algorithms: [d2qn, d3qn]
space:
  learning.optimizer.lr: {loguniform: [1.0e-4, 2.0e-3]}   # the reference: 2.5e-4
  learning.discount: {uniform: [0.95, 0.995]}             # 0.99
  learning.batch_size: {choice: [64, 128]}                # 64
  network.hidden: {choice: [[64, 64], [128, 128]]}        # [64, 64]; [256, 256] trained 3x slower per step
  learning.epsilon.decay: {uniform: [0.97, 0.99]}         # 0.99: epsilon at its floor 0.05 by episode 98-298
  learning.target.copy_every_episodes: {choice: [1, 2, 4]}  # 1
samples: 5
candidates: [{preset: stage_1_ros2, algorithm: dqn}]   # ROBOTIS' ROS 2 branch's agent and reward, as it is
searcher: random
search_seed: 0
asha: {max_episodes: 300, grace_period: 100, reduction_factor: 3, report_every: 100}
seeds: {screen: 3, rerun: 5, confirm: 10}
validation_goals: 40
out: training/tune/stage_1
