"""The one ``main`` of every adrl node: start-up, the node's work, and a clean exit.

A bad configuration is one line and exit status 2 (no traceback); a stop request
(adrl_ros.lifecycle) ends the node's work and gives status 130; the node is
destroyed and rclpy shut down however the work ended.
"""

from __future__ import annotations

import faulthandler
import gc
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import NoReturn, TypeVar

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from adrl.errors import AdrlError
from adrl.names import TEARDOWN_MARK

from .lifecycle import STOPPED_EXIT_CODE, StopRequest, init_node_process

N = TypeVar("N", bound=Node)


class Stopped(Exception):
    """A stop was requested while the node was still getting ready (waiting for a service, say)."""


TEARDOWN_LIMIT = 5.0
"""Seconds a node may take to tear ROS down once its work is done. rclpy's ``destroy_node`` was seen to
spin at 100% CPU forever waiting for a node "in use" (an agent after its launcher's death, an environment
after a completed run); a node must never outlive its run for that (docs/agent-contract.md, "Stopping")."""
LAST_RESORT = 5.0
"""Seconds beyond a ``leave_after`` limit after which faulthandler's watchdog ends a wait that holds the GIL
(then no Python thread runs, the limit's timer neither: an environment spun inside ``destroy_node`` for ten
minutes, 2026-12-22). It dumps every thread's stack into the log and exits with status 1; the launcher takes
the status the node said before (``TEARDOWN_MARK``)."""


@contextmanager
def leave_after(seconds: float, name: str, status: int, what: str) -> Iterator[None]:
    """Once a node's work is done and its outputs are closed, ``what`` (tearing ROS down, waiting for readers'
    acknowledgements) may not keep the process alive beyond ``seconds``: then it leaves with ``status``, saying
    so. Both were seen to spin forever inside rmw (docs/agent-contract.md, "Stopping"). The status is said
    first, in the log, for a wait that holds the GIL: faulthandler ends that one, ``LAST_RESORT`` s later."""
    print(f"{TEARDOWN_MARK}{status}", flush=True)
    timer = threading.Timer(seconds, lambda: _exit_now(name, status, what, seconds))
    timer.daemon = True
    timer.start()
    faulthandler.dump_traceback_later(seconds + LAST_RESORT, exit=True)
    try:
        yield
    finally:
        timer.cancel()
        faulthandler.cancel_dump_traceback_later()


def settle_heap() -> None:
    """Take every object made so far (imports, compiled kernels, the node itself) out of the cyclic
    collector's sight, once a node is ready to run: a full collection then scans only what the run made
    since. Measured in a box9 run: one full collection of ~70 ms in each agent, which stalls the whole
    lockstep; none with the heap settled (docs/design.md, "Distributed speed")."""
    gc.collect()
    gc.freeze()


def run_node(name: str, factory: Callable[[StopRequest], N], work: Callable[[N, StopRequest], int],
             args: list[str] | None = None, close: Callable[[N], None] | None = None) -> NoReturn:
    """Build the node, do its work (which returns the exit status), then tear down."""
    stop = init_node_process(args)
    node: N | None = None
    status = 0
    try:
        node = factory(stop)
        settle_heap()
        status = work(node, stop)
    except AdrlError as err:
        print(f"{name}: error: {err}", flush=True)
        status = 2
    except (Stopped, ExternalShutdownException):
        status = STOPPED_EXIT_CODE
    except BaseException:
        status = 1  # the traceback follows; a teardown that hangs then leaves with 1 too
        raise
    finally:
        with leave_after(TEARDOWN_LIMIT, name, status, "teardown"):
            if node is not None:
                if close is not None:
                    close(node)
                gc.collect()  # an executor left in a reference cycle keeps the node "in use" until collected
                node.destroy_node()
            rclpy.try_shutdown()
    raise SystemExit(status)


def _exit_now(name: str, status: int, what: str, seconds: float) -> None:
    """The node's work is done and its outputs closed, but ``what`` hangs: leave anyway."""
    print(f"{name}: {what} did not finish within {seconds} s; exiting", flush=True)
    os._exit(status)
