"""ROS 2's DDS mapping of names, types, request headers and USER_DATA (pure, no DDS import).

The facts, as rmw_cyclonedds_cpp writes them:

- a topic ``/chatter`` is the DDS topic ``rt/chatter``; a service ``/add`` is the request topic
  ``rq/addRequest`` and the reply topic ``rr/addReply``;
- a type ``std_msgs/msg/String`` is ``std_msgs::msg::dds_::String_`` (the naming rmw_zenoh
  shares: :mod:`aiorobo.transport._type_names`); a service's request and
  response are ``pkg::srv::dds_::Name_Request_`` and ``..._Response_``;
- every request and reply carries a 16-byte header in front of its CDR body: the client's
  64-bit id (the instance handle of its request writer) and a 64-bit sequence number;
- endpoints carry ``typehash=RIHS01_<hex>;`` in USER_DATA (clients and services also
  ``clientid=`` / ``serviceid=``), participants ``enclave=<enclave>;``.
"""

from __future__ import annotations

import struct

from aiorobo.transport._type_names import dds_type_name, ros_type_name

__all__ = [
    "DISCOVERY_TOPIC",
    "REQUEST_HEADER",
    "TopicRole",
    "dds_type_name",
    "format_user_data",
    "parse_user_data",
    "reply_topic",
    "request_topic",
    "ros_type_name",
    "split_dds_topic",
    "topic_name",
]

#: the topic every ROS 2 participant publishes its nodes on (no ``rt/`` prefix)
DISCOVERY_TOPIC = "ros_discovery_info"
#: the request header: client id (u64), sequence number (i64), little endian, after the
#: 4-byte encapsulation header
REQUEST_HEADER = struct.Struct("<Qq")


def topic_name(fq_name: str) -> str:
    """The DDS topic of a ROS topic: ``/chatter`` -> ``rt/chatter``."""
    return "rt" + fq_name


def request_topic(fq_service: str) -> str:
    """The DDS topic of a service's requests: ``/add`` -> ``rq/addRequest``."""
    return f"rq{fq_service}Request"


def reply_topic(fq_service: str) -> str:
    """The DDS topic of a service's replies: ``/add`` -> ``rr/addReply``."""
    return f"rr{fq_service}Reply"


class TopicRole:
    """What a DDS topic is in the ROS graph (see :func:`split_dds_topic`)."""

    TOPIC = "topic"
    REQUEST = "request"
    REPLY = "reply"


def split_dds_topic(dds_topic: str, dds_type: str) -> tuple[str, str, str] | None:
    """``(role, ROS name, ROS type)`` of a DDS topic, or None when it is not a ROS one.

    For requests and replies the type is the service's (``pkg/srv/Name``), without the
    ``_Request``/``_Response`` suffix.
    """
    ros_type = ros_type_name(dds_type)
    if not ros_type:
        return None
    if dds_topic.startswith("rt/"):
        return TopicRole.TOPIC, dds_topic[2:], ros_type
    for prefix, suffix, type_suffix, role in (
        ("rq/", "Request", "_Request", TopicRole.REQUEST),
        ("rr/", "Reply", "_Response", TopicRole.REPLY),
    ):
        if dds_topic.startswith(prefix) and dds_topic.endswith(suffix):
            name = dds_topic[2 : -len(suffix)]
            if ros_type.endswith(type_suffix) and len(name) > 1:
                return role, name, ros_type[: -len(type_suffix)]
    return None


def format_user_data(**entries: str) -> bytes:
    """USER_DATA as rmw writes it: ``key=value;`` for each entry, in order."""
    return "".join(f"{key}={value};" for key, value in entries.items()).encode()


def parse_user_data(data: bytes | None) -> dict[str, str]:
    """The ``key=value;`` entries of a USER_DATA value (malformed entries are skipped)."""
    if not data:
        return {}
    text = data.decode("utf-8", "replace")
    entries: dict[str, str] = {}
    for item in text.split(";"):
        key, sep, value = item.partition("=")
        if sep and key:
            entries[key.strip()] = value
    return entries
