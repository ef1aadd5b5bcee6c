"""The environment side of the step protocol, free of ROS so it can be tested alone.

One round trip per step, for every episode:
    1. StepState(episode, step): the state, the reward that led to it, the
       previous joint action and the relayed discoveries  -> every agent
    2. ActionComponent from each agent: its component (empty at the episode's
       end) and what it discovered while learning from the previous joint action
    3. once every agent has answered: the discoveries are taken into the
       ledger (in agent order), the joint action is executed, and 1 follows
       with the next state; after a terminal or truncated state the episode's
       summary is closed and the next episode starts
The in-process loop (``adrl.protocol.episode``) makes the same calls in the
same order, which is why both runtimes give identical results.

After an episode that ``evaluate`` names, a greedy rollout (adrl/worlds/greedy.py)
comes before the episode's summary: StepStates marked ``greedy``, numbered on
from the episode's last step, that every agent answers with its greedy component
(no learning, no discoveries, nothing relayed), stepped with
``Environment.transition`` (the episode's figures do not change); its last state
is terminal (the goal) or truncated (a revisit or the cap) and is acknowledged
with an empty answer, like an episode's end. The rollout's length and outcome go
into the episode's summary. Under noise an evaluation is several rollouts
(``Environment.rollouts``, stepped with ``Environment.rollout_move``): each one
that ends before the last is followed at once by the next one's start state, on
the same numbering, so an agent answers greedy states as they come and only the
last rollout's end is acknowledged.

Every input is checked: an unknown agent, a wrong (episode, step) or an action
outside the agent's set raises RejectedInput with a short reason; the caller
counts and logs it, and the run goes on. A malformed or infeasible discovery is
dropped from its answer (and listed in ``dropped``); the rest counts. A
repeated identical answer is ignored, so resending after a timeout is safe.

What an agent may do is granted here and nowhere else: its set at the state
(the ledger, grown by every earlier discovery of any agent, relayed to all)
plus what its own answer reports discovering (docs/agent-contract.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from enum import Enum
from typing import NamedTuple

from ..errors import ProtocolError
from ..geometry import State
from ..worlds.environment import Discovery, Environment, EpisodeMetrics, StateObservation
from ..worlds.greedy import FAILED, REACHED, Evaluation, Rollout
from ..worlds.tasks import Component, JointAction
from .events import Event


class Phase(Enum):
    ACTIONS = "waiting for the agents' answers"
    GREEDY = "waiting for the agents' greedy answers"
    DONE = "done"


class RejectedInput(ProtocolError):
    """An input that was refused; ``reason`` is a short key for the diagnostics counters."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(detail)
        self.reason = reason


class StepResult(NamedTuple):
    """What to publish after the last acknowledgement of a step (a NamedTuple: built once a step)."""

    observation: StateObservation | None
    """The next StepState (None when the run is over)."""
    finished: EpisodeMetrics | None = None
    """The summary of the episode that just ended, if one did."""
    joint: JointAction | None = None
    """The joint action just executed (None when an episode ended)."""
    before: StateObservation | None = None
    """The state that joint action was taken at."""
    distance: float = 0.0
    """How far it moved the agent or the box (0 when blocked or not moving)."""
    intended: State | None = None
    """Where that joint action aimed (adrl/worlds/slip.py): the observation's state unless it slipped."""


