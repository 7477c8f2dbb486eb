"""``python -m aiorobo.codegen``: see :func:`aiorobo.codegen.main`."""

from aiorobo.codegen._generate import main

if __name__ == "__main__":
    raise SystemExit(main())
