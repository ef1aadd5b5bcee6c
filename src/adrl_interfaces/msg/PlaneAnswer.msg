# One agent's answer to PlaneState (episode, step) on a continuous task (ActionComponent's twin): agent -> environment.
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
# This agent's displacement (dx, dy) in metres; empty at a terminal or truncated state.
float64[] action
# What the agent discovered while learning from the previous joint action.
PlaneDiscovery[] discoveries
# HMAC-SHA256 as ActionComponent's (docs/agent-contract.md, "Who may answer"). It must be the last field.
uint8[] tag
