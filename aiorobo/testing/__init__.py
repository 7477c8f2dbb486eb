"""Public helpers for testing nodes: the :class:`VirtualClock` and waiting helpers.

Every waiting helper waits on the real (wall) clock with a timeout and fails with an
``AssertionError`` that says what was missing, so that a failing test reads like::

    AssertionError: no message on /chatter within 1.0 s; publishers: 0

- :func:`next_message`: the next message of a subscription;
- :func:`collect_messages`: the next ``count`` messages;
- :func:`assert_service_answers`: call a service and return its response;
- :func:`wait_for_publishers` / :func:`wait_for_subscribers`: matching, with a readable failure;
- :func:`expect`: expectations on a topic (``message``, ``no_message``) or a client
  (``to_fail_with``) that say what was seen instead;
- :func:`replay`: a bag played into the test on a :class:`VirtualClock`, deterministically;
- :func:`wait_until`: a condition without an event of its own (a counter, a graph entry).
- :class:`Faults`: injected network faults (delay, loss, duplication, reordering, bandwidth,
  partitions, crashes) on the contexts of a test, deterministic under a seed, with a flight
  recorder (:class:`FlightRecorder`) for failing tests.

Modules: :mod:`~aiorobo.testing.transport_conformance` (the suite every transport passes),
:mod:`~aiorobo.testing.zenoh_router` (a loopback router in a subprocess) and
:mod:`~aiorobo.testing.processes` (free ports, stopping processes, reading their output).
"""

from __future__ import annotations

from aiorobo.clock import VirtualClock
from aiorobo.testing._expect import ClientExpectation, TopicExpectation, expect
from aiorobo.testing._fault_plane import Faults
from aiorobo.testing._fault_rules import (
    Crash,
    FaultError,
    FaultRule,
    LinkRule,
    Partition,
    RuleStats,
)
from aiorobo.testing._fault_transport import FaultTransport
from aiorobo.testing._flight_recorder import FAULTS_TOPIC, FlightRecorder
from aiorobo.testing._replay import ReplaySummary, replay
from aiorobo.testing._waiting import (
    assert_service_answers,
    collect_messages,
    next_message,
    wait_for_publishers,
    wait_for_subscribers,
    wait_until,
)

__all__ = [
    "FAULTS_TOPIC",
    "ClientExpectation",
    "Crash",
    "FaultError",
    "FaultRule",
    "FaultTransport",
    "Faults",
    "FlightRecorder",
    "LinkRule",
    "Partition",
    "ReplaySummary",
    "RuleStats",
    "TopicExpectation",
    "VirtualClock",
    "assert_service_answers",
    "collect_messages",
    "expect",
    "next_message",
    "replay",
    "wait_for_publishers",
    "wait_for_subscribers",
    "wait_until",
]
