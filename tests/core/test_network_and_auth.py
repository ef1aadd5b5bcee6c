"""The launch file's network section, --only, and the key files: what is accepted, and one-line refusals."""

from __future__ import annotations

import dataclasses
import os
import struct
from pathlib import Path

import pytest

from adrl.auth import answer_tag_problem, make_keys, read_keys
from adrl.errors import ConfigError
from adrl.maps import resolve_map
from adrl.messages import Wire
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.network import NetworkSpec, discovery_environment, node_names
from adrl.worlds.environment import StateObservation

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("network, said", [
    ({"discovery": "multicast"}, "network.discovery='multicast' is not accepted; accepted are localhost, subnet, "
                                 "static, server"),
    ({"discovery": "static"}, "network.discovery=static needs network.peers"),
    ({"discovery": "static", "peers": ["10.0.0.1", "bad host!"]}, "network.peers entry 'bad host!'"),
    ({"discovery": "subnet", "peers": ["10.0.0.1"]}, "network.peers is only read with discovery: static"),
    ({"discovery": "server", "server": "10.0.0.1"}, "network.server='10.0.0.1' is not HOST:PORT"),
    ({"discovery": "server", "server": "10.0.0.1:70000"}, "is not HOST:PORT"),
    ({"discovery": "localhost", "server": "h:1"}, "network.server is only read with discovery: server"),
    ({"peer_timeout": 0.1}, "network.peer_timeout=0.1 is out of range"),
    ({"transport": "shm"}, "transport"),
])
def test_a_bad_network_section_is_refused_in_one_line(network, said):
    data = {"agents": [{"id": "x"}, {"id": "y"}], "network": network}
    with pytest.raises(ConfigError) as refused:
        LaunchConfig.from_dict(data)
    assert said in str(refused.value) and "\n" not in str(refused.value)


def test_each_discovery_mode_sets_jazzys_variables_and_udp_off_one_host():
    assert discovery_environment(NetworkSpec()) == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert discovery_environment(NetworkSpec("subnet")) == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    assert discovery_environment(NetworkSpec("static", peers=("a", "10.0.0.2"))) == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "a;10.0.0.2",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    assert discovery_environment(NetworkSpec("server", server="ds:11811")) == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT", "ROS_DISCOVERY_SERVER": "ds:11811",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}


def test_the_launcher_replaces_inherited_discovery_settings(monkeypatch):
    from adrl.runtime.node_commands import node_environment

    monkeypatch.setenv("ROS_STATIC_PEERS", "elsewhere")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    env = node_environment(5, [], NetworkSpec())
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and "ROS_STATIC_PEERS" not in env
    assert env["ROS_DOMAIN_ID"] == "5"


def test_only_names_nodes_of_the_run():
    assert node_names(["oracle", "env", "agent:y"], ("x", "y")) == {"oracle", "env", "agent y"}
    with pytest.raises(ConfigError, match="--only 'agent:z' is not a node of this run; accepted are oracle, env or "
                                          r"agent:ID with ID one of \['x', 'y'\]"):
        node_names(["agent:z"], ("x", "y"))


def test_only_needs_the_shared_domain(tmp_path: Path):
    from adrl.runtime.launcher import launch

    config = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    with pytest.raises(ConfigError, match="--only needs domain_id"):
        launch(config, tmp_path / "out", only=("agent:x",))


def test_only_takes_the_key_files_of_the_parties_it_starts_and_no_other(tmp_path: Path):
    from adrl.runtime.launcher import launch

    config = LaunchConfig.from_dict({**LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml").to_dict(),
                                     "domain_id": 7})
    files = make_keys(tmp_path / "keys", config.agent_ids)
    with pytest.raises(ConfigError) as refused:
        launch(config, tmp_path / "out", only=("agent:x",))
    assert str(refused.value) == ("--only agent:x needs the key file of agent:x (--key FILE): make them once with "
                                  "`adrl keys DIR --agents x y` and copy each host its own")
    with pytest.raises(ConfigError) as refused:
        launch(config, tmp_path / "out", only=("agent:x",), keys=(files["agent:x"], files["agent:y"]))
    assert str(refused.value) == (f"--key {files['agent:y']} is agent:y's, and this host starts only agent:x: hand "
                                  f"each host the key files of its own parties")
    with pytest.raises(ConfigError, match="--key is for --only"):
        launch(config, tmp_path / "out", keys=(files["env"],))


