"""``python -m aiorobo.cli``: the ``aiorobo`` command (used for launch's child processes)."""

from aiorobo.cli import main

main()
