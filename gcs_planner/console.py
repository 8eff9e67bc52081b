"""The console script's entry: Ctrl-C while the CLI is still importing exits 130, quietly."""

from __future__ import annotations

import sys

__all__ = ["run"]


def run() -> None:
    """``gcs-planner``: ``gcs_planner.cli.main`` with a clean exit on an early Ctrl-C."""
    try:
        from gcs_planner.cli import main  # numpy, scipy, numba and rich take a moment

        code = main()
    except KeyboardInterrupt:  # before main's own handler was in place
        sys.stderr.write("gcs-planner: interrupted while starting: nothing was done\n")
        code = 130
    sys.exit(code)
