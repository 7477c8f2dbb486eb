"""Nodes on the memory transport for the tools tests."""

from __future__ import annotations

import sys
from pathlib import Path

# the sample nodes the CLI tests run are reused here
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cli"))
