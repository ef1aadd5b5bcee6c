# What one agent discovered at one step, published (when non-empty) for anyone
# listening; the environment relays discoveries to the team via StepState.
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
DiscoveredAction[] actions
