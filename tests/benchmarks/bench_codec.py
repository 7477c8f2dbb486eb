"""aiorobo's CDR codec against rosbags (measured in the same run), plus memcpy and zero-copy checks.

Run: python tests/benchmarks/bench_codec.py
Ratio = rosbags time / aiorobo time (>= 1.0: aiorobo is at least as fast). Best of several
repeats. Deserialization includes building the (pydantic-based) message objects and sealing
them; rosbags builds plain dataclasses. rosbags decodes its own serialize_cdr output (a
memoryview, so it does not copy the buffer either).
"""

from __future__ import annotations

import importlib.util
import sys
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from aiorobo.codec import deserialize, serialize


def _codec_helpers() -> Any:
    """tests/codec/codec_helpers.py, loaded by path (a benchmark is a script, not a test)."""
    path = Path(__file__).resolve().parents[1] / "codec" / "codec_helpers.py"
    spec = importlib.util.spec_from_file_location("codec_helpers", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["codec_helpers"] = module
    spec.loader.exec_module(module)
    return module


_helpers = _codec_helpers()
message_class, to_rosbags = _helpers.message_class, _helpers.to_rosbags

STORE = get_typestore(Stores.ROS2_JAZZY)
C = message_class


def best_us(func: Callable[[], object], *, budget: float = 0.25, repeat: int = 7) -> float:
    """Best time of one call in microseconds (each repeat runs about ``budget`` seconds)."""
    once = timeit.timeit(func, number=1)
    number = max(1, int(budget / max(once, 1e-7)))
    return min(timeit.repeat(func, number=number, repeat=repeat)) / number * 1e6


def header(frame: str) -> Any:
    stamp = C("builtin_interfaces/msg/Time")(sec=1_700_000_000, nanosec=5)
    return C("std_msgs/msg/Header")(stamp=stamp, frame_id=frame)


def image(height: int, width: int) -> Any:
    data = np.random.default_rng(1).integers(0, 255, height * width * 3, dtype=np.uint8)
    return C("sensor_msgs/msg/Image")(
        header=header("camera"),
        height=height,
        width=width,
        encoding="rgb8",
        step=width * 3,
        data=data,
    )


def cases() -> dict[str, Any]:
    rng = np.random.default_rng(0)
    pose = C("geometry_msgs/msg/Pose")(
        position=C("geometry_msgs/msg/Point")(x=1.0, y=2.0, z=3.0),
        orientation=C("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=0.0, w=1.0),
    )
    field = C("sensor_msgs/msg/PointField")
    return {
        "std_msgs/String": C("std_msgs/msg/String")(data="hello world"),
        "geometry_msgs/PoseStamped": C("geometry_msgs/msg/PoseStamped")(
            header=header("map"), pose=pose
        ),
        "sensor_msgs/LaserScan 720": C("sensor_msgs/msg/LaserScan")(
            header=header("laser"),
            angle_min=-1.5,
            angle_max=1.5,
            range_max=30.0,
            ranges=rng.random(720, dtype=np.float32),
            intensities=rng.random(720, dtype=np.float32),
        ),
        "sensor_msgs/Image 640x480": image(480, 640),
        "sensor_msgs/PointCloud2 100k": C("sensor_msgs/msg/PointCloud2")(
            header=header("lidar"),
            height=1,
            width=100_000,
            fields=[field(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyzi")],
            point_step=16,
            row_step=1_600_000,
            data=rng.integers(0, 255, 1_600_000, dtype=np.uint8),
            is_dense=True,
        ),
    }


def main() -> None:
    print(
        f"{'message':30s} {'bytes':>9s} | {'ser us':>8s} {'rosbags':>8s} {'ratio':>6s} |"
        f" {'deser us':>8s} {'rosbags':>8s} {'ratio':>6s}"
    )
    worst = float("inf")
    for label, msg in cases().items():
        name = type(msg).__ros_spec__.name
        cls = type(msg)
        theirs = to_rosbags(msg, STORE)
        data = serialize(msg)
        their_data = STORE.serialize_cdr(theirs, name)
        assert bytes(their_data) == data, label
        ser = best_us(lambda m=msg: serialize(m))  # type: ignore[misc]
        ser_rb = best_us(lambda t=theirs, n=name: STORE.serialize_cdr(t, n))  # type: ignore[misc]
        de = best_us(lambda d=data, c=cls: deserialize(d, c))  # type: ignore[misc]
        de_rb = best_us(lambda d=their_data, n=name: STORE.deserialize_cdr(d, n))  # type: ignore[misc]
        worst = min(worst, ser_rb / ser, de_rb / de)
        print(
            f"{label:30s} {len(data):9d} | {ser:8.2f} {ser_rb:8.2f} {ser_rb / ser:6.2f} |"
            f" {de:8.2f} {de_rb:8.2f} {de_rb / de:6.2f}"
        )
    print(f"worst ratio: {worst:.2f} (target >= 1.0)")

    print(
        "\nserialize vs one memcpy of the payload (target <= 1.3x); best of interleaved rounds."
        "\n  copy A: bytes(bytearray) of the payload (source and destination equally aligned);"
        "\n  copy B: the same memcpy of the message's array to its offset in the CDR bytes"
        "\n  (b''.join of a zero prefix and the array), i.e. with serialize's alignment;"
        "\n  decoded: serializing the decoded message, whose array is a view of CDR bytes, so at"
        "\n  the same address mod 16 as its place in the output (mod 32 depends on the heap):"
    )
    for label in ("sensor_msgs/Image 640x480", "sensor_msgs/PointCloud2 100k"):
        print("  " + _memcpy_line(label, cases()[label]))
    print("\ndeserialize Image at two sizes (zero-copy: should be equal):")
    for h, w in ((48, 64), (1080, 1920)):
        msg = image(h, w)
        data = serialize(msg)
        decoded = deserialize(data, type(msg))
        shared = np.shares_memory(decoded.data, np.frombuffer(data, np.uint8))
        t = best_us(lambda d=data, c=type(msg): deserialize(d, c))  # type: ignore[misc]
        print(f"  {w}x{h} rgb8 ({len(data):>8d} B): {t:7.2f} us, shares memory: {shared}")

    print(
        "\nwhere deserialize time goes: the same generated decoder whose message constructors"
        " return their values dict as is"
    )
    for label, msg in cases().items():
        data = serialize(msg)
        full = best_us(lambda d=data, c=type(msg): deserialize(d, c))  # type: ignore[misc]
        bare = best_us(lambda d=data, f=_without_messages(type(msg)): f(d))  # type: ignore[misc]
        their_data = STORE.serialize_cdr(to_rosbags(msg, STORE), type(msg).__ros_spec__.name)
        de_rb = best_us(
            lambda d=their_data, n=type(msg).__ros_spec__.name: STORE.deserialize_cdr(d, n)  # type: ignore[misc]
        )
        print(
            f"  {label:30s} full {full:7.2f} us, codec only {bare:7.2f} us"
            f" (ratio vs rosbags {de_rb / bare:5.2f}), Message build + seal {full - bare:7.2f} us"
        )
    ps = cases()["geometry_msgs/PoseStamped"]
    trusted = _tree_builder(ps, lambda c: c._construct_trusted)
    sealed_tree = _tree_builder(ps, lambda c: c._sealed_factory())
    construct = best_us(trusted)
    seal = best_us(lambda: trusted()._seal())
    sealed = best_us(sealed_tree)
    print(
        f"  PoseStamped: 6x _construct_trusted {construct:.2f} us; with _seal() {seal:.2f} us;"
        f" 6x _sealed_factory() (what the decoder calls), dicts included, {sealed:.2f} us"
    )


def _memcpy_line(label: str, msg: Any) -> str:
    array = msg.data
    payload = bytearray(array.tobytes())
    offset = serialize(msg).find(payload)
    prefix = bytes(offset)
    decoded = deserialize(serialize(msg), type(msg))
    timings: dict[str, list[float]] = {"ser": [], "a": [], "b": [], "dec": []}
    for _ in range(4):  # interleaved, so that a busy moment does not favour one of them
        timings["ser"].append(best_us(lambda: serialize(msg), repeat=3))
        timings["a"].append(best_us(lambda: bytes(payload), repeat=3))
        timings["b"].append(best_us(lambda: b"".join((prefix, array)), repeat=3))
        timings["dec"].append(best_us(lambda: serialize(decoded), repeat=3))
    ser, a, b, dec = (min(timings[k]) for k in ("ser", "a", "b", "dec"))
    return (
        f"{label:28s} serialize {ser:6.2f} us | A {a:6.2f} us {ser / a:4.2f}x"
        f" | B {b:6.2f} us {ser / b:4.2f}x | decoded {dec:6.2f} us {dec / a:4.2f}x"
        f" (payload at offset {offset}: {offset % 16} mod 16)"
    )


def _values(values: dict[str, Any]) -> dict[str, Any]:
    """Stands in for a message constructor: the codec's own work ends with the values dict."""
    return values


def _without_messages(cls: type) -> Callable[[Any], Any]:
    import types

    from aiorobo.codec import _api

    deserialize(serialize(cls()), cls)  # compile
    func = _api._DECODERS[cls]
    ns = {k: (_values if k.startswith("K") else v) for k, v in func.__globals__.items()}
    return types.FunctionType(func.__code__, ns)


def _tree_builder(ps: Any, make: Callable[[Any], Any]) -> Callable[[], Any]:
    """A function building PoseStamped's 6 messages with the constructors ``make(cls)``."""
    cls = type(ps)
    hdr, pose = cls._nested_classes()["header"], cls._nested_classes()["pose"]
    time_cls = hdr._nested_classes()["stamp"]
    point, quat = pose._nested_classes()["position"], pose._nested_classes()["orientation"]
    k_ps, k_hdr, k_time, k_pose, k_point, k_quat = map(
        make, (cls, hdr, time_cls, pose, point, quat)
    )

    def build() -> Any:
        return k_ps(
            {
                "header": k_hdr({"stamp": k_time({"sec": 1, "nanosec": 2}), "frame_id": "m"}),
                "pose": k_pose(
                    {
                        "position": k_point({"x": 1.0, "y": 2.0, "z": 3.0}),
                        "orientation": k_quat({"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}),
                    }
                ),
            }
        )

    return build


if __name__ == "__main__":
    main()
