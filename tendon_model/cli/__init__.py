"""The ``tendon`` command line: one module per group of subcommands, :func:`main` in :mod:`.app`."""

from .app import main

__all__ = ["main"]
