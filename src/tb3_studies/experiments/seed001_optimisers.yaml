# Seed 001's optimiser comparison: MSE loss with Adam, RMSprop and SGD on the 13-value DQN, ten training seeds
# each (the verdict's seed-level rule needs at least 5; the first run, of 3 seeds without --fast, is committed as
# docs/experiments/seed001_optimisers). The paper does not say which scenario it used; this runs S1 (the empty
# stage-1 arena), whose reward peak (~800) matches Adam's curve, for the paper's S1 length of 200 episodes (its
# optimiser test ran 400). 30 trials with --fast, two at a time: about 1 h on this 2-core machine.
# Run: make experiment NAME=seed001_optimisers
name: seed001_optimisers
paper: "Autonomous Navigation of Robots: Optimization with DQN"
claim: "RMSprop is the best optimiser (with MSE) for the 13-value DQN"
claim_best: rmsprop          # the configuration the claim says is best
paper_numbers: "episode rewards: Adam -400..800, RMSprop -400..6000, SGD -3000..2000 (Figs. 15-17); no success rate"
episodes: 200
fast: true
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
configs:
  - {label: rmsprop, preset: seed001_rmsprop, algorithm: dqn}
  - {label: adam, preset: seed001_adam, algorithm: dqn}
  - {label: sgd, preset: seed001_sgd, algorithm: dqn}