class EnvProtocol:
    """Drives an Environment from untrusted messages, one lockstep step at a time."""

    def __init__(self, env: Environment, agent_ids: Sequence[str], episodes: int,
                 evaluate: Callable[[int], bool] = lambda episode: False, events: list[Event] | None = None) -> None:
        if len(agent_ids) != env.task.num_agents:
            raise ProtocolError(f"{len(agent_ids)} agent ids for a task of {env.task.num_agents} agents")
        self.env = env
        self.agent_ids = tuple(agent_ids)
        self._positions = {agent_id: i for i, agent_id in enumerate(self.agent_ids)}
        self._length = env.task.component_length
        self.episodes = episodes
        self.evaluate = evaluate
        """Whether a greedy rollout follows an episode (greedy_due of the run's schedule)."""
        self.rollout: Rollout | None = None
        self.evaluation: Evaluation | None = None
        self._greedy_steps = 0
        """Greedy states of this evaluation before the current one (the rollouts' step numbering)."""
        self.phase = Phase.ACTIONS
        self.observation: StateObservation | None = None
        self.joint: JointAction | None = None
        """The joint action that led to ``observation`` (None at step 0)."""
        self._answers: dict[str, tuple[Component, list[Discovery]]] = {}
        self.dropped: list[RejectedInput] = []
        """Discoveries refused inside otherwise valid acknowledgements; the caller drains it."""
        self.events = events
        """Where the side records its steps (adrl/protocol/events.py); None: nowhere."""

    # --- driving ---------------------------------------------------------------------

    def start(self) -> StateObservation:
        self.observation = self.env.reset()
        self.phase = Phase.ACTIONS
        self._record(self.observation, "state")
        return self.observation

    def resume(self, observation: StateObservation) -> None:
        """Go on from a checkpoint: ``observation`` is the episode's first state, built and not yet sent."""
        self.observation, self.joint, self.phase = observation, None, Phase.ACTIONS

    def offer(
        self, agent_id: str, episode: int, step: int, action: Sequence[int],
        discoveries: Sequence[tuple[Sequence[int], Sequence[int], int]] = (),
    ) -> StepResult | None:
        """Take one agent's answer; returns what to publish once every agent has answered."""
        index = self._index(agent_id)
        self._expect(agent_id, episode, step)
        obs = self.observation
        assert obs is not None
        ended = obs.terminal or obs.truncated
        component = self._component(agent_id, action, ended)
        previous = self._answers.get(agent_id)
        if previous is not None:
            if previous[0] == component:
                return None
            raise RejectedInput("duplicate", f"agent {agent_id!r} sent a second, different action for step {step}")
        if self.phase == Phase.GREEDY:
            return self._greedy_answer(agent_id, index, component, ended, discoveries)
        accepted = []
        for item in discoveries:
            try:
                accepted.append(self._discovery(agent_id, episode, step, *item))
            except RejectedInput as err:
                self.dropped.append(err)
        if not ended:
            # an agent may use at once what it discovered while learning from the previous step: its
            # own discoveries in this answer are granted to it before its action is checked
            try:
                self.env.check_component(index, component, granted=accepted)
            except ProtocolError as err:
                raise RejectedInput("invalid_action", f"agent {agent_id!r}: {err}") from err
        self._answers[agent_id] = (component, accepted)
        if len(self._answers) < len(self.agent_ids):
            return None
        answers = [self._answers[a] for a in self.agent_ids]
        self._answers = {}
        for _, found in answers:
            if found:
                self.env.report(found)
        if ended:
            return self._start_rollout() if self.evaluate(obs.episode) else self._next_episode()
        self.joint = tuple(component for component, _ in answers)
        self.observation = self.env.step(self.joint)  # every component was checked as it came in
        if self.events is not None:
            self._record(obs, "executed")
            self._record(self.observation, "state")
        return StepResult(self.observation, joint=self.joint, before=obs, distance=self.env.last_distance,
                          intended=self.env.last_intended)

    def take_dropped(self) -> list[RejectedInput]:
        """The discoveries refused since the last call (each a RejectedInput naming why)."""
        dropped, self.dropped = self.dropped, []
        return dropped

    def missing(self) -> list[str]:
        """The agents whose answer to the current state has not come yet."""
        return [a for a in self.agent_ids if a not in self._answers]

    def expected(self) -> str:
        """What the protocol is waiting for, and from whom (for logs and timeouts)."""
        missing = self.missing()
        obs = self.observation
        where = f"episode {obs.episode} step {obs.step}" if obs else "start"
        return f"{self.phase.value} from {missing} at {where}"

    # --- internals -------------------------------------------------------------------

    def _start_rollout(self) -> StepResult:
        self.evaluation, self._greedy_steps = Evaluation(self.env.rollouts), 0
        self._next_rollout()
        self.phase = Phase.GREEDY
        return StepResult(self._rollout_state())

    def _next_rollout(self) -> Rollout:
        self.rollout = self.env.new_rollout()
        return self.rollout

    def _rollout_state(self) -> StateObservation:
        """The rollout's current state as a StepState: numbered on from the episode's last step. A rollout
        that ended before the evaluation's last is counted and the next one starts in its place."""
        rollout, evaluation, closed = self.rollout, self.evaluation, self.env.metrics
        assert rollout is not None and evaluation is not None
        while rollout.ended and len(evaluation.lengths) + 1 < evaluation.rollouts:
            evaluation.add(rollout)
            rollout = self._next_rollout()
        self.observation = StateObservation(closed.episode, closed.decisions + 1 + self._greedy_steps, rollout.state,
                                            0.0, rollout.reached == REACHED, rollout.reached == FAILED, (), greedy=True)
        self._greedy_steps += 1
        self._record(self.observation, "greedy state")
        return self.observation

    def _greedy_answer(self, agent_id: str, index: int, component: Component, ended: bool,
                       discoveries: Sequence[tuple[Sequence[int], Sequence[int], int]]) -> StepResult | None:
        rollout = self.rollout
        assert rollout is not None
        for _ in discoveries:
            self.dropped.append(RejectedInput("unexpected", f"agent {agent_id!r} reported a discovery during a "
                                                            f"greedy rollout (it must not learn)"))
        if not ended:
            try:
                self.env.check_component(index, component, state=rollout.state)
            except ProtocolError as err:
                raise RejectedInput("invalid_action", f"agent {agent_id!r}: {err}") from err
        self._answers[agent_id] = (component, [])
        if len(self._answers) < len(self.agent_ids):
            return None
        joint = tuple(self._answers[a][0] for a in self.agent_ids)
        self._answers = {}
        if ended:
            evaluation = self.evaluation
            assert evaluation is not None
            evaluation.add(rollout)
            metrics = self.env.metrics
            metrics.greedy_path_length, metrics.greedy_reached, metrics.greedy_success = evaluation.summary()
            self.rollout, self.evaluation, self.phase = None, None, Phase.ACTIONS
            return self._next_episode()
        outcome = self.env.rollout_move(rollout.state, joint)
        rollout.advance(outcome.reached, outcome.distance, outcome.intended == rollout.state,
                        self.env.at_goal(outcome))
        return StepResult(self._rollout_state())

    def _next_episode(self) -> StepResult:
        metrics = self.env.end_episode()
        if self.observation is not None:
            self._record(self.observation, "closed")
        self.joint = None
        if metrics.episode + 1 >= self.episodes:
            self.phase = Phase.DONE
            self.observation = None
            return StepResult(None, finished=metrics)
        return StepResult(self.start(), finished=metrics)

    def _record(self, obs: StateObservation, what: str) -> None:
        if self.events is not None:
            self.events.append((obs.episode, obs.step, what))

    def _index(self, agent_id: str) -> int:
        index = self._positions.get(agent_id)
        if index is None:
            raise RejectedInput("unknown_agent", f"agent id {agent_id!r} is not one of {list(self.agent_ids)}")
        return index

    def _expect(self, agent_id: str, episode: int, step: int) -> None:
        obs = self.observation
        if self.phase == Phase.DONE or obs is None:
            raise RejectedInput("unexpected", f"message from {agent_id!r} while {self.phase.value}")
        if (episode, step) != (obs.episode, obs.step):
            raise RejectedInput(
                "wrong_step",
                f"agent {agent_id!r} sent episode {episode} step {step}; expected episode {obs.episode} step {obs.step}",
            )

    def _component(self, agent_id: str, values: Sequence[int], ended: bool) -> Component:
        length = 0 if ended else self._length
        if len(values) != length:
            raise RejectedInput(
                "malformed", f"agent {agent_id!r}: an action has {length} entries, got {len(values)}: {list(values)}"
            )
        return self.env.task.component_of(values)

    def _discovery(
        self, agent_id: str, episode: int, step: int, state: Sequence[int], flat: Sequence[int], length: int
    ) -> Discovery:
        env, task = self.env, self.env.task
        off_map = env.off_map(state)
        if off_map:
            raise RejectedInput("malformed", f"discovery from {agent_id!r}: state {off_map}")
        if length != task.component_length or len(flat) != length * task.num_agents:
            raise RejectedInput(
                "malformed",
                f"discovery from {agent_id!r}: joint action {list(flat)} (component length {length}) does not have "
                f"{task.num_agents} components of length {task.component_length}",
            )
        joint = tuple(task.component_of(flat[i : i + length]) for i in range(0, len(flat), length))
        s1 = task.component_of(state)
        if not task.contains(joint) or not env.feasible_discovery(s1, joint):  # type: ignore[arg-type]
            raise RejectedInput("infeasible", f"discovery from {agent_id!r}: {list(flat)} at {s1} is not a feasible move")
        return Discovery(self._index(agent_id), episode, step, s1, joint)  # type: ignore[arg-type]
