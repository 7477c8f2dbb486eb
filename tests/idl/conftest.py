"""Fixtures for the idl tests: the shipped Jazzy interface tree, loaded once."""

from __future__ import annotations

from pathlib import Path

import pytest

from aiorobo.idl import InterfaceSet, load_tree

INTERFACES = Path(__file__).resolve().parents[2] / "interfaces"


@pytest.fixture(scope="session")
def shipped() -> InterfaceSet:
    """Every package under interfaces/, resolved."""
    return load_tree(INTERFACES)
