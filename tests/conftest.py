"""Shared fixtures: isolated ROS domains so parallel runs and tests never cross-talk."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = Path(sys.executable).parent


@pytest.fixture
def ros_env(worker_domain: int) -> dict[str, str]:
    """Environment for node processes: one ROS domain per test, localhost discovery only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(worker_domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("AMENT_PREFIX_PATH", str(Path(sys.prefix)))
    env["PYTHONUNBUFFERED"] = "1"
    return env


def hold_domain():
    """A ROS domain id held (file lock) against every other adrl run and test suite on this machine."""
    from adrl.runtime.domain_locks import acquire_domain

    domain, lock = acquire_domain(None)
    return domain, lock


@pytest.fixture
def worker_domain():
    domain, lock = hold_domain()
    yield domain
    lock.close()


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """With CI=true a skipped test fails the run, naming why: a ROS, multi-host or low-latency test that
    cannot run on the CI machine means the machine lacks a prerequisite (README), not that all is well."""
    if os.environ.get("CI", "").lower() != "true":
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    skipped = reporter.stats.get("skipped", []) if reporter is not None else []
    if not skipped:
        return
    reporter.ensure_newline()
    for report in skipped:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        reason = reason.removeprefix("Skipped: ")
        reporter.write_line(f"CI=true: a skip is a failure: {report.nodeid}: {reason}", red=True)
    session.exitstatus = pytest.ExitCode.TESTS_FAILED
