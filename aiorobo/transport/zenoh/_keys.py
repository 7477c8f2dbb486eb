"""rmw_zenoh's data key expressions and name mangling (pure, no zenoh import).

A topic or service key is ``<domain>/<name without its leading '/'>/<dds type>/<type hash>``,
where the DDS-style type name is ``<pkg>::<kind>::dds_::<Name>_``.
"""

from __future__ import annotations

__all__ = [
    "data_key",
    "dds_type_name",
    "demangle",
    "mangle",
    "ros_type_name",
    "strip_name",
]


def dds_type_name(ros_type: str) -> str:
    """``std_msgs/msg/String`` -> ``std_msgs::msg::dds_::String_``."""
    parts = ros_type.split("/")
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"not a ROS type name of the form pkg/kind/Name: {ros_type!r}")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str:
    """``std_msgs::msg::dds_::String_`` -> ``std_msgs/msg/String`` ('' if not of that form)."""
    parts = dds_type.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_") or len(parts[3]) < 2:
        return ""
    if not parts[0] or not parts[1]:
        return ""
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def strip_name(fq_name: str) -> str:
    """A fully qualified name without one leading and one trailing ``/``."""
    if fq_name.startswith("/"):
        fq_name = fq_name[1:]
    if fq_name.endswith("/"):
        fq_name = fq_name[:-1]
    return fq_name


def data_key(domain_id: int, fq_name: str, dds_type: str, type_hash: str) -> str:
    """The key publishers, subscribers, queryables and queriers of ``fq_name`` use."""
    return f"{domain_id}/{strip_name(fq_name)}/{dds_type}/{type_hash}"


def mangle(name: str) -> str:
    """A name as one liveliness-token chunk: every ``/`` becomes ``%`` (``/`` -> ``%``)."""
    return name.replace("/", "%")


def demangle(chunk: str) -> str:
    """The inverse of :func:`mangle`."""
    return chunk.replace("%", "/")
