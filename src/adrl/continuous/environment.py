"""The environments of the continuous tasks in the step protocol: a plane and its task, stepped one joint action at
a time (what adrl/worlds/environment.py's ``Environment`` is for tiles).

The step protocol's environment side (adrl/protocol/env_side.py) drives them from the agents' answers, in-process
(readable_run.py, team_learner.py) and in the environment node alike. They move the robot (or the team's box) by
the moves' rule with the shapely oracle (world.move), keep the ledger of what each state offers, grown by the
discoveries the agents report, and the figures of merit, counted as the compiled runs count them (kernel.py,
team_kernel.py; tests hold them equal). A plane's points and moves are floats where the protocol's types say
ints (the tile tasks'): the ``type: ignore`` comments below mark those crossings.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import ProtocolError
from ..worlds.environment import Discovery, EpisodeMetrics, StateObservation
from ..worlds.greedy import Rollout
from ..worlds.slip import Outcome
from .moves import point_key
from .oracle import SegmentOracle
from .plane import Plane, Point
from .plane_task import Component, JointAction, PlaneTask
from .team import PUSH_SLOTS, PUSHES, team_reward
from .world import ActionLibrary, move

Push = tuple[int, int]


class PlaneEnvironment:
    """One robot on ``plane``: an episode starts at the start point and ends when a move enters the goal disc
    (terminal) or after ``max_decisions`` decisions (truncated); reward 1 on reaching the goal, else 0."""

    rollouts = 1
    """Rollouts per greedy evaluation: moves on a plane are deterministic."""

    def __init__(self, plane: Plane, task: PlaneTask, max_decisions: int, everywhere: bool = False) -> None:
        self.plane, self.task, self.max_decisions = plane, task, max_decisions
        self.oracle = SegmentOracle(plane)
        self.library = ActionLibrary(plane, everywhere)
        """The ledger: what each state offers (``everywhere``: a discovery applies on the whole plane)."""
        self.episode = -1
        self.state: Point = plane.start
        self.metrics = EpisodeMetrics(-1)
        self.total_steps = 0
        self.new_total = 0
        """Actions the discoveries added to the ledger (the figure of merit ``new_actions``)."""
        self.last_distance = 0.0
        self.last_intended: Point = plane.start
        self._reached = False
        self._pending: list[Discovery] = []

    def reset(self) -> StateObservation:
        """Start the next episode; relays discoveries reported since the last step."""
        self.episode += 1
        self.state = self.last_intended = self.plane.start
        self._reached = False
        self.metrics = EpisodeMetrics(self.episode)
        return self._observe(0.0, False, False)

    def check_component(self, agent: int, component: Component, granted: Sequence[Discovery] = (),
                        state: Point | None = None) -> None:
        """Refuse a component that is not one of the agent's actions at ``state`` (default: the current one), nor
        in ``granted`` (discoveries reported with the same answer, not yet in the ledger, found in the state's
        region)."""
        at = self.state if state is None else state
        own, region = self._offered(at, agent), self.library.region(at)
        if component not in own and not any(self.library.region(d.state) == region and  # type: ignore[arg-type]
                                            d.joint[agent] == component for d in granted):
            raise ProtocolError(f"action {list(component)} of agent {agent} is not one of its {len(own)} actions at "
                                f"{list(at)} (A0 and the discoveries offered there)")

    def step(self, joint: JointAction) -> StateObservation:
        """Execute a joint action chosen at the current state (checked by the step protocol)."""
        m = self.metrics
        m.decisions += 1
        m.sample_complexity += self._size(self.state)
        point, distance, reached, reward = self._move(self.state, joint)
        self.state = self.last_intended = point
        self.last_distance, self._reached = distance, reached
        m.path_length += distance
        m.episode_return += reward
        self.total_steps += 1
        truncated = not reached and m.decisions >= self.max_decisions
        return self._observe(reward, reached, truncated)

    def rollout_move(self, state: Point, joint: JointAction) -> Outcome:
        """A greedy rollout's step: the move, changing nothing."""
        point, distance, _, reward = self._move(state, joint)
        return Outcome(point, point, reward, distance)  # type: ignore[arg-type]

    def at_goal(self, outcome: Outcome) -> bool:
        """Whether a rollout's move entered the goal disc: the one move paid 1."""
        return outcome.reward == 1.0

    def new_rollout(self) -> Rollout:
        """A greedy rollout from the start: points the same to a micrometre are one (``point_key``)."""
        return Rollout(self.plane.start, self.plane.goal, self.max_decisions, True,  # type: ignore[arg-type]
                       key=lambda p: point_key(*p))

    def off_map(self, state: Sequence[float]) -> str | None:
        return self.task.off_map(state)

    def feasible_discovery(self, state: Point, joint: JointAction) -> bool:
        """Whether a reported discovery at ``state`` is a move: not zero, and feasible for the oracle."""
        dx, dy = self.task.displacement(joint)
        return point_key(dx, dy) != 0 and self.oracle.feasible(state, (state[0] + dx, state[1] + dy))

    def report(self, discoveries: list[Discovery]) -> None:
        """Take the agents' discoveries: grow the ledger and relay them at the next step."""
        for discovery in discoveries:
            self.new_total += self._grow(discovery)
            self._pending.append(discovery)

    def end_episode(self) -> EpisodeMetrics:
        m = self.metrics
        m.truncated = not self._reached
        m.new_actions = self.new_total
        m.steps = self.total_steps
        return m

    def _observe(self, reward: float, terminal: bool, truncated: bool) -> StateObservation:
        relay, self._pending = tuple(self._pending), []
        return StateObservation(self.episode, self.metrics.decisions, self.state,  # type: ignore[arg-type]
                                reward, terminal, truncated, relay)

    # --- what the robot's task and the team's differ in --------------------------------------------------------

    def _offered(self, at: Point, agent: int) -> list[Component]:
        return self.library.actions(at)  # type: ignore[return-value]

    def _size(self, at: Point) -> int:
        return self.library.size(at)

    def _move(self, at: Point, joint: JointAction) -> tuple[Point, float, bool, float]:
        """(where it ended, the distance, whether at the goal, the reward)."""
        outcome = move(self.oracle, at, joint[0])  # type: ignore[arg-type]
        return outcome.point, outcome.distance, outcome.reached, 1.0 if outcome.reached else 0.0

    def _grow(self, discovery: Discovery) -> int:
        self.library.add(discovery.state, discovery.joint[0])  # type: ignore[arg-type]
        return 1


