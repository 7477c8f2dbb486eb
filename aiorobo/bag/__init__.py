"""Bags: record live topics to rosbag2-style MCAP, read them back, play them, inspect them.

- :func:`record` (an async context manager over a running node),
- :func:`read` / :func:`read_raw` (iterate messages with topic and time filters),
- :func:`play` / :class:`Player` (faithful timing, QoS as recorded, ``/clock``),
- :func:`info` (``ros2 bag info``), :func:`reindex` (recover after a crash).
"""

from __future__ import annotations

from aiorobo.bag._errors import BagError as BagError
from aiorobo.bag._info import BagInfo as BagInfo
from aiorobo.bag._info import format_info as format_info
from aiorobo.bag._info import info as info
from aiorobo.bag._metadata import BagMetadata as BagMetadata
from aiorobo.bag._metadata import FileInfo as FileInfo
from aiorobo.bag._metadata import TopicInfo as TopicInfo
from aiorobo.bag._player import PlaybackStatus as PlaybackStatus
from aiorobo.bag._player import Player as Player
from aiorobo.bag._player import PlaySummary as PlaySummary
from aiorobo.bag._player import play as play
from aiorobo.bag._qos_yaml import adapt_qos as adapt_qos
from aiorobo.bag._reader import Bag as Bag
from aiorobo.bag._reader import BagMessage as BagMessage
from aiorobo.bag._reader import TopicSchema as TopicSchema
from aiorobo.bag._reader import read as read
from aiorobo.bag._reader import read_raw as read_raw
from aiorobo.bag._recorder import Recorder as Recorder
from aiorobo.bag._recorder import RecordSummary as RecordSummary
from aiorobo.bag._recorder import record as record
from aiorobo.bag._recorder import type_definition as type_definition
from aiorobo.bag._reindex import ReindexReport as ReindexReport
from aiorobo.bag._reindex import reindex as reindex
from aiorobo.bag._writer import BagWriter as BagWriter

__all__ = [
    "Bag",
    "BagError",
    "BagInfo",
    "BagMessage",
    "BagMetadata",
    "BagWriter",
    "FileInfo",
    "PlaySummary",
    "PlaybackStatus",
    "Player",
    "RecordSummary",
    "Recorder",
    "ReindexReport",
    "TopicInfo",
    "TopicSchema",
    "adapt_qos",
    "format_info",
    "info",
    "play",
    "read",
    "read_raw",
    "record",
    "reindex",
    "type_definition",
]
