"""Conversions: Time/Duration arithmetic, and numpy views of Image and PointCloud2 messages.

``builtin_interfaces/msg/Time`` and ``Duration`` are generated with :class:`TimeMixin` and
:class:`DurationMixin` (defined beside the message base; re-exported here), so they have
``to_seconds()``, ``from_seconds()``, ``nanoseconds``, datetime/timedelta conversions, ``+``,
``-`` and ordering. :func:`image_to_numpy`, :func:`numpy_to_image`, :func:`pointcloud2_to_numpy`
and :func:`numpy_to_pointcloud2` convert sensor messages without copying when the layout
allows; they find the message classes by name (:func:`aiorobo.get_interface`), so this module
imports no generated class.
"""

from __future__ import annotations

from aiorobo._convert_arrays import (
    IMAGE_ENCODINGS,
    image_to_numpy,
    numpy_to_image,
    numpy_to_pointcloud2,
    pointcloud2_to_numpy,
)
from aiorobo._stamp import DurationMixin, TimeMixin

__all__ = [
    "IMAGE_ENCODINGS",
    "DurationMixin",
    "TimeMixin",
    "image_to_numpy",
    "numpy_to_image",
    "numpy_to_pointcloud2",
    "pointcloud2_to_numpy",
]