class PlaneTeamEnvironment(PlaneEnvironment):
    """The pushing team's box on ``plane`` (team.py): a component is a push, the box moves by their sum; the
    ledger holds each agent's pushes per region, grown as the team's learners grow theirs (team_learner.py)."""

    def __init__(self, plane: Plane, task: PlaneTask, max_decisions: int, everywhere: bool = False) -> None:
        super().__init__(plane, task, max_decisions, everywhere)
        self.pushes: dict[int, list[list[Push]]] = {}
        """Per region, each agent's pushes (A0's five first, then the discovered ones in the order found)."""

    def _sets(self, at: Point) -> list[list[Push]]:
        return self.pushes.setdefault(self.library.region(at), [list(PUSHES) for _ in range(self.task.num_agents)])

    def _offered(self, at: Point, agent: int) -> list[Component]:
        return self._sets(at)[agent]  # type: ignore[return-value]

    def _size(self, at: Point) -> int:
        return sum(len(own) for own in self._sets(at))

    def _move(self, at: Point, joint: JointAction) -> tuple[Point, float, bool, float]:
        d = self.task.displacement(joint)
        outcome = move(self.oracle, at, d)
        return outcome.point, outcome.distance, outcome.reached, team_reward(outcome.reached, d, outcome.distance)

    def _grow(self, discovery: Discovery) -> int:
        """Each agent's new push, in agent order, up to a full set (as every learner adds them: team_learner.py);
        the same discovery reported by each agent adds nothing after the first."""
        sets, added = self._sets(discovery.state), 0  # type: ignore[arg-type]
        for own, component in zip(sets, discovery.joint, strict=True):
            push = (int(component[0]), int(component[1]))
            if push in own:
                continue
            if len(own) == PUSH_SLOTS:
                break
            own.append(push)
            added += 1
        return added
