"""ROS 2's DDS-style type names, which both ROS 2's DDS mapping and rmw_zenoh's key expressions
carry (pure, no transport import): ``std_msgs/msg/String`` is ``std_msgs::msg::dds_::String_``.
"""

from __future__ import annotations

__all__ = ["dds_type_name", "ros_type_name"]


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
