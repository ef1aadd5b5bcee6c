# A mixed team: agent x is a JAL-AD learner, agent y an independent Sarsa learner that
# applies the discoveries relayed to it. Run: ./adrl launch launch/mixed_team.yaml
world:
  task: box-pushing
  map: box9
episodes: 200
learner: {alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}
agents:
  - {id: x, learner: jal-ad@0.1}
  - {id: y, learner: independent}
record: true