def test_an_answer_is_accepted_only_with_its_own_session_key():
    wire = Wire()
    key_x, key_y = bytes(range(32)), bytes(range(1, 33))
    obs = StateObservation(3, 4, (1, 2), 0.0, False, False, ())
    tagged = wire.answer("x", obs, (1,), [], ["x", "y"], key_x)
    assert answer_tag_problem(key_x, tagged) is None
    assert wire.decode(tagged, "adrl_interfaces/msg/ActionComponent").action.tolist() == [1]
    assert answer_tag_problem(key_y, tagged) == "bad_tag", "another agent's key"
    assert answer_tag_problem(key_x, wire.answer("x", obs, (1,), [], ["x", "y"])) == "missing_tag"
    forged = bytearray(tagged)
    forged[30] ^= 1  # any change to the content
    assert answer_tag_problem(key_x, bytes(forged)) == "bad_tag"
    assert answer_tag_problem(key_x, tagged[:-32] + os.urandom(32)) == "bad_tag"
    assert answer_tag_problem(key_x, b"\x00\x01\x00\x00") == "missing_tag"
    assert struct.unpack("<I", tagged[-36:-32]) == (32,)


def test_adrl_keys_writes_one_private_file_per_party_and_never_overwrites(tmp_path: Path, capsys):
    from adrl.cli import main

    folder = tmp_path / "hosts"
    assert main(["keys", str(folder), "--agents", "x", "y"]) == 0
    said = capsys.readouterr().out
    assert "wrote 4 key files" in said and "--only agent:y --key agent-y.key" in said
    assert {p.name: p.stat().st_mode & 0o777 for p in folder.iterdir()} == {
        "env.key": 0o600, "oracle.key": 0o600, "agent-x.key": 0o600, "agent-y.key": 0o600}
    assert read_keys(folder / "agent-y.key").party == "agent:y"
    first = (folder / "env.key").read_text()
    assert main(["keys", str(folder), "--agents", "x", "y"]) != 0
    assert "already holds key files" in capsys.readouterr().err and (folder / "env.key").read_text() == first
    assert main(["keys", str(tmp_path / "k"), "--agents", "x", "x"]) != 0
    assert "--agents x x: accepted are distinct ids" in capsys.readouterr().err


def test_only_and_in_process_do_not_mix(capsys):
    from adrl.cli import main

    assert main(["launch", str(ROOT / "launch" / "box_pushing.yaml"), "--only", "env", "--in-process"]) != 0
    assert "--only starts some of a run's nodes on this host" in capsys.readouterr().err


def test_an_in_process_launch_can_be_watched_live(tmp_path: Path, capsys):
    from adrl.cli import main

    assert main(["launch", str(ROOT / "launch" / "navigation.yaml"), "--in-process", "--episodes", "2",
                 "--foxglove", "127.0.0.1:0", "--out", str(tmp_path / "run")]) == 0
    said = capsys.readouterr().out
    assert "serving Foxglove on ws://127.0.0.1:" in said and (tmp_path / "run" / "run.mcap").exists()


@pytest.mark.parametrize("only, started", [(("agent:x",), ["agent x"]), (("env", "oracle"), ["oracle", "env"]),
                                           (("agent:y", "env"), ["env", "agent y"])])
def test_only_starts_the_named_nodes_with_the_parameters_of_a_full_launch(only: tuple[str, ...], started: list[str],
                                                                          tmp_path: Path):
    """--only starts just the named nodes, each with the params file a full launch writes, byte for byte, so
    hosts started from the same file cannot drift apart."""
    from adrl.runtime.network import node_names
    from adrl.runtime.node_commands import host_nodes

    config = LaunchConfig.load(ROOT / "launch" / "across_hosts.yaml")
    keys = make_keys(tmp_path / "keys", config.agent_ids)
    full = host_nodes(config, tmp_path / "full", None, keys=keys)
    assert [n.name for n in full] == ["oracle", "env", "agent x", "agent y"]
    host = host_nodes(config, tmp_path / "host", node_names(only, config.agent_ids),
                      keys={party: keys[party] for party in only})
    assert [n.name for n in host] == started
    for node in host:
        params = Path(node.command[node.command.index("--params-file") + 1])
        assert params.parent == tmp_path / "host" / "params"
        assert params.read_text().replace(str(tmp_path / "host"), "OUT") == (
            tmp_path / "full" / "params" / params.name).read_text().replace(str(tmp_path / "full"), "OUT")
    env_params = (tmp_path / "full" / "params" / "env.yaml").read_text()
    assert '"peer_timeout": 10.0' in env_params and '"start_timeout": 300.0' in env_params
    for node, party in [("oracle", "oracle"), ("env", "env"), ("agent_x", "agent:x"), ("agent_y", "agent:y")]:
        params = (tmp_path / "full" / "params" / f"{node}.yaml").read_text()
        handed = [p for p, path in keys.items() if str(path.resolve()) in params]
        assert handed == [party], f"{node} is handed its own key file alone, by path, never its content"
        assert read_keys(keys[party]).own.hex() not in params


