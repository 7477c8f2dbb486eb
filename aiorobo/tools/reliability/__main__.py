"""``python -m aiorobo.tools.reliability [soak|overload|fuzz|report|worker] ...``."""

from __future__ import annotations

import sys

from aiorobo.tools.reliability.cli_main import main

if __name__ == "__main__":
    sys.exit(main())
