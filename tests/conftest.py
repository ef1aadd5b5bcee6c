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
    from adrl.runtime.launcher import acquire_domain

    domain, lock = acquire_domain(None)
    return domain, lock


@pytest.fixture
def worker_domain():
    domain, lock = hold_domain()
    yield domain
    lock.close()
