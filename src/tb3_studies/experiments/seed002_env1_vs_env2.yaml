# Seed 002's comparison of its two environments: env 1 = four fixed obstacles (the stage-2 arena), env 2 = more walls
# and moving obstacles (the stage-4 plaza); the same 26-value task, 26-64-64-5 network, DQN (presets seed002_env1,
# seed002_env2), ten training seeds each, every test goal of each world's own list from the spawn point.
# The claim is about training: per seed the first episode at which the 50-episode moving average of the total episode
# reward turns positive (tb3_studies.reward_onset). A training whose average never does is censored: it counts as the
# episode count, and the report counts such seeds. Lower is better; env 1 needs fewer episodes than env 2 only when the
# 95 % bootstrap interval of the IQM difference excludes 0 and the difference is at least 50 episodes (one window).
# Test-goal success is reported beside it, not judged (the two worlds have different test goals).
# Episodes: the paper gives none. The reference's stage-2 and stage-4 trainings reached their success plateau after
# 631-919 episodes (docs/models.md), and epsilon (0.99 per episode) reaches its 0.05 floor at about episode 300: 1000
# episodes leave room for env 2's average to turn positive after the exploration has ended, so that few seeds are
# censored. Cost on this 2-core machine, two trials at a time: the smoke run trained at 150-220 steps/s per process
# at a load of 8; an episode has at most 501 steps, so a trial takes at most ~55 min (501,000 steps) and the 20
# trials, ten rounds of two, at most ~9 h of wall time; about half that is likely (the smoke's episodes ended in a
# collision after 24-173 steps, and a quieter machine trains faster). Those figures are of train.py's default update;
# the trials train with --fast (fast: true), 2.32x its throughput side by side (docs/speed.md): at most ~4 h.
# Measured 2026-12-21: 30 min (1,137-2,553 env steps/s per trial), nothing else running; docs/experiments.md.
# Run: make experiment NAME=seed002_env1_vs_env2
name: seed002_env1_vs_env2
paper: "Research and Apply Deep Reinforcement Learning Technology to Control Mobile Robot"
claim: "env 2 (more walls and moving obstacles) needs more training than env 1 (four fixed obstacles)"
claim_metric: episodes_to_positive_reward
claim_best: env1
paper_numbers: "none: the direction only (training curves of the two environments)"
episodes: 1000
fast: true
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
configs:
  - {label: env1, preset: seed002_env1, algorithm: dqn}
  - {label: env2, preset: seed002_env2, algorithm: dqn}
