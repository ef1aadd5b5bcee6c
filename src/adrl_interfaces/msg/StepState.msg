# The world's state at one decision step: environment -> every agent.
# Agents answer with one ActionComponent for (episode, step).
std_msgs/Header header
uint32 episode
uint32 step
# Joint state: tile-corner coordinates (x, y) of the agent or of the box.
int32[] state
# Reward of the transition that led here (0 at step 0).
float64 reward
bool terminal
# True when the episode was cut by the decision cap.
bool truncated
# Discoveries reported by the agents on the previous step, relayed so that
# every agent applies every discovery before it acts again.
DiscoveredAction[] discoveries
