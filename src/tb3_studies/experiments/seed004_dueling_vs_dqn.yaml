# Seed 004's comparison in the stage-4 plaza (walls and two moving obstacles): the dueling network (Table I,
# Q = V + A) against the standard DQN (Table II), both with the plain DQN target, ten training seeds each (the first
# run, of 3 seeds, is committed in docs/experiments/). 1000 episodes, a fixed budget twice the first
# run's: at 500 its curves were still rising (90 % of their rise at episodes 413-500; epsilon reaches its 0.01
# floor at episode 459). Seed 004's own worlds: seed004_simple_dueling_vs_dqn, seed004_complex_dueling_vs_dqn.
# `fast: true` (train.py --fast: the same rule, other bits; Table I's one hidden layer per head has had a fast
# path since 2026-12-21): 20 trials of up to 1000 episodes, two at a time.
# Run: make experiment NAME=seed004_dueling_vs_dqn
name: seed004_dueling_vs_dqn
paper: "Deep Reinforcement Learning Based Mobile Robot Navigation in Unknown Indoor Environments"
claim: "the dueling DQN gives more successful results than the standard DQN"
claim_best: dueling
paper_numbers: "none: the direction only, from the reward and average-Q curves of Figs. 6-9"
episodes: 1000
fast: true
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
configs:
  - {label: dueling, preset: seed004, algorithm: dueling_dqn}
  - {label: dqn, preset: seed004, algorithm: dqn}
