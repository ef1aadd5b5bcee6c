# A joint action a_{s1 s3} found by the discovery test on a continuous task (DiscoveredAction's twin, in metres).
string agent_id
uint32 episode
uint32 step
# The point s1 (x, y) whose region's action set grows, in metres in frame map.
float64[] state
# The discovered joint action, components concatenated in agent order: a displacement (dx, dy) in metres.
float64[] joint_action
uint32 component_length
