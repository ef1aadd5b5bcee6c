# The distributed deployment on one machine: environment, cost oracle and two JAL-AD agents as
# separate services on one ROS domain and one compose network (which exists on this machine only;
# for several machines see compose.hosts.yaml and docs/running.md, "Running on several machines").
x-adrl: &adrl
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: adrl:latest
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
  networks: [ros]

services:
  oracle:
    <<: *adrl
    command: ["oracle_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml"]
  env:
    <<: *adrl
    # -p foxglove:=0.0.0.0:8765 serves the run live; open ws://localhost:8765 in Foxglove
    command: ["env_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml",
              "-p", "foxglove:=0.0.0.0:8765"]
    ports: ["8765:8765"]
    depends_on: [oracle]
  agent_x:
    <<: *adrl
    command: ["agent_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml",
              "-r", "adrl_agent:__node:=adrl_agent_x", "-p", "agent_id:=x"]
    depends_on: [env]
  agent_y:
    <<: *adrl
    command: ["agent_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml",
              "-r", "adrl_agent:__node:=adrl_agent_y", "-p", "agent_id:='y'"]
    depends_on: [env]

networks:
  ros: {}
