# Two-agent box pushing with each node on its own machine (docs/running.md, "Running on several machines").
# Every host starts its part from this same file and its own party's key file:
#   adrl keys keys --agents x y                 # once; copy each host only its own file (mode 600)
#   adrl launch across_hosts.yaml --only oracle  --key oracle.key     # on 10.0.0.1
#   adrl launch across_hosts.yaml --only env     --key env.key        # on 10.0.0.2 (writes the run folder)
#   adrl launch across_hosts.yaml --only agent:x --key agent-x.key    # on 10.0.0.3
#   adrl launch across_hosts.yaml --only agent:y --key agent-y.key    # on 10.0.0.4
# Put your hosts' names or addresses in peers; or use discovery: subnet (multicast), or
# discovery: server with server: HOST:11811 and `adrl discovery-server` on that host.
world: {task: box-pushing, map: box9, max_decisions: 1000}
episodes: 300
seed: 0
learner: {alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}
agents:
  - {id: x, learner: jal-ad@0.1}
  - {id: y, learner: jal-ad@0.1}
record: true
domain_id: 42
network:
  discovery: static
  peers: [10.0.0.1, 10.0.0.2, 10.0.0.3, 10.0.0.4]
  start_timeout: 300   # the hosts need not start together
  peer_timeout: 10
