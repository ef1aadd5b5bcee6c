# One machine's part of a run across machines (docs/running.md, "Running on several machines").
# On every machine: the same launch file in ./run (next to this file) and that machine's own key
# file in ./run/keys, then the service of that machine's node, e.g. on the environment's machine:
#   adrl keys docker/run/keys --agents x y && cp launch/across_hosts.yaml docker/run/   # once, on one machine
#   (copy each machine the launch file and only its own key: env.key, oracle.key, agent-x.key, agent-y.key)
#   docker compose -f docker/compose.hosts.yaml up env
# Host networking: DDS discovery and data go over the machines' own network (a compose bridge
# network exists on one machine only). Shared memory stays off: every discovery mode but
# localhost sets FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (containers sharing a kernel would otherwise
# find each other and then exchange no data).
x-adrl: &adrl
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: adrl:latest
  network_mode: host
  volumes:
    - ./run:/adrl/run
  environment:
    ADRL_HOST: ${ADRL_HOST:-}

services:
  discovery:
    <<: *adrl
    command: ["adrl", "discovery-server", "--port", "11811"]
  oracle:
    <<: *adrl
    command: ["adrl", "launch", "/adrl/run/across_hosts.yaml", "--only", "oracle", "--key", "/adrl/run/keys/oracle.key",
              "--out", "/adrl/run/oracle"]
  env:
    <<: *adrl
    command: ["adrl", "launch", "/adrl/run/across_hosts.yaml", "--only", "env", "--key", "/adrl/run/keys/env.key",
              "--out", "/adrl/run/env", "--foxglove", "0.0.0.0:8765"]
  agent_x:
    <<: *adrl
    command: ["adrl", "launch", "/adrl/run/across_hosts.yaml", "--only", "agent:x", "--key", "/adrl/run/keys/agent-x.key",
              "--out", "/adrl/run/agent_x"]
  agent_y:
    <<: *adrl
    command: ["adrl", "launch", "/adrl/run/across_hosts.yaml", "--only", "agent:y", "--key", "/adrl/run/keys/agent-y.key",
              "--out", "/adrl/run/agent_y"]
