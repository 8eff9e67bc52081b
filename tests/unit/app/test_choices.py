"""``app.choices`` spells exactly what the enums, tables and constants it names hold."""

from __future__ import annotations

import subprocess
import sys
from typing import get_args

from gcs_planner.app import choices


def test_choices_equal_the_enums_they_spell():
    from gcs_planner.mission import AltitudeFrame, Finish, Firmware
    from gcs_planner.planning.options import (
        DEFAULT_MFO_VARIANT,
        PAPER_ORDER,
        Check,
        MfoVariant,
        Optimizer,
        Units,
        option_names,
    )
    from gcs_planner.preflight import Action

    assert choices.FIRMWARES == option_names(Firmware)
    assert choices.OPTIMIZERS == option_names(Optimizer)
    assert set(choices.MFO_VARIANTS) == set(option_names(MfoVariant))
    assert choices.MFO_VARIANTS[0] == DEFAULT_MFO_VARIANT.value
    assert choices.ALTITUDE_FRAMES == option_names(AltitudeFrame)
    assert choices.FINISHES == option_names(Finish)
    assert choices.CHECKS == option_names(Check)
    assert choices.UNITS == option_names(Units)
    assert choices.PAPER_ORDER == tuple(a.name for a in PAPER_ORDER)
    assert choices.ACTIONS == tuple(a.value for a in Action)


def test_choices_equal_the_tables_and_literals_they_spell():
    from gcs_planner.link import Restore
    from gcs_planner.link.flight import OnAlarm
    from gcs_planner.link.sim import AIRFRAMES, GPS_FIXES, SimConfig

    assert choices.AIRFRAMES == tuple(sorted(AIRFRAMES))
    assert choices.GPS_FIXES == tuple(GPS_FIXES)
    home = SimConfig().home
    assert choices.SIM_HOME_DEG == (home.lat_deg, home.lon_deg)
    assert set(choices.ON_ALARM) == set(get_args(OnAlarm))
    assert choices.RESTORES == get_args(Restore)


def test_choices_equal_the_request_limits():
    from gcs_planner.app.outputs import FORMAT_SUFFIXES
    from gcs_planner.request import DEFAULT_CLEARANCE_M, MAX_AGENTS, MAX_PLANES

    assert (choices.MAX_AGENTS, choices.MAX_PLANES, choices.DEFAULT_CLEARANCE_M) == (
        MAX_AGENTS, MAX_PLANES, DEFAULT_CLEARANCE_M)
    # the mission files a plan writes by default; a fence file only when asked (--fence)
    assert choices.OUTPUT_KINDS == tuple(k for k in FORMAT_SUFFIXES if k != "fence")


def test_building_the_parser_imports_no_heavy_module():
    code = ("import sys; from gcs_planner.cli import build_parser; build_parser(); "
            "print(sorted(m for m in ('numpy', 'scipy', 'numba', 'pymavlink', 'rich.console')"
            " if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "[]"
