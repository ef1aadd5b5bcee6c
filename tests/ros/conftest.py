"""Fixtures for tests that run real nodes as separate processes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from adrl.runtime.launch_config import LaunchConfig


@pytest.fixture
def launch_config(worker_domain: int):
    def make(**kw) -> LaunchConfig:
        base = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "box_pushing.yaml")
        return dataclasses.replace(base, domain_id=worker_domain, record=False, **kw)

    return make
