# One executed joint action: environment -> every agent, after all components arrived.
# Carries the joint action chosen at `state` and the outcome of the previous step, so a
# Sarsa learner can back up Q(previous state, previous joint action) with Q(state, joint_action).
std_msgs/Header header
uint32 episode
uint32 step
int32[] state
# Components in agent order, concatenated; each has component_length entries.
int32[] joint_action
uint32 component_length
