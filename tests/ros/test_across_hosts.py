"""Runs across hosts: each node on its own simulated host (a network namespace), found over the
bridge by each of Jazzy's discovery modes, with the same results as the in-process run."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from adrl.api import launch
from adrl.auth import make_keys
from adrl.logs.reader import read_info
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import episodes_done
from adrl.runtime.network import DISCOVERY_SERVER_PORT
from tests.ros.hosts import SimulatedHosts
from tests.ros.runs import distributed_rows, in_process_rows, wait_for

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
    """Every host starts its part from the same launch file, with its own party's key file alone."""
    keys = make_keys(folder / "keys", [party[len("agent:"):] for party in PARTS.values() if party.startswith("agent:")])
    return {host: hosts.start(host, [ADRL, "launch", str(launch_file), "--only", node, "--out", str(folder / host),
                                     "--key", str(keys[node])], folder / f"{host}.out")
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
                server.wait(timeout=120)
                left = subprocess.run(["pgrep", "-f", f"fast-discovery-server .*-l {address} "], capture_output=True)
                assert left.returncode == 1, "stopping `adrl discovery-server` stops the server it runs"
    config = LaunchConfig.load(launch_file)
    in_process = launch(config, tmp_path / "in-process", in_process=True)
    assert (tmp_path / "env" / "episodes.csv").read_bytes() == (in_process.out / "episodes.csv").read_bytes()
    assert (tmp_path / "env" / "run.mcap").exists() and not (tmp_path / "x" / "run.mcap").exists(), \
        "the environment's host writes the recording, the others keep their logs"
    assert (tmp_path / "x" / "logs" / "agent_x.log").exists()


def diagnostics_notes(recording: Path) -> dict[str, str]:
    from mcap.reader import make_reader

    from adrl.messages import Wire

    wire, notes = Wire(), {}
    with open(recording, "rb") as handle:
        for _, _channel, message in make_reader(handle).iter_messages(topics=["/diagnostics"]):
            for status in wire.decode(message.data, "diagnostic_msgs/msg/DiagnosticArray").status:
                notes.update({kv.key: kv.value for kv in status.values})
    return notes


def test_a_three_second_partition_of_an_agent_is_survived_and_reported(tmp_path: Path, worker_domain: int):
    with SimulatedHosts(list(PARTS)) as hosts:
        launch_file = write_launch(tmp_path, {"discovery": "subnet"}, worker_domain, episodes=60)
        parts = start_parts(hosts, launch_file, tmp_path)
        wait_for(lambda: episodes_done(tmp_path / "env") >= 5, timeout=120, what="5 episodes before the cut")
        hosts.cut("x")
        time.sleep(3.0)
        hosts.restore("x")
        wait_all(parts, tmp_path, timeout=300)
    config = LaunchConfig.load(launch_file)
    assert distributed_rows(tmp_path / "env") == in_process_rows(config), "the same results as without the cut"
    said = (tmp_path / "env.out").read_text()
    assert "agent 'x' on x was silent for" in said, "the launcher names the agent, its host and the silence"
    silence = diagnostics_notes(tmp_path / "env" / "run.mcap")["silence of agent x"]  # "longest 3.1 s of 1 (on x)"
    assert silence.startswith("longest ") and silence.endswith("(on x)") and float(silence.split()[1]) >= 2.5, \
        silence


def test_a_partition_beyond_peer_timeout_stops_the_run_cleanly(tmp_path: Path, worker_domain: int):
    peer_timeout = 4.0
    with SimulatedHosts(list(PARTS)) as hosts:
        launch_file = write_launch(tmp_path, {"discovery": "subnet", "peer_timeout": peer_timeout}, worker_domain,
                                   episodes=100000)
        parts = start_parts(hosts, launch_file, tmp_path)
        try:
            wait_for(lambda: episodes_done(tmp_path / "env") >= 5, timeout=120, what="5 episodes before the cut")
            hosts.cut("y")
            wait_for(lambda: "has been silent" in (tmp_path / "env.out").read_text(), timeout=peer_timeout + 300,
                     what="the environment to notice", period=0.05)
            assert parts["env"].wait(timeout=120) != 0, "the run did not complete: the launcher says so"
        finally:
            for process in parts.values():
                if process.poll() is None:
                    process.terminate()
                    process.wait(timeout=60)
    said = (tmp_path / "env.out").read_text()
    assert "agent 'y' on y has been silent for" in said and f"peer_timeout {peer_timeout} s" in said
    silent_for = float(re.search(r"agent 'y' on y has been silent for ([0-9.]+) s", said)[1])  # type: ignore[index]
    assert silent_for >= peer_timeout, f"stopped after {silent_for} s of silence, before peer_timeout {peer_timeout} s"
    assert read_info(tmp_path / "env" / "run.mcap").topics["/adrl/episode"][1] == episodes_done(tmp_path / "env"), \
        "the recording is closed, readable, and holds every finished episode"
