# What one agent discovered at one step of a continuous task, published (when non-empty) for anyone listening.
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
PlaneDiscovery[] actions
