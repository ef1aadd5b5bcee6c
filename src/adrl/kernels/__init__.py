"""The compiled (numba) twins of the readable code, laid out as it is (docs/design.md, "Compiled kernels").

    base            jit settings, the StructRef base, the random stream, the metric columns
    geometry        c(s, s') (the segment test over integers, or the agent's oracle called back), Phi
    rules           a task's compiled rules, by task (each task module names its own: adrl/worlds/task_rules/)
    world           what the learners know of the world, the task's rules, the environment's move
    move            that move for an Environment or the environment node (``CompiledMove``)
    discovery       the discovery rule's arithmetic, compiled from adrl/worlds/discovery.py
    tables          the learners' state (``Learners``, ``Member``), their sets and joint tables
    choice          action values and the epsilon-greedy choice
    learners        JAL, JAL-AD and independent Sarsa, step by step
    agent           one agent's learner on them (``CompiledLearner``: the learner contract)
    team_run        the in-process run of a team (``TeamKernel``)
    navigation_run  the in-process run of one navigating agent (``NavigationKernel``)
    tag, wire       an agent's answer in one compiled call: HMAC-SHA256 and the answer's bytes
    warm            compile everything once per machine

The kernels import the worlds, maps, messages and the layers below them, never the learners or anything
above (the learners layer turns specs and configurations into ``Member`` records: adrl/learners/compiled.py).
Importing the package alone loads nothing heavy."""

__all__ = ["agent", "base", "choice", "discovery", "geometry", "learners", "move", "navigation_run", "rules",
           "tables", "tag", "team_run", "warm", "wire", "world"]
