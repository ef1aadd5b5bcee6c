"""Action discovery on continuous maps (the paper's section 6; docs/design.md, "Continuous maps").

    plane      a map read as a continuous plane: obstacles in metres, the start, the goal disc, the radius
    moves      what a move does (clipped at the goal, blocked in place), written once for every runtime
    oracle     c(p, q) with shapely's STRtree: the readable cost oracle
    segments   its compiled twin, and the compiled move
    optimum    the exact shortest path among the grown obstacles (a visibility graph, networkx)
    features   tile coding, hashed, for the two designs of how a new action enters the approximator
    kernel     linear Sarsa / Sarsa-AD over those features, compiled
    learner    its readable twin, as the step protocol drives a learner (``PlaneSarsa``): what the agent node hosts
    environment  the planes' environments in the step protocol (the robot's, the team's box): the environment node's
    plane_task what every party shares of a plane: its frame, goal and headings, no obstacle (``PlaneTask``)
    readable_run  a plane's environment and learners through the in-process step loop: ``engine: reference``
    run        one compiled run in parts (``ContinuousKernel``), as the experiment runner drives the tile ones
    world      the readable move, the action sets and the discovery test (the Gymnasium world steps them)
    team       the pushing team's pushes and how a discovery splits among them
    team_discovery  the team's window test and its split among the agents, compiled
    team_kernel  JAL / JAL-AD of the team over the same features, compiled
    team_run   one compiled team run in parts (``ContinuousTeam``)
    team_learner  its readable twin: one agent (``PlaneJal``), the team in-process (``ReadableTeam``)
    tasks      the continuous tasks by name
    warm       compile the kernels once per machine

A position is a point (x, y) in metres of the map frame; an action is a displacement (dx, dy): a magnitude
and an orientation. Importing the package alone loads nothing heavy."""

__all__ = ["environment", "features", "kernel", "learner", "moves", "optimum", "oracle", "plane", "plane_task",
           "readable_run", "run", "segments", "tasks", "team", "team_kernel", "team_learner", "team_run", "warm", "world"]
