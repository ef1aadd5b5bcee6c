# A joint action a_{s1 s3} found by the discovery test (Algorithm 1, line 16).
string agent_id
uint32 episode
uint32 step
# The state s1 whose action set grows.
int32[] state
# The discovered joint action, components concatenated in agent order.
int32[] joint_action
uint32 component_length
