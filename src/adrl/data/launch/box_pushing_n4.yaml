# Section 6's plan as a distributed run: four agents, each pushing along x or along y,
# the box moving by the vector sum; JAL-AD with the paper's parameters.
# Run: ./adrl launch launch/box_pushing_n4.yaml
world:
  task: box-pushing-n
  map: box9
  max_decisions: 1000
episodes: 200
seed: 0
learner: {alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}
agents:
  - {id: a, learner: jal-ad@0.1}
  - {id: b, learner: jal-ad@0.1}
  - {id: c, learner: jal-ad@0.1}
  - {id: d, learner: jal-ad@0.1}
record: true
