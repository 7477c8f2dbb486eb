"""rosbag2's bag metadata: ``metadata.yaml`` and the ``rosbag2`` MCAP metadata record.

The same BagMetadata YAML (version 9, Jazzy) goes into ``metadata.yaml`` (under the
``rosbag2_bagfile_information`` key) and, without that key, into the ``serialized_metadata``
entry of each file's ``rosbag2`` metadata record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from aiorobo.bag._qos_yaml import parse_qos_profiles, qos_to_dict
from aiorobo.qos import QoS

__all__ = [
    "METADATA_FILE",
    "METADATA_VERSION",
    "BagMetadata",
    "FileInfo",
    "TopicInfo",
    "read_metadata_yaml",
]

METADATA_FILE = "metadata.yaml"
METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
_DUMPER: Any = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(slots=True)
class TopicInfo:
    """One topic of a bag: name, type, serialization format, QoS, hash and message count."""

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[QoS] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0


@dataclass(slots=True)
class FileInfo:
    """One storage file of a bag: path (relative), first log time, duration, count."""

    path: str
    starting_time: int = 0
    duration: int = 0
    message_count: int = 0


@dataclass(slots=True)
class BagMetadata:
    """What ``ros2 bag info`` shows and ``metadata.yaml`` holds."""

    topics: list[TopicInfo] = field(default_factory=list)
    files: list[FileInfo] = field(default_factory=list)
    starting_time: int = 0  #: ns since the epoch (first log time)
    duration: int = 0  #: ns
    storage_identifier: str = "mcap"
    compression_format: str = ""
    compression_mode: str = ""
    ros_distro: str = ROS_DISTRO
    version: int = METADATA_VERSION

    @property
    def message_count(self) -> int:
        """Messages over every topic."""
        return sum(t.message_count for t in self.topics)

    @property
    def end_time(self) -> int:
        """The last log time, ns since the epoch."""
        return self.starting_time + self.duration

    def to_dict(self) -> dict[str, Any]:
        """The BagMetadata mapping (without the ``rosbag2_bagfile_information`` key)."""
        return {
            "version": self.version,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": self.duration},
            "starting_time": {"nanoseconds_since_epoch": self.starting_time},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": [qos_to_dict(q) for q in t.offered_qos_profiles],
                        "type_description_hash": t.type_description_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self.topics
            ],
            "compression_format": self.compression_format,
            "compression_mode": self.compression_mode,
            "relative_file_paths": [f.path for f in self.files],
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": f.starting_time},
                    "duration": {"nanoseconds": f.duration},
                    "message_count": f.message_count,
                }
                for f in self.files
            ],
            "custom_data": None,
            "ros_distro": self.ros_distro,
        }

    def serialized(self) -> str:
        """The ``serialized_metadata`` text of the ``rosbag2`` MCAP record."""
        return str(yaml.dump(self.to_dict(), Dumper=_DUMPER, sort_keys=False))

    def write_yaml(self, directory: Path) -> Path:
        """Write ``directory/metadata.yaml`` atomically and return its path."""
        path = directory / METADATA_FILE
        text = yaml.dump(
            {"rosbag2_bagfile_information": self.to_dict()}, Dumper=_DUMPER, sort_keys=False
        )
        tmp = path.with_suffix(".yaml.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
        return path

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> BagMetadata:
        """Parse a BagMetadata mapping (any version; unknown keys are ignored)."""
        topics = []
        for entry in data.get("topics_with_message_count") or []:
            meta = entry.get("topic_metadata") or {}
            topics.append(
                TopicInfo(
                    name=str(meta.get("name", "")),
                    type=str(meta.get("type", "")),
                    serialization_format=str(meta.get("serialization_format", "cdr")),
                    offered_qos_profiles=parse_qos_profiles(meta.get("offered_qos_profiles")),
                    type_description_hash=str(meta.get("type_description_hash") or ""),
                    message_count=int(entry.get("message_count", 0)),
                )
            )
        files = [
            FileInfo(
                path=str(f.get("path", "")),
                starting_time=int((f.get("starting_time") or {}).get("nanoseconds_since_epoch", 0)),
                duration=int((f.get("duration") or {}).get("nanoseconds", 0)),
                message_count=int(f.get("message_count", 0)),
            )
            for f in data.get("files") or []
        ]
        if not files:
            files = [FileInfo(path=str(p)) for p in data.get("relative_file_paths") or []]
        return cls(
            topics=topics,
            files=files,
            starting_time=int((data.get("starting_time") or {}).get("nanoseconds_since_epoch", 0)),
            duration=int((data.get("duration") or {}).get("nanoseconds", 0)),
            storage_identifier=str(data.get("storage_identifier", "mcap")),
            compression_format=str(data.get("compression_format") or ""),
            compression_mode=str(data.get("compression_mode") or ""),
            ros_distro=str(data.get("ros_distro") or data.get("ROS_DISTRO") or ""),
            version=int(data.get("version", METADATA_VERSION)),
        )


def read_metadata_yaml(directory: Path) -> BagMetadata | None:
    """The metadata of a bag directory, or None if it has no readable ``metadata.yaml``."""
    path = directory / METADATA_FILE
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_LOADER)
    except (OSError, yaml.YAMLError):
        return None
    if not isinstance(data, dict) or "rosbag2_bagfile_information" not in data:
        return None
    return BagMetadata.from_dict(data["rosbag2_bagfile_information"])
