# One executed joint action of a continuous task, for recorders and viewers (Transition's twin, in metres).
std_msgs/Header header
uint32 episode
uint32 step
# The position (x, y) it was taken at, in metres in frame map.
float64[] state
# Displacements (dx, dy) in agent order, concatenated; each has component_length entries.
float64[] joint_action
uint32 component_length
float64 reward
float64[] next_state
bool terminal
# Euclidean distance the robot actually moved, in metres.
float64 distance
# Where the joint action aimed; equal to next_state on a continuous task (its moves do not slip).
float64[] intended_state
