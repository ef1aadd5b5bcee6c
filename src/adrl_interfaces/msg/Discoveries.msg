# What one agent discovered while learning from step (episode, step); also its
# acknowledgement that it has learned from that step (the list may be empty).
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
DiscoveredAction[] actions
