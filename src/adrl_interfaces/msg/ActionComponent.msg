# One agent's component of the joint action for (episode, step): agent -> environment.
std_msgs/Header header
string agent_id
uint32 episode
uint32 step
# Navigation: (dx, dy). Two-agent box pushing: (d) along the agent's axis.
# n-agent box pushing: (px, py) with at most one non-zero.
int32[] action
