"""rosbag2's own metadata, exactly as rosbag2 (Jazzy, metadata version 9) writes it.

Two places hold it, as in a bag that ``ros2 bag record`` writes:
- the MCAP file's ``rosbag2`` metadata record: ``serialized_metadata`` is the
  BagMetadata YAML itself, with no wrapper (rosbag2_storage_mcap reads it with
  ``YAML::convert<BagMetadata>::decode(YAML::Load(serialized_metadata))``);
- ``metadata.yaml`` of the bag directory, the same mapping under
  ``rosbag2_bagfile_information:``, so the run folder is a bag directory.

Channels carry ``offered_qos_profiles`` (a YAML list of QoS profiles, policies as
strings since version 9, infinite durations as rmw's {9223372036, 854775807})
and ``topic_type_hash`` (the RIHS01 hash from the interface's type-description
JSON). The shapes follow rosbag2_storage/include/rosbag2_storage/yaml.hpp and
rosbag2_storage/src/rosbag2_storage/qos.cpp on the jazzy branch.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ..msgdefs import normalise, prefixes
from ..names import BAG_METADATA_FILE

RECORD_NAME = "rosbag2"
"""Name of the MCAP metadata record rosbag2 reads."""
METADATA_VERSION = 9
DURATION_INFINITE = {"sec": 9223372036, "nsec": 854775807}
"""RMW_DURATION_INFINITE as rosbag2 writes it."""
NO_MESSAGES_START = 9223372036854775807
"""rosbag2's starting time of a bag without messages (time_point::max)."""


def qos_profile(reliability: str = "reliable", durability: str = "volatile", depth: int = 1000,
                history: str = "keep_all") -> dict[str, Any]:
    """One offered QoS profile, keys in rosbag2's order."""
    return {
        "history": history, "depth": depth, "reliability": reliability, "durability": durability,
        "deadline": dict(DURATION_INFINITE), "lifespan": dict(DURATION_INFINITE), "liveliness": "automatic",
        "liveliness_lease_duration": dict(DURATION_INFINITE), "avoid_ros_namespace_conventions": False,
    }


def qos_yaml(**policies: Any) -> str:
    """The ``offered_qos_profiles`` channel metadata: a YAML list of one profile."""
    return yaml.safe_dump([qos_profile(**policies)], sort_keys=False)


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of an installed interface ('' when its type description is not installed)."""
    package, name = normalise(type_name)
    for prefix in prefixes():
        path = prefix / "share" / package / "msg" / f"{name}.json"
        if path.is_file():
            for entry in json.loads(path.read_text()).get("type_hashes", []):
                if entry.get("type_name") == f"{package}/msg/{name}":
                    return str(entry.get("hash_string", ""))
    return ""


@dataclass(frozen=True)
class TopicRecord:
    """What rosbag2 keeps of one topic of a bag."""

    name: str
    type: str
    offered_qos_profiles: str
    """The channel's YAML text."""
    type_description_hash: str
    message_count: int


def bag_metadata(file_name: str, topics: list[TopicRecord], first_ns: int, last_ns: int) -> dict[str, Any]:
    """The BagMetadata mapping (version 9) of a one-file bag."""
    count = sum(t.message_count for t in topics)
    start = first_ns if count else NO_MESSAGES_START
    duration = {"nanoseconds": max(0, last_ns - first_ns) if count else 0}
    return {
        "version": METADATA_VERSION, "storage_identifier": "mcap", "duration": duration,
        "starting_time": {"nanoseconds_since_epoch": start}, "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": yaml.safe_load(t.offered_qos_profiles) or [],
                                "type_description_hash": t.type_description_hash},
             "message_count": t.message_count}
            for t in topics
        ],
        "compression_format": "", "compression_mode": "", "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start}, "duration": dict(duration),
                   "message_count": count}],
        "custom_data": None, "ros_distro": "jazzy",
    }


def record_text(metadata: dict[str, Any]) -> str:
    """``serialized_metadata`` of the MCAP record: the mapping itself, no wrapper."""
    return yaml.safe_dump(metadata, sort_keys=False)


def write_bag_directory_file(mcap_path: Path, metadata: dict[str, Any]) -> Path:
    """metadata.yaml beside the MCAP file, with its wrapper, as ``ros2 bag record`` leaves it."""
    path = mcap_path.parent / BAG_METADATA_FILE
    path.write_text(yaml.safe_dump({"rosbag2_bagfile_information": metadata}, sort_keys=False))
    return path
