# A two-minute check of the experiment pipeline (used by the tests): 2 configs x 1 seed, a few episodes, 3 goals.
name: smoke
paper: "(none: a pipeline check)"
claim: "a pipeline check, not a claim"
claim_best: a
paper_numbers: "none"
episodes: 3
seeds: [0]
test_goals: 3
configs:
  - {label: a, preset: seed001_rmsprop, algorithm: dqn}
  - {label: b, preset: seed004, algorithm: dueling_dqn}
