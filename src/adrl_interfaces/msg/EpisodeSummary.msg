# The per-episode figures of merit (docs/design.md): environment -> anyone.
std_msgs/Header header
uint32 episode
# Euclidean distance actually travelled, in tiles.
float64 path_length
uint32 decisions
# Sum over decision points of the available actions |A_t(s)|, summed over agents.
uint64 sample_complexity
# Sum over visited states of |A_t(s) - A_0(s)| at episode end.
uint64 new_actions
float64 episode_return
uint32 steps
bool truncated
