# The paper's section 4.3 as a distributed run: the environment, the cost oracle and two
# JAL-AD agents, each its own process. Run: ./adrl launch launch/box_pushing.yaml
world:
  task: box-pushing
  map: box9
  max_decisions: 1000
episodes: 300
seed: 0
run: 0
learner:
  alpha: 0.25
  gamma: 0.9
  epsilon: 0.01
  delta: 0.1
  q_init: state
agents:
  - id: x
    learner: jal-ad@0.1
  - id: y
    learner: jal-ad@0.1
record: true
