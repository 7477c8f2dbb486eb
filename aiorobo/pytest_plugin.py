"""aiorobo's pytest plugin (registered as a pytest11 entry point): fixtures for node tests."""

from __future__ import annotations
