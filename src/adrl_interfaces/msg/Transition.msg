# One executed joint action, for recorders and viewers: environment -> anyone.
std_msgs/Header header
uint32 episode
uint32 step
int32[] state
# Components in agent order, concatenated; each has component_length entries.
int32[] joint_action
uint32 component_length
float64 reward
int32[] next_state
bool terminal
# Euclidean distance the agent or box actually moved.
float64 distance
# Where the joint action aimed: next_state without a slip (docs/design.md, "Noisy actions"); equal to
# next_state when the decision did not slip.
int32[] intended_state
