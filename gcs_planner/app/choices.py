"""The CLI's option names, choices and defaults, without importing what they name.

The parser is built from these at every start, ``--help`` included, so this module imports
nothing of the library: each tuple spells an enum's members (or a table's keys) as the
requests and the CLI do, and ``tests/unit/app/test_choices.py`` checks that they equal the
real enums, tables and constants.
"""

from __future__ import annotations

__all__ = ["FIRMWARES", "OPTIMIZERS", "MFO_VARIANTS", "ALTITUDE_FRAMES", "FINISHES", "CHECKS",
           "UNITS", "PAPER_ORDER", "AIRFRAMES", "GPS_FIXES", "ON_ALARM", "RESTORES", "ACTIONS",
           "MAX_AGENTS", "MAX_PLANES", "DEFAULT_CLEARANCE_M", "SIM_HOME_DEG", "OUTPUT_KINDS"]

# mission.model.Firmware, planning.options.Optimizer, mission AltitudeFrame and Finish,
# planning.options.Check and Units, as ``option_names`` spells them
FIRMWARES = ("generic", "ardupilot", "px4")
OPTIMIZERS = ("cgsa", "gsa", "mfo")
MFO_VARIANTS = ("paper", "reference")  # planning.options.MfoVariant, the default first
ALTITUDE_FRAMES = ("amsl", "relative", "terrain")
FINISHES = ("land", "rtl", "loiter")
CHECKS = ("segments", "waypoints")
UNITS = ("deg", "rad")
PAPER_ORDER = ("MFO", "GSA", "CGSA")  # planning.options.PAPER_ORDER, by name

# link.sim: the MAV_TYPEs a simulated HEARTBEAT can report, and the GPS fixes it reaches
AIRFRAMES = ("airship", "coaxial", "decarotor", "dodecarotor", "fixed_wing", "flapping_wing",
             "free_balloon", "generic", "generic_multirotor", "ground_quadruped",
             "ground_rover", "helicopter", "hexarotor", "kite", "octorotor", "parafoil",
             "quadrotor", "rocket", "spacecraft_orbiter", "submarine", "surface_boat",
             "tricopter", "vtol_duorotor", "vtol_gyrodyne", "vtol_quadrotor", "vtol_reserved2",
             "vtol_reserved3", "vtol_reserved4", "vtol_reserved5", "vtol_tiltrotor")
GPS_FIXES = ("none", "2d", "3d")
SIM_HOME_DEG = (46.125, -29.875)  # link.sim.SimConfig().home, degrees

ON_ALARM = ("loiter", "rtl", "none")  # link.flight.OnAlarm
RESTORES = ("backup", "clear")  # link.ops.Restore
ACTIONS = ("status", "upload", "clear", "fly", "arm", "disarm", "mode", "param set",
           "set current")  # preflight.Action values

MAX_AGENTS = 500  # request.MAX_AGENTS
MAX_PLANES = 201  # request.MAX_PLANES
DEFAULT_CLEARANCE_M = 30.0  # request.DEFAULT_CLEARANCE_M
OUTPUT_KINDS = ("waypoints", "plan", "geojson")  # the files a plan writes, by kind
