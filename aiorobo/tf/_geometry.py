"""Applying a transform to geometry (tf2_geometry_msgs' ``do_transform_*``).

:func:`do_transform` maps ``PointStamped``, ``Vector3Stamped`` (rotation only),
``PoseStamped``, ``PoseWithCovarianceStamped`` (the covariance rotated as tf2 does, by the
block-diagonal of the rotation) and ``TransformStamped`` by a ``TransformStamped`` whose
``child_frame_id`` is the object's frame. The result is a new message in the transform's
``header.frame_id``, stamped with the transform's stamp. :func:`transform_points` maps an
``(N, 3)`` array in one numpy call.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from aiorobo.tf._errors import InvalidArgument
from aiorobo.tf._math import Pose7, compose, rotate, rotation_matrix
from aiorobo.tf._math import transform_points as _transform_points
from aiorobo.tf._messages import pose_of

__all__ = ["SUPPORTED_TYPES", "do_transform", "frame_and_stamp", "transform_points"]

SUPPORTED_TYPES = (
    "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/Vector3Stamped",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "geometry_msgs/msg/TransformStamped",
)


def frame_and_stamp(obj: Any) -> tuple[str, Any]:
    """The frame an object is in and its stamp (its header's)."""
    header = getattr(obj, "header", None)
    if header is None or type_name(obj) not in SUPPORTED_TYPES:
        raise InvalidArgument(
            f"cannot transform a {type(obj).__name__}: buffer.transform takes "
            f"{', '.join(t.rsplit('/', 1)[1] for t in SUPPORTED_TYPES)} or an (N, 3) numpy "
            "array with frame= and stamp="
        )
    return header.frame_id, header.stamp


def type_name(obj: Any) -> str:
    """The ROS type name of a message instance ('' for other objects)."""
    return str(getattr(type(obj), "__ros_type__", ""))


def _header(transform: Any) -> Any:
    from interfaces.std_msgs.msg import Header

    return Header(stamp=transform.header.stamp.model_copy(), frame_id=transform.header.frame_id)


def _pose_msg(pose: Pose7) -> Any:
    from interfaces.geometry_msgs.msg import Point, Pose, Quaternion

    x, y, z, qx, qy, qz, qw = pose
    return Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def do_transform(obj: Any, transform: Any) -> Any:
    """``obj`` expressed in ``transform.header.frame_id`` (a new message)."""
    kind = type_name(obj)
    pose = pose_of(transform.transform)
    if kind == "geometry_msgs/msg/PointStamped":
        from interfaces.geometry_msgs.msg import Point, PointStamped

        p = obj.point
        x, y, z = rotate(pose[3:], (p.x, p.y, p.z))  # type: ignore[arg-type]
        point = Point(x=x + pose[0], y=y + pose[1], z=z + pose[2])
        return PointStamped(header=_header(transform), point=point)
    if kind == "geometry_msgs/msg/Vector3Stamped":
        from interfaces.geometry_msgs.msg import Vector3, Vector3Stamped

        v = obj.vector
        x, y, z = rotate(pose[3:], (v.x, v.y, v.z))  # type: ignore[arg-type]
        return Vector3Stamped(header=_header(transform), vector=Vector3(x=x, y=y, z=z))
    if kind == "geometry_msgs/msg/PoseStamped":
        from interfaces.geometry_msgs.msg import PoseStamped

        mapped = compose(pose, _pose_of_pose(obj.pose))
        return PoseStamped(header=_header(transform), pose=_pose_msg(mapped))
    if kind == "geometry_msgs/msg/PoseWithCovarianceStamped":
        from interfaces.geometry_msgs.msg import PoseWithCovariance, PoseWithCovarianceStamped

        mapped = compose(pose, _pose_of_pose(obj.pose.pose))
        covariance = rotate_covariance(np.asarray(obj.pose.covariance, dtype=np.float64), pose)
        return PoseWithCovarianceStamped(
            header=_header(transform),
            pose=PoseWithCovariance(pose=_pose_msg(mapped), covariance=covariance.ravel()),
        )
    if kind == "geometry_msgs/msg/TransformStamped":
        from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3

        x, y, z, qx, qy, qz, qw = compose(pose, pose_of(obj.transform))
        return TransformStamped(
            header=_header(transform),
            child_frame_id=obj.child_frame_id,
            transform=Transform(
                translation=Vector3(x=x, y=y, z=z), rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)
            ),
        )
    frame_and_stamp(obj)  # raises the clear error
    raise AssertionError("unreachable")


def _pose_of_pose(pose: Any) -> Pose7:
    p = pose.position
    q = pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def rotate_covariance(covariance: np.ndarray[Any, Any], pose: Pose7) -> np.ndarray[Any, Any]:
    """A 6x6 pose covariance (36 values) rotated by the pose's rotation, as tf2 does:
    ``R6 C R6^T`` with ``R6`` the block diagonal of the 3x3 rotation twice."""
    r = rotation_matrix(pose[3:])  # type: ignore[arg-type]
    r6 = np.zeros((6, 6))
    r6[:3, :3] = r
    r6[3:, 3:] = r
    matrix = covariance.reshape(6, 6)
    return np.asarray(r6 @ matrix @ r6.T)


def transform_points(points: Any, pose: Pose7) -> np.ndarray[Any, Any]:
    """``(N, 3)`` points mapped by ``pose``: one vectorized call (a new float64 array)."""
    array = np.asarray(points)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidArgument(f"points must be an (N, 3) array, not shape {array.shape}")
    return _transform_points(pose, array)
