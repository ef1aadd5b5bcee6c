# The distributed deployment: environment, cost oracle and two JAL-AD agents as separate
# services on one ROS domain (each could run on its own host of the same network).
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
    command: ["env_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml"]
    depends_on: [oracle]
  agent_x:
    <<: *adrl
    command: ["agent_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml",
              "-p", "agent_id:=x", "-p", "agent_index:=0"]
    depends_on: [env]
  agent_y:
    <<: *adrl
    command: ["agent_node", "--ros-args", "--params-file", "/adrl/docker/params/box_pushing.yaml",
              "-p", "agent_id:=y", "-p", "agent_index:=1"]
    depends_on: [env]

networks:
  ros: {}