def test_a_silence_counts_from_the_later_of_the_request_and_the_last_word():
    from adrl.protocol.silence import SilenceWatch

    watch = SilenceWatch(notice_after=1.0, timeout=10.0)
    watch.asked(100.0)
    watch.heard("x", 100.2)
    assert watch.beyond_timeout(["y"], 100.5) is None
    assert watch.heard("y", 100.6) is None, "not long enough to notice"
    watch.asked(101.0)
    assert watch.beyond_timeout(["x"], 104.0) is None  # noticed: silent since 101.0
    assert watch.heard("x", 104.5) == pytest.approx(3.5)
    watch.asked(105.0)
    watch.beyond_timeout(["x"], 106.5)
    assert watch.heard("x", 106.7) == pytest.approx(1.7)
    assert watch.ended["x"] == (2, pytest.approx(3.5)), "the longest silence is kept"
    watch.asked(110.0)
    assert watch.beyond_timeout(["y"], 120.5) == ("y", pytest.approx(10.5))


NOT_FROM_THE_LAUNCH_FILE = {
    # node config field: why the launcher does not set it from the launch file
    ("env", "extra_subscribers"): "readers the tests add (a standalone recorder); env_overrides",
    ("env", "foxglove"): "adrl launch --foxglove, not a launch-file key; env_overrides",
    ("env", "flush_period"): "the recording's chunk period, the recorder's own setting (docs/running.md)",
    ("agent", "register_timeout"): "how long a hand-started agent waits for an environment; the launcher starts both",
}


def test_every_node_config_field_is_set_from_the_launch_file_or_listed_with_why(tmp_path: Path):
    """A field added to a node's config that the launcher does not derive from the launch file fails here:
    the node would run on its own default, which nothing keeps equal to the launch file's."""
    import yaml

    from adrl.runtime.node_commands import host_nodes
    from adrl.runtime.node_configs import AgentNodeConfig, EnvNodeConfig, OracleNodeConfig

    config = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    host_nodes(config, tmp_path, None, keys=make_keys(tmp_path / "keys", config.agent_ids))
    params = {name: next(iter(yaml.safe_load((tmp_path / "params" / f"{file}.yaml").read_text()).values()))
              ["ros__parameters"] for name, file in (("oracle", "oracle"), ("env", "env"), ("agent", "agent_x"))}
    for name, cls in (("oracle", OracleNodeConfig), ("env", EnvNodeConfig), ("agent", AgentNodeConfig)):
        unset = {f.name for f in dataclasses.fields(cls)} - set(params[name])
        assert unset == {field for node, field in NOT_FROM_THE_LAUNCH_FILE if node == name}, (name, unset)


OWN_SETTINGS = {
    # node config: the fields with a default of their own (no launch-file key decides them)
    "oracle": set(), "agent": {"register_timeout"},
    "env": {"extra_subscribers", "foxglove", "flush_period"},
    "recorder": {"output", "run_config", "flush_period"},  # a standalone recorder: no launch starts one
}
OTHER_MEANING = {("recorder", "output"): "the MCAP file to write; a launch file's output is the run folder"}
"""A node's own setting named like a launch-file key of the same type, with why it does not follow it."""


def _launch_keys(config: LaunchConfig) -> set[str]:
    return {f.name for source in (config, config.world, config.network) for f in dataclasses.fields(source)}


def test_a_node_started_by_hand_runs_the_default_launch_file():
    """No node config has a default of its own for what a launch file decides: a node declares its parameters
    with the values its derivation gives for the default launch file, so neither can disagree. A default planted
    in a node config (episodes: int = 100) fails here, whether it equals the launch file's or not."""
    from adrl.runtime.node_commands import (
        agent_config,
        env_config,
        launch_key,
        node_defaults,
        oracle_config,
        recorder_config,
    )
    from adrl.runtime.node_configs import AgentNodeConfig, EnvNodeConfig, OracleNodeConfig, RecorderNodeConfig

    launch = LaunchConfig()
    derived = {"oracle": (OracleNodeConfig, oracle_config(launch)), "env": (EnvNodeConfig, env_config(launch, None)),
               "agent": (AgentNodeConfig, agent_config(launch, launch.agents[0], None)),
               "recorder": (RecorderNodeConfig, recorder_config(launch, None))}
    for name, (cls, config) in derived.items():
        own = {f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}
        assert own == OWN_SETTINGS[name], (name, own)
        shadowed = {key for key in own & _launch_keys(launch) if (name, key) not in OTHER_MEANING}
        assert not shadowed, (name, shadowed)
        assert node_defaults(cls) == config, name
        for f in dataclasses.fields(cls):  # every key of the same name and type (step_timeout: only if watched)
            same = launch_key(launch, f.name, str(f.type))
            if same and f.name not in own and f.name != "step_timeout":
                assert getattr(config, f.name) == same[0], (name, f.name)
    env, agent = node_defaults(EnvNodeConfig), node_defaults(AgentNodeConfig)
    assert (env.episodes, env.seed, env.engine, env.checkpoint_every) == (300, 0, "compiled", 100)
    assert (agent.agent_id, agent.learner) == (launch.agents[0].id, launch.agents[0].learner)
    assert node_defaults(OracleNodeConfig).episodes == launch.episodes
    assert env.step_timeout == 0.0, "unwatched: nothing would restart an environment that ended a silent run"


