# Seed 004's comparison in its own complex world (worlds/seed004_complex.yaml: a 6 x 6 m room of furniture boxes
# and one moving box): the dueling network (Table I, Q = V + A) against the standard DQN (Table II), both with the
# plain DQN target, ten training seeds each (the first run, of 3 seeds, is committed in
# docs/experiments/), 500 episodes; the test goals are goals_seed004_complex.txt, each driven from the spawn point.
# Not `fast: true`: the committed 10-seed run (docs/experiments/) trained without it, when the fast path had no
# hidden layers in the dueling heads; a run with it needs its own work folder (--work).
# Run: make experiment NAME=seed004_complex_dueling_vs_dqn
name: seed004_complex_dueling_vs_dqn
paper: "Deep Reinforcement Learning Based Mobile Robot Navigation in Unknown Indoor Environments"
claim: "the dueling DQN gives more successful results than the standard DQN"
claim_best: dueling
paper_numbers: "none: the direction only, from the reward and average-Q curves of Figs. 6-9"
episodes: 500
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
configs:
  - {label: dueling, preset: seed004_complex, algorithm: dueling_dqn}
  - {label: dqn, preset: seed004_complex, algorithm: dqn}
