"""QoS profiles: validation, presets and ROS 2's compatibility rules."""

from __future__ import annotations

import datetime

import pytest

from aiorobo import Durability, History, Liveliness, Policy, QoS, QoSError, Reliability
from aiorobo.qos import as_qos, check_compatibility


def test_defaults_are_keep_last_10_reliable_volatile() -> None:
    qos = QoS()
    assert (qos.depth, qos.history, qos.reliability, qos.durability) == (
        10,
        History.KEEP_LAST,
        Reliability.RELIABLE,
        Durability.VOLATILE,
    )
    assert as_qos(None) == qos


def test_int_means_keep_last_depth() -> None:
    assert as_qos(5) == QoS(depth=5, history=History.KEEP_LAST)


@pytest.mark.parametrize("bad", [True, False, 0, -1, 2.5, "10"])
def test_bad_depth_rejected(bad: object) -> None:
    with pytest.raises(QoSError):
        as_qos(bad)  # type: ignore[arg-type]


def test_depth_zero_in_profile_rejected() -> None:
    with pytest.raises(QoSError, match="depth"):
        QoS(depth=0)


def test_frozen() -> None:
    with pytest.raises(AttributeError):
        QoS().depth = 3  # type: ignore[misc]


def test_durations_accept_timedelta_and_reject_nonpositive() -> None:
    assert QoS(deadline=datetime.timedelta(milliseconds=250)).deadline == 0.25  # type: ignore[arg-type]
    assert QoS(lifespan=float("inf")).lifespan is None
    with pytest.raises(QoSError):
        QoS(deadline=0)
    with pytest.raises(QoSError):
        QoS(lifespan=-1.0)


def test_enum_values_from_strings() -> None:
    assert QoS(reliability="best_effort").reliability is Reliability.BEST_EFFORT  # type: ignore[arg-type]
    with pytest.raises(QoSError, match="reliability"):
        QoS(reliability="sometimes")  # type: ignore[arg-type]


def test_presets() -> None:
    assert QoS.sensor_data() == QoS(depth=5, reliability=Reliability.BEST_EFFORT)
    assert QoS.parameters().depth == 1000
    assert QoS.services_default() == QoS()
    assert QoS.clock().depth == 1
    assert QoS.latched().durability is Durability.TRANSIENT_LOCAL


def test_replace_keeps_the_rest() -> None:
    qos = QoS.sensor_data().replace(depth=1)
    assert qos.depth == 1 and qos.reliability is Reliability.BEST_EFFORT


@pytest.mark.parametrize(
    ("offered", "requested", "policies"),
    [
        (QoS(), QoS(), []),
        (QoS.sensor_data(), QoS(), [Policy.RELIABILITY]),
        (QoS(), QoS.sensor_data(), []),
        (QoS(), QoS(durability=Durability.TRANSIENT_LOCAL), [Policy.DURABILITY]),
        (QoS(durability=Durability.TRANSIENT_LOCAL), QoS(), []),
        (QoS(deadline=2.0), QoS(deadline=1.0), [Policy.DEADLINE]),
        (QoS(), QoS(deadline=1.0), [Policy.DEADLINE]),
        (QoS(deadline=0.5), QoS(deadline=1.0), []),
        (QoS(), QoS(liveliness=Liveliness.MANUAL_BY_TOPIC), [Policy.LIVELINESS]),
        (
            QoS(liveliness_lease_duration=2.0),
            QoS(liveliness_lease_duration=1.0),
            [Policy.LIVELINESS_LEASE_DURATION],
        ),
    ],
)
def test_compatibility_rules(offered: QoS, requested: QoS, policies: list[Policy]) -> None:
    assert [p.policy for p in check_compatibility(offered, requested)] == policies
