"""Runs across hosts: each node on its own simulated host (a network namespace), found over the
bridge by each of Jazzy's discovery modes, with the same results as the in-process run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.network import DISCOVERY_SERVER_PORT
from tests.ros.hosts import SimulatedHosts
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
ADRL = str(Path(sys.executable).parent / "adrl")
PARTS = {"oracle": "oracle", "env": "env", "x": "agent:x", "y": "agent:y"}
"""Host name -> the node it runs (``--only``)."""


def write_launch(folder: Path, network: dict, domain: int, episodes: int, **extra: object) -> Path:
    data = yaml.safe_load((ROOT / "launch" / "box_pushing.yaml").read_text())
    data.update(episodes=episodes, domain_id=domain, network=network, record=True, **extra)
    path = folder / "launch.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def start_parts(hosts: SimulatedHosts, launch_file: Path, folder: Path) -> dict[str, subprocess.Popen[str]]:
    """Every host starts its part from the same launch file."""
    return {host: hosts.start(host, [ADRL, "launch", str(launch_file), "--only", node, "--out", str(folder / host)],
                              folder / f"{host}.out")
            for host, node in PARTS.items()}


def wait_all(parts: dict[str, subprocess.Popen[str]], folder: Path, timeout: float) -> None:
    """Every host's launcher ends, and well (its output is in the failure message otherwise)."""
    failed = {}
    for host, process in parts.items():
        try:
            code = process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            code = "timeout"
        if code != 0:
            failed[host] = code
    if failed:
        outputs = {host: (folder / f"{host}.out").read_text()[-1500:] for host in failed}
        raise AssertionError(f"hosts {failed} did not finish well: {outputs}")


@pytest.mark.parametrize("mode", ["subnet", "static", "server"])
def test_a_run_across_four_hosts_equals_the_in_process_run(mode: str, tmp_path: Path, worker_domain: int):
    names = list(PARTS) + (["discovery"] if mode == "server" else [])
    with SimulatedHosts(names) as hosts:
        network: dict[str, object] = {"discovery": mode}
        server = None
        if mode == "static":
            network["peers"] = [hosts.hosts[h].address for h in PARTS]
        if mode == "server":
            address = hosts.hosts["discovery"].address
            network["server"] = f"{address}:{DISCOVERY_SERVER_PORT}"
            server = hosts.start("discovery", [ADRL, "discovery-server", "--listen", address], tmp_path / "ds.out")
        launch_file = write_launch(tmp_path, network, worker_domain, episodes=20)
        try:
            wait_all(start_parts(hosts, launch_file, tmp_path), tmp_path, timeout=300)
        finally:
            if server is not None:
                server.terminate()
                server.wait(timeout=30)
    config = LaunchConfig.load(launch_file)
    assert distributed_rows(tmp_path / "env") == in_process_rows(config)
    assert (tmp_path / "env" / "run.mcap").exists() and not (tmp_path / "x" / "run.mcap").exists(), \
        "the environment's host writes the recording, the others keep their logs"
    assert (tmp_path / "x" / "logs" / "agent_x.log").exists()
