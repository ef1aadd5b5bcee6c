# One agent's answer to StepState (episode, step): agent -> environment.
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
# This agent's component of the joint action; empty at a terminal or truncated state.
# Navigation: (dx, dy). Two-agent box pushing: (d) along the agent's axis.
# n-agent box pushing: (px, py) with at most one non-zero.
int32[] action
# What the agent discovered while learning from the previous joint action
# (and, at the episode's end, from its final update).
DiscoveredAction[] discoveries
# HMAC-SHA256 over every byte of the serialized message before this field's length (the CDR
# encapsulation header included), with the session key the agent shares with the environment
# (docs/agent-contract.md, "Who may answer"); empty when the run has no keys. It must be the last field.
uint8[] tag
