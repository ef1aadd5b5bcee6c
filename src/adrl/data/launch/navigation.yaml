# The paper's section 4.1 over ROS: one Sarsa-AD (delta 0) agent on G1.
# Run: ./adrl launch launch/navigation.yaml
world:
  task: navigation
  map: g1
  max_decisions: 1000
episodes: 200
seed: 0
learner:
  alpha: 0.125
  gamma: 0.9
  epsilon: 0.15
  q_init: state
agents:
  - id: walker
    learner: sarsa-ad@0
record: true
