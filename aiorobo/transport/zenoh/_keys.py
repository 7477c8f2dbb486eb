"""rmw_zenoh's data key expressions and name mangling (pure, no zenoh import).

A topic or service key is ``<domain>/<name without its leading '/'>/<dds type>/<type hash>``,
where the DDS-style type name is ``<pkg>::<kind>::dds_::<Name>_`` (ROS 2's DDS naming, shared
with the DDS transport: :mod:`aiorobo.transport._type_names`).
"""

from __future__ import annotations

from aiorobo.transport._type_names import dds_type_name, ros_type_name

__all__ = [
    "data_key",
    "dds_type_name",
    "demangle",
    "mangle",
    "ros_type_name",
    "strip_name",
]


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
