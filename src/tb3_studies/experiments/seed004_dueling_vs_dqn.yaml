# Seed 004's comparison: the dueling network (Table I, Q = V + A) against the standard DQN (Table II), both with the
# plain DQN target, three training seeds each. Seed 004's own worlds do not exist yet: this runs in the stage-4
# plaza (walls and two moving obstacles). 500 episodes: epsilon reaches its 0.01 floor at episode 459.
# Run: make experiment NAME=seed004_dueling_vs_dqn
name: seed004_dueling_vs_dqn
paper: "Deep Reinforcement Learning Based Mobile Robot Navigation in Unknown Indoor Environments"
claim: "the dueling DQN gives more successful results than the standard DQN"
claim_best: dueling
paper_numbers: "none: the direction only, from the reward and average-Q curves of Figs. 6-9"
episodes: 500
seeds: [0, 1, 2]
configs:
  - {label: dueling, preset: seed004, algorithm: dueling_dqn}
  - {label: dqn, preset: seed004, algorithm: dqn}
