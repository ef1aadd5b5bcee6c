# The paper's section 6 over ROS: one Sarsa-AD (delta 0) robot on G1 read as a continuous plane, linear Sarsa over
# hashed tile coding with per-action weights (docs/design.md, "Continuous maps"). It differs from
# launch/navigation.yaml in its world section (and the continuous learner keys, at their defaults here).
# Run: ./adrl launch launch/continuous_navigation.yaml
world:
  task: continuous-navigation
  map: g1
  max_decisions: 1000
  headings: 8
episodes: 60
seed: 0
learner:
  alpha: 0.125
  gamma: 0.9
  epsilon: 0.15
  approximator: per-action
  action_scope: region
agents:
  - id: robot
    learner: sarsa-ad@0
record: true
