"""Test a mission end to end: our simulator or real ArduPilot SITL, a flown-track recorder on a
second connection, and assertions over the track against a DEM.

The pytest fixtures live in ``gcs_planner.testing.plugin``, registered as a ``pytest11``
entry point; this package holds the plain library they use (importable without pytest, e.g.
by a benchmark). See docs/testing.md.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gcs_planner.testing.assertions import assert_ended_near, assert_flew_above
    from gcs_planner.testing.background import BackgroundCall, gcs_cli
    from gcs_planner.testing.recorder import TrackRecorder, recording, wait_reached
    from gcs_planner.testing.simulator import (
        BOOTED,
        FAST_PROFILES,
        LOOPBACK_TIMEOUTS,
        RunningSim,
        run_simulator,
        sample_waypoints,
    )
    from gcs_planner.testing.sitl import (
        DEFAULT_HOME,
        TRACKING_TOLERANCE_M,
        Sitl,
        SitlHome,
        arducopter,
        arduplane,
        sitl_home,
    )
    from gcs_planner.testing.sitl_files import (
        ENV_VAR,
        SitlFiles,
        SitlUnavailable,
        default_sitl_dir,
        find_sitl,
    )
    from gcs_planner.testing.track import FlownTrack, ItemReached, TrackPoint

# name -> the module that defines it; loaded on first use, so that pytest loading the plugin
# (which imports this package) stays free of numpy and pymavlink
_HOMES = {
    **dict.fromkeys(("assert_ended_near", "assert_flew_above"), "assertions"),
    **dict.fromkeys(("BackgroundCall", "gcs_cli"), "background"),
    **dict.fromkeys(("TrackRecorder", "recording", "wait_reached"), "recorder"),
    **dict.fromkeys(("BOOTED", "FAST_PROFILES", "LOOPBACK_TIMEOUTS", "RunningSim",
                     "run_simulator", "sample_waypoints"), "simulator"),
    **dict.fromkeys(("DEFAULT_HOME", "TRACKING_TOLERANCE_M", "Sitl", "SitlHome", "arducopter",
                     "arduplane", "sitl_home"), "sitl"),
    **dict.fromkeys(("ENV_VAR", "SitlFiles", "SitlUnavailable", "default_sitl_dir",
                     "find_sitl"), "sitl_files"),
    **dict.fromkeys(("FlownTrack", "ItemReached", "TrackPoint"), "track"),
}

__all__ = [
    "BOOTED", "DEFAULT_HOME", "ENV_VAR", "FAST_PROFILES", "LOOPBACK_TIMEOUTS",
    "TRACKING_TOLERANCE_M", "BackgroundCall", "FlownTrack", "ItemReached", "RunningSim",
    "Sitl", "SitlFiles", "SitlHome", "SitlUnavailable", "TrackPoint", "TrackRecorder",
    "arducopter", "arduplane", "assert_ended_near", "assert_flew_above", "default_sitl_dir",
    "find_sitl",
    "gcs_cli", "recording", "run_simulator", "sample_waypoints", "sitl_home", "wait_reached",
]


def __getattr__(name: str) -> Any:
    """Load the module of ``name`` when it is first asked for."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'gcs_planner.testing' has no attribute {name!r}")
    return getattr(importlib.import_module(f"gcs_planner.testing.{home}"), name)
