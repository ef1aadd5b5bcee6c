# The world's state at one decision step: environment -> every agent.
# Every agent answers with one ActionComponent for (episode, step); the
# environment steps once it has all of them (lockstep, one round trip a step).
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
# The joint action executed at the previous step (empty at step 0): a Sarsa
# learner backs up its previous step with it before choosing again.
int32[] joint_action
uint32 component_length
# Discoveries the agents reported with their previous answers, relayed so
# that every agent applies every discovery.
DiscoveredAction[] discoveries
# A state of a greedy rollout of the learned policy (docs/design.md, "The greedy path"): answer with the
# greedy component (empty at a terminal or truncated state), learn nothing; no joint action, no relays.
bool greedy
# One HMAC-SHA256 tag per agent, in agent order (32 bytes each): agent i's over every byte of the
# serialized message before this field's length (the CDR encapsulation header included), with the
# session key it shares with the environment (docs/agent-contract.md, "Who may answer"); empty when
# the run has no keys. It must be the last field.
uint8[] tags
