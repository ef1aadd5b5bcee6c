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
# The greedy rollout that followed this episode, if one did (docs/design.md, "The greedy path"):
# its path length (0 without one), and -1 (no rollout), 0 (it did not reach the goal) or 1 (it did).
float64 greedy_path_length
int8 greedy_reached
# The fraction of the evaluation's rollouts that reached the goal (-1: no evaluation; under noise an
# evaluation is several rollouts, and greedy_path_length is the mean of those that reached it).
float64 greedy_success
