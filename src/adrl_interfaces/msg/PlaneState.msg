# The world's state at one decision step of a continuous task (StepState's twin, in metres): environment -> every
# agent. Every agent answers with one PlaneAnswer for (episode, step); the environment steps once it has them all.
std_msgs/Header header
uint32 episode
uint32 step
# The robot's position (x, y), in metres in frame map.
float64[] state
# Reward of the transition that led here (0 at step 0).
float64 reward
bool terminal
# True when the episode was cut by the decision cap.
bool truncated
# The joint action executed at the previous step (empty at step 0): displacements (dx, dy) in metres.
float64[] joint_action
uint32 component_length
# Discoveries the agents reported with their previous answers, relayed so that every agent applies every one.
PlaneDiscovery[] discoveries
# A state of a greedy rollout (docs/design.md, "The greedy path"): answer with the greedy component, learn nothing.
bool greedy
# One HMAC-SHA256 tag per agent, in agent order, as StepState's (docs/agent-contract.md, "Who may answer"). It must
# be the last field.
uint8[] tags