def test_every_node_config_field_follows_its_launch_file_key():
    """Every value a launch file decides reaches the node config: a launch with no default value anywhere."""
    from adrl.runtime.launch_config import AgentSpec, WorldSpec
    from adrl.runtime.network import NetworkSpec
    from adrl.runtime.node_commands import RunFolder, agent_config, env_config, oracle_config, recorder_config

    launch = LaunchConfig(world=WorldSpec("navigation", "g2", 77), agents=(AgentSpec("a", "sarsa-ad@0.5"),),
                          episodes=9, greedy_every=4, seed=5, run=2, resend_period=0.25,
                          network=NetworkSpec(start_timeout=33.0, peer_timeout=22.0), engine="reference",
                          checkpoint_every=3, step_timeout=11.0)
    folder = RunFolder(Path("/runs/r"), {"env": Path("/runs/r/keys/env.key"), "agent:a": Path("/runs/r/keys/a.key"),
                                         "oracle": Path("/runs/r/keys/oracle.key")}, resume_from=6, watched=True)
    env, agent = env_config(launch, folder), agent_config(launch, launch.agents[0], folder)
    oracle = oracle_config(launch, folder)
    assert (oracle.task, oracle.map, oracle.episodes, oracle.key_file) == ("navigation", "g2", 9,
                                                                          "/runs/r/keys/oracle.key")
    assert (env.task, env.map, env.max_decisions, env.agent_ids) == ("navigation", "g2", 77, ("a",))
    assert (env.episodes, env.greedy_every, env.seed, env.resend_period, env.engine) == (9, 4, 5, 0.25, "reference")
    assert (env.start_timeout, env.peer_timeout, env.checkpoint_every, env.step_timeout) == (33.0, 22.0, 3, 11.0)
    assert (env.output_dir, env.record, env.checkpoint_dir, env.resume_from) == ("/runs/r", "/runs/r/run.mcap",
                                                                                 "/runs/r", 6)
    assert (env.key_file, agent.key_file) == ("/runs/r/keys/env.key", "/runs/r/keys/a.key")
    assert env.checkpoint_hash == agent.checkpoint_hash
    assert (agent.agent_id, agent.learner, agent.seed, agent.run, agent.peer_timeout, agent.engine,
            agent.checkpoint_every, agent.resume_from) == ("a", "sarsa-ad@0.5", 5, 2, 22.0, "reference", 3, 6)
    assert env_config(launch, dataclasses.replace(folder, watched=False)).step_timeout == 0.0
    assert recorder_config(launch, folder).seed == 5
    start = tuple(float(v) for v in resolve_map("g2").start)
    plane = dataclasses.replace(
        launch, world=WorldSpec("continuous-navigation", "g2", 77, start_xy=start, goal_radius=0.75,  # type: ignore[arg-type]
                                robot_radius=0.15, headings=12, step_length=0.5),
        learner=dataclasses.replace(launch.learner, action_scope="everywhere"))
    for node in (env_config(plane, folder), oracle_config(plane, folder)):  # both build the same plane
        assert (node.task, node.start_xy, node.goal_xy, node.goal_radius, node.robot_radius, node.headings,
                node.step_length) == ("continuous-navigation", start, (), 0.75, 0.15, 12, 0.5)
        assert node.plane(resolve_map("g2")) == plane.world.plane(resolve_map("g2"))
    assert env_config(plane, folder).action_scope == "everywhere"


def test_an_experiment_and_a_launch_share_their_run_defaults():
    """The root seed, the engine, the episode cap and the greedy period have one owner each; the episodes are two
    facts: the paper's run length for an experiment, a short distributed run for a launch."""
    from adrl.experiments.config import PAPER_EPISODES, ExperimentConfig

    experiment, launch = ExperimentConfig(), LaunchConfig()
    assert (experiment.seed, experiment.engine, experiment.max_decisions, experiment.greedy_every) == (
        launch.seed, launch.engine, launch.world.max_decisions, launch.greedy_every)
    assert experiment.episodes == PAPER_EPISODES == 10000 and launch.episodes == 300
