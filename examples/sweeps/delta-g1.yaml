# Sarsa-AD's discovery threshold delta from 0 to 2 on G1, 20 runs each, the paper's other settings
# (section 4.1). adrl sweep examples/sweeps/delta-g1.yaml --out runs/sweep-delta
base: navigation
experiment:
  maps: [g1]
  variants: [sarsa-ad]
grid:
  learner.delta: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
