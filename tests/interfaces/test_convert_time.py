"""Time/Duration helpers on the generated builtin_interfaces types."""

from __future__ import annotations

import datetime as dt

import pytest
from pydantic import ValidationError

from interfaces.builtin_interfaces.msg import Duration, Time


def test_seconds_and_nanoseconds() -> None:
    t = Time.from_seconds(1.5)
    assert (t.sec, t.nanosec) == (1, 500_000_000)
    assert t.to_seconds() == 1.5 and t.nanoseconds == 1_500_000_000
    assert Time.from_nanoseconds(2_000_000_001) == Time(sec=2, nanosec=1)
    assert Time.normalized(sec=1, nanosec=1_500_000_000) == Time(sec=2, nanosec=500_000_000)
    d = Duration.from_seconds(-0.25)
    assert (d.sec, d.nanosec) == (-1, 750_000_000) and d.to_seconds() == -0.25


def test_arithmetic_and_ordering() -> None:
    t = Time(sec=10, nanosec=900_000_000)
    d = Duration(sec=0, nanosec=200_000_000)
    later = t + d
    assert isinstance(later, Time) and later == Time(sec=11, nanosec=100_000_000)
    assert d + t == later
    assert later - d == t
    diff = Time(sec=1) - Time(sec=2, nanosec=500_000_000)
    assert isinstance(diff, Duration) and diff.to_nanoseconds() == -1_500_000_000
    assert (d + d).nanosec == 400_000_000 and (d - d).nanoseconds == 0
    assert (-d).nanoseconds == -200_000_000 and (d * 3).nanoseconds == 600_000_000
    assert Time(sec=1) < Time(sec=1, nanosec=1) <= Time(sec=2) and Time(sec=3) > Time(sec=2)
    assert sorted([Time(sec=2), Time(sec=1)]) == [Time(sec=1), Time(sec=2)]
    with pytest.raises(TypeError):
        _ = Time(sec=1) < Duration(sec=1)
    with pytest.raises(TypeError):
        _ = Time(sec=1) + Time(sec=1)


def test_datetime_and_timedelta() -> None:
    when = dt.datetime(2024, 5, 1, 12, 30, 15, 250_000, tzinfo=dt.UTC)
    t = Time.from_datetime(when)
    assert t.sec == int(when.timestamp()) and t.nanosec == 250_000_000
    assert t.to_datetime() == when
    assert Time.from_datetime(when.replace(tzinfo=None)) == t
    assert Duration.from_timedelta(dt.timedelta(seconds=-1.5)).to_seconds() == -1.5
    assert Duration(sec=90).to_timedelta() == dt.timedelta(minutes=1, seconds=30)


def test_out_of_range_results_are_rejected() -> None:
    with pytest.raises(ValidationError):
        Time(sec=2**31 - 1) + Duration(sec=1)
