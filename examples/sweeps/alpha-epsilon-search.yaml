# Sarsa-AD's step size and exploration on G2, drawn at random (or searched: --optimize greedy_path_length).
# adrl sweep examples/sweeps/alpha-epsilon-search.yaml --trials 12 --optimize path_length
base: navigation
experiment:
  maps: [g2]
  variants: [sarsa-ad@0]
  runs: 5
  episodes: 3000
search:
  trials: 20
  seed: 0
  space:
    learner.alpha: {low: 0.05, high: 0.5, log: true}
    learner.epsilon: {low: 0.01, high: 0.3}
