# Parameters of the docker deployment (compose.yaml): two-agent box pushing, JAL-AD.
# Strings are quoted: rcl reads a bare y as a boolean. "/**" holds the agents' parameters
# (every node of a process reads it; the others ignore what they do not declare).
adrl_oracle:
  ros__parameters:
    map: "box9"
adrl_env:
  ros__parameters:
    task: "box-pushing"
    map: "box9"
    agent_ids: ["x", "y"]
    episodes: 300
    max_decisions: 1000
    output_dir: "/adrl/runs/docker"
"/**":
  ros__parameters:
    learner: "jal-ad@0.1"
    seed: 0
    run: 0
    alpha: 0.25
    gamma: 0.9
    epsilon: 0.01
    delta: 0.1
    q_init: "state"
