# The paper's section 6 over ROS: two JAL-AD agents push a box (a disc) on box9 read as a continuous plane, each
# with a force of one step along x or y; JAL over hashed tile coding with per-action weights (docs/design.md,
# "A pushing team on continuous maps"). It differs from launch/box_pushing.yaml in its world section.
# Run: ./adrl launch launch/continuous_box_pushing.yaml
world:
  task: continuous-box-pushing
  map: box9
  max_decisions: 1000
episodes: 60
seed: 0
learner:
  alpha: 0.25
  gamma: 0.9
  epsilon: 0.05
  approximator: per-action
  action_scope: region
agents:
  - id: x
    learner: jal-ad@0.1
  - id: y
    learner: jal-ad@0.1
record: true
