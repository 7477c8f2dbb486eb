"""tf2 for coroutines: a transform buffer you ``await``, broadcasters and listeners that speak
ROS 2's ``/tf`` and ``/tf_static``.

::

    from aiorobo.tf import Buffer, TransformListener

    buffer = Buffer()                      # cache_time=10.0 s, statics never expire
    TransformListener(node, buffer)        # or: buffer = aiorobo.tf.buffer_for(node)
    t = await buffer.lookup_transform("odom", "laser", scan.header.stamp, timeout=1.0)
    cloud_in_odom = await buffer.transform(points, "odom", frame="laser", stamp=scan.header.stamp)
    async for t in buffer.watch("map", "base_link"): ...

Errors carry tf2's names and messages (:mod:`aiorobo.tf._errors` has the tree). The math
helpers work on plain 7-tuples ``(tx, ty, tz, qx, qy, qz, qw)``.
"""

from __future__ import annotations

from aiorobo.tf._buffer import Buffer as Buffer
from aiorobo.tf._cache import format_time as format_time
from aiorobo.tf._core import BufferCore as BufferCore
from aiorobo.tf._errors import ConnectivityError as ConnectivityError
from aiorobo.tf._errors import ConnectivityException as ConnectivityException
from aiorobo.tf._errors import ExtrapolationError as ExtrapolationError
from aiorobo.tf._errors import ExtrapolationException as ExtrapolationException
from aiorobo.tf._errors import InvalidArgument as InvalidArgument
from aiorobo.tf._errors import InvalidArgumentException as InvalidArgumentException
from aiorobo.tf._errors import LookupError as LookupError
from aiorobo.tf._errors import LookupException as LookupException
from aiorobo.tf._errors import TimeoutException as TimeoutException
from aiorobo.tf._errors import TransformError as TransformError
from aiorobo.tf._errors import TransformException as TransformException
from aiorobo.tf._errors import TransformTimeout as TransformTimeout
from aiorobo.tf._geometry import do_transform as do_transform
from aiorobo.tf._math import Pose7 as Pose7
from aiorobo.tf._math import compose as compose
from aiorobo.tf._math import euler_from_quaternion as euler_from_quaternion
from aiorobo.tf._math import interpolate as interpolate
from aiorobo.tf._math import inverse as inverse
from aiorobo.tf._math import quaternion_from_euler as quaternion_from_euler
from aiorobo.tf._math import rotation_matrix as rotation_matrix
from aiorobo.tf._math import slerp as slerp
from aiorobo.tf._math import transform_points as transform_points
from aiorobo.tf._messages import transform_stamped as transform_stamped
from aiorobo.tf._ros import TF_STATIC_TOPIC as TF_STATIC_TOPIC
from aiorobo.tf._ros import TF_TOPIC as TF_TOPIC
from aiorobo.tf._ros import StaticTransformBroadcaster as StaticTransformBroadcaster
from aiorobo.tf._ros import TransformBroadcaster as TransformBroadcaster
from aiorobo.tf._ros import TransformListener as TransformListener
from aiorobo.tf._ros import buffer_for as buffer_for

__all__ = (
    "TF_STATIC_TOPIC",
    "TF_TOPIC",
    "Buffer",
    "BufferCore",
    "ConnectivityError",
    "ConnectivityException",
    "ExtrapolationError",
    "ExtrapolationException",
    "InvalidArgument",
    "InvalidArgumentException",
    "LookupError",
    "LookupException",
    "Pose7",
    "StaticTransformBroadcaster",
    "TimeoutException",
    "TransformBroadcaster",
    "TransformError",
    "TransformException",
    "TransformListener",
    "TransformTimeout",
    "buffer_for",
    "compose",
    "do_transform",
    "euler_from_quaternion",
    "format_time",
    "interpolate",
    "inverse",
    "quaternion_from_euler",
    "rotation_matrix",
    "slerp",
    "transform_points",
    "transform_stamped",
)
