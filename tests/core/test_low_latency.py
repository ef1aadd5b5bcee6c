"""The opt-in CPU wake-up latency request of distributed runs (adrl/runtime/low_latency.py)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import pytest

from adrl.errors import ConfigError
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.low_latency import CPU_LATENCY_FILE, LATENCY_BOUND_US, cpu_latency_request, current_bound_us
from adrl.runtime.supervision import launch_hash

needs_pm_qos = pytest.mark.skipif(not os.access(CPU_LATENCY_FILE, os.W_OK),
                                  reason=f"{CPU_LATENCY_FILE} is not writable here (needs root and PM QoS)")


@needs_pm_qos
def test_the_request_holds_the_bound_while_the_block_runs_and_drops_it_after() -> None:
    before = current_bound_us()
    with cpu_latency_request(True) as said:
        assert current_bound_us() == LATENCY_BOUND_US
        assert said is not None and "held at 0 us" in said
    assert current_bound_us() == before


@needs_pm_qos
def test_the_bound_is_dropped_when_the_block_raises() -> None:
    before = current_bound_us()
    with pytest.raises(KeyError), cpu_latency_request(True):
        raise KeyError("a run that failed")
    assert current_bound_us() == before


def test_not_wanted_asks_nothing(tmp_path: Path) -> None:
    with cpu_latency_request(False, str(tmp_path / "absent")) as said:
        assert said is None


def test_a_machine_without_the_interface_gets_one_line_and_the_block_still_runs(tmp_path: Path) -> None:
    ran = []
    with cpu_latency_request(True, str(tmp_path / "no-such-device")) as said:
        ran.append(True)
    assert ran == [True]
    assert said is not None and "\n" not in said and "the run goes on" in said and "no-such-device" in said


def test_low_latency_changes_no_number_so_checkpoints_keep_their_hash() -> None:
    config = LaunchConfig()
    assert launch_hash(dataclasses.replace(config, low_latency=True)) == launch_hash(config)
    assert launch_hash(dataclasses.replace(config, seed=1)) != launch_hash(config)


def test_the_launch_file_key_is_typed() -> None:
    assert LaunchConfig.from_dict({"agents": [{"id": "x"}, {"id": "y"}], "low_latency": True}).low_latency
    with pytest.raises(ConfigError, match="low_latency"):
        LaunchConfig.from_dict({"agents": [{"id": "x"}, {"id": "y"}], "low_latency": "fast"})
