"""A task's compiled rules, looked up by task: the open registry of adrl/worlds/tasks.py, in compiled code.

Each task module in adrl/worlds/task_rules/ names its compiled rules (``TaskRules.compiled``: plain
functions over arrays, beside the readable ones they mirror). ``rules_of`` gives a World the task as a
numba type (``TaskRulesType``), and ``displacement_rule`` / ``combine_rule`` resolve to that task's
functions when a kernel is compiled: a kernel is compiled (and cached) once per task, with its rules
linked in (not numba-inlined: numba 0.68 compiled the team learners wrongly with them inlined), and
adding a task needs no change here (docs/design.md, "Compiled kernels").
"""

from __future__ import annotations

from typing import Any

from numba.core import types
from numba.extending import NativeValue, box, models, overload, register_model, typeof_impl, unbox

from ..errors import ConfigError
from ..worlds.task_types import CompiledRules
from ..worlds.tasks import TASKS, Task
from .base import njit


class CompiledTask:
    """A task kind in compiled code: it carries no data, only its type (``TaskRulesType``)."""

    def __init__(self, kind: str) -> None:
        self.kind = kind


class TaskRulesType(types.Type):
    """One numba type per task kind: what selects the kind's compiled rules when a kernel is compiled."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        super().__init__(name=f"TaskRules({kind})")


@typeof_impl.register(CompiledTask)
def _typeof(value: CompiledTask, context: Any) -> TaskRulesType:
    return TaskRulesType(value.kind)


register_model(TaskRulesType)(models.OpaqueModel)


@unbox(TaskRulesType)
def _unbox(typ: TaskRulesType, obj: Any, c: Any) -> NativeValue:
    return NativeValue(c.context.get_dummy_value())


@box(TaskRulesType)
def _box(typ: TaskRulesType, val: Any, c: Any) -> Any:
    cls = c.pyapi.unserialize(c.pyapi.serialize_object(CompiledTask))
    kind = c.pyapi.unserialize(c.pyapi.serialize_object(typ.kind))
    return c.pyapi.call_function_objargs(cls, [kind])


def compiled_rules(kind: str) -> CompiledRules | None:
    """The compiled rules a task kind's module names, or None when it names none."""
    rules = TASKS.get(kind)
    return None if rules is None else rules.compiled


def compiled_tasks() -> list[str]:
    """Every task kind whose module names compiled rules."""
    return [kind for kind in TASKS if compiled_rules(kind) is not None]


def rules_of(task: Task) -> CompiledTask:
    """The task for a World; a task whose module names no compiled rules is refused in one line."""
    if compiled_rules(task.kind) is None:
        compiled = ", ".join(compiled_tasks())
        raise ConfigError(f"task {task.kind!r} has no compiled rules, so engine 'compiled' cannot run it; "
                          f"use engine 'reference' (tasks with compiled rules: {compiled})")
    return CompiledTask(task.kind)


def displacement_rule(rules: Any, joint: Any) -> Any:
    """Task.displacement of an (N, 2) joint action: (dx, dy). Compiled code only."""
    raise NotImplementedError("compiled code only")


def combine_rule(rules: Any, first: Any, second: Any, dx: Any, dy: Any, out: Any) -> Any:
    """Task.combine into ``out``; False when the components cannot express (dx, dy). Compiled code only."""
    raise NotImplementedError("compiled code only")


def _rules(typ: Any) -> CompiledRules:
    found = compiled_rules(typ.kind)
    assert found is not None  # rules_of refused the task before any kernel saw it
    return found


@overload(displacement_rule)
def _displacement(rules: Any, joint: Any) -> Any:
    if not isinstance(rules, TaskRulesType):
        return None
    rule = njit(_rules(rules).displacement)

    def displacement(rules: Any, joint: Any) -> Any:  # the stub's signature, as numba requires
        return rule(rules, joint)

    return displacement


@overload(combine_rule)
def _combine(rules: Any, first: Any, second: Any, dx: Any, dy: Any, out: Any) -> Any:
    if not isinstance(rules, TaskRulesType):
        return None
    rule = njit(_rules(rules).combine)

    def combine(rules: Any, first: Any, second: Any, dx: Any, dy: Any, out: Any) -> Any:
        return rule(rules, first, second, dx, dy, out)

    return combine
