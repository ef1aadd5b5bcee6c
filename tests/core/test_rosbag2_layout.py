"""adrl's recordings against a bag written by rosbag2 itself (tests/fixtures/rosbag2-jazzy, copied unchanged)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
import yaml
from mcap.reader import make_reader

from adrl.cli import main
from adrl.errors import LogError
from adrl.logs.in_process import record_in_process
from adrl.logs.reader import read_info, repair
from adrl.logs.rosbag2 import BAG_METADATA_FILE, DURATION_INFINITE, RECORD_NAME
from adrl.runtime.launch_config import LaunchConfig

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "tests" / "fixtures" / "rosbag2-jazzy" / "only_topics.mcap"
POLICIES = {
    "history": {"system_default", "keep_last", "keep_all"},
    "reliability": {"system_default", "reliable", "best_effort"},
    "durability": {"system_default", "transient_local", "volatile"},
    "liveliness": {"system_default", "automatic", "manual_by_topic"},
}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bag")
    config = dataclasses.replace(LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml"), episodes=6, seed=1)
    record_in_process(config, out / "run.mcap")
    return out


def record_and_channels(path: Path) -> tuple[dict[str, Any], dict[str, dict[str, str]]]:
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        records = [m for m in reader.iter_metadata() if m.name == RECORD_NAME]
        channels = {c.topic: dict(c.metadata) for c in reader.get_summary().channels.values()}
    assert records, "a rosbag2 record (rosbag2 itself writes one at open and one at close; the last counts)"
    return yaml.safe_load(records[-1].metadata["serialized_metadata"]), channels


def keys(node: Any) -> Any:
    """The key structure of a YAML node: mappings by their keys, lists by their first element."""
    if isinstance(node, dict):
        return {k: keys(v) for k, v in node.items()}
    if isinstance(node, list):
        return [keys(node[0])] if node else []
    return None


def decode_like_rosbag2(node: dict[str, Any]) -> dict[str, Any]:
    """The field accesses of rosbag2's YAML::convert<BagMetadata>::decode (jazzy), with their types."""
    def integer(value: Any) -> int:
        assert isinstance(value, int) and not isinstance(value, bool), value
        return value

    def text(value: Any) -> str:
        assert isinstance(value, str), value
        return value

    version = integer(node["version"])
    topics = []
    for entry in node["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        profiles = meta["offered_qos_profiles"]
        if version >= 9:  # a YAML list of profiles with string policies
            for profile in profiles:
                for policy, accepted in POLICIES.items():
                    assert text(profile[policy]) in accepted, (policy, profile[policy])
                integer(profile["depth"])
                for duration in ("deadline", "lifespan", "liveliness_lease_duration"):
                    integer(profile[duration]["sec"]), integer(profile[duration]["nsec"])
        else:  # version 8: the channel's YAML text
            text(profiles)
        topics.append((text(meta["name"]), text(meta["type"]), text(meta["serialization_format"]),
                       text(meta["type_description_hash"]), integer(entry["message_count"])))
    files = [(text(f["path"]), integer(f["starting_time"]["nanoseconds_since_epoch"]),
              integer(f["duration"]["nanoseconds"]), integer(f["message_count"])) for f in node["files"]]
    return {
        "version": version, "storage_identifier": text(node["storage_identifier"]),
        "duration": integer(node["duration"]["nanoseconds"]),
        "starting_time": integer(node["starting_time"]["nanoseconds_since_epoch"]),
        "message_count": integer(node["message_count"]), "topics": topics,
        "relative_file_paths": [text(p) for p in node["relative_file_paths"]],
        "compression": (text(node["compression_format"]), text(node["compression_mode"])), "files": files,
        "ros_distro": text(node["ros_distro"]),
    }


def test_the_rosbag2_record_has_the_fixtures_keys_and_no_wrapper(recorded: Path):
    ours, _ = record_and_channels(recorded / "run.mcap")
    theirs, _ = record_and_channels(FIXTURE)
    assert "rosbag2_bagfile_information" not in ours
    assert keys(ours) == {**keys(theirs), "topics_with_message_count": [{"topic_metadata": {
        **keys(theirs)["topics_with_message_count"][0]["topic_metadata"],
        # version 9 writes the profiles as a list (the fixture is version 8: a string)
        "offered_qos_profiles": [keys(yaml.safe_load(
            theirs["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"])[0])],
    }, "message_count": None}]}
    decoded = decode_like_rosbag2(ours)
    decode_like_rosbag2(theirs)
    info = read_info(recorded / "run.mcap")
    assert decoded["version"] == 9 and decoded["storage_identifier"] == "mcap"
    assert decoded["message_count"] == info.message_count
    assert {t[0]: t[4] for t in decoded["topics"]} == {t: n for t, (_, n) in info.topics.items()}
    assert all(t[3].startswith("RIHS01_") and len(t[3]) == 71 for t in decoded["topics"])
    assert decoded["relative_file_paths"] == ["run.mcap"]


def test_channels_carry_qos_and_type_hash_like_rosbag2(recorded: Path):
    _, ours = record_and_channels(recorded / "run.mcap")
    _, theirs = record_and_channels(FIXTURE)
    reference = next(iter(theirs.values()))
    for topic, metadata in ours.items():
        assert set(metadata) == set(reference), topic
        profile = yaml.safe_load(metadata["offered_qos_profiles"])[0]
        assert set(profile) == set(yaml.safe_load(reference["offered_qos_profiles"])[0])
        assert profile["deadline"] == profile["lifespan"] == DURATION_INFINITE == {"sec": 9223372036,
                                                                                   "nsec": 854775807}
    assert ours["/adrl/map"]["topic_type_hash"] == \
        "RIHS01_8d348150c12913a31ee0ec170fbf25089e4745d17035792a1ba94d6f0bc0cfc7", "nav_msgs' own hash"


def test_the_run_folder_is_a_bag_directory(recorded: Path):
    from rosbags.rosbag2 import Reader

    wrapped = yaml.safe_load((recorded / BAG_METADATA_FILE).read_text())
    assert set(wrapped) == {"rosbag2_bagfile_information"}
    assert wrapped["rosbag2_bagfile_information"] == record_and_channels(recorded / "run.mcap")[0]
    with Reader(recorded) as reader:
        assert reader.message_count == read_info(recorded / "run.mcap").message_count
        assert {c.topic for c in reader.connections} == set(read_info(recorded / "run.mcap").topics)
        assert sum(1 for _ in reader.messages()) == reader.message_count


def test_info_shows_what_ros2_bag_info_shows(recorded: Path, capsys):
    assert main(["info", str(recorded / "run.mcap")]) == 0
    out = capsys.readouterr().out
    for field in ("Bag size:", "Storage id:        mcap", "Duration:", "Start:", "End:", "Messages:",
                  "Topic: /adrl/state", "Count:", "Serialization Format: cdr"):
        assert field in out, field


def test_a_repaired_file_keeps_a_rosbag2_record_of_what_was_kept(recorded: Path, tmp_path: Path):
    cut = tmp_path / "cut.mcap"
    whole = (recorded / "run.mcap").read_bytes()
    cut.write_bytes(whole[: len(whole) * 2 // 3])
    report = repair(cut)
    record, _ = record_and_channels(report.output)
    assert not report.complete and "()" not in str(report)
    assert decode_like_rosbag2(record)["message_count"] == sum(report.kept.values()) > 0


@pytest.mark.parametrize("make, args, said", [
    (lambda d: d, [], "is a folder; pass the MCAP file to repair"),
    (lambda d: d / "run.mcap", ["-o", "/nonexistent/dir/x.mcap"], "cannot write the repaired file"),
])
def test_repair_refuses_bad_paths_in_one_line(recorded: Path, capsys, make, args, said):
    assert main(["repair", str(make(recorded)), *args]) == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1


def test_a_repair_that_keeps_nothing_fails(recorded: Path, tmp_path: Path):
    cut = tmp_path / "head.mcap"
    cut.write_bytes((recorded / "run.mcap").read_bytes()[:40])
    with pytest.raises(LogError, match="no complete message could be recovered"):
        repair(cut)


def test_plot_says_when_logs_differ_in_length(recorded: Path, tmp_path: Path, capsys):
    longer = tmp_path / "long"
    config = dataclasses.replace(LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml"), episodes=9, seed=1)
    record_in_process(config, longer / "run.mcap")
    assert main(["plot", str(recorded / "run.mcap"), str(longer / "run.mcap"), "--out", str(tmp_path / "c.png")]) == 0
    assert "the logs hold 6, 9 episodes; plotting the first 6 of each" in capsys.readouterr().out
