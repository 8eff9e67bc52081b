"""The flight watch end to end on our simulator over UDP: a leg into a hill of the default
tile ends the flight at the contact with one line and the vehicle in LOITER; a pass below the
required clearance commands RTL; ``start_item`` flies from that item after the takeoff."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link import fly_mission, for_vehicle, upload_mission
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.vehicles import CopterMode

DEM = default_dem()
HOME_LAT, HOME_LON = 46.10, -29.95
HOME = Home.from_deg(HOME_LAT, HOME_LON, DEM.height_at(HOME_LAT, HOME_LON))


def _toward(bearing_deg: float, distance_m: float) -> tuple[float, float]:
    north = distance_m * math.cos(math.radians(bearing_deg)) / 111_320.0
    east = distance_m * math.sin(math.radians(bearing_deg)) / (
        111_320.0 * math.cos(math.radians(HOME_LAT)))
    return HOME_LAT + north, HOME_LON + east


def _mission(legs: list[tuple[float, float, float]], *, takeoff_m: float = 60.0) -> Mission:
    """Takeoff above home, then AMSL waypoints (lat, lon, alt), then a LAND at the last."""
    items = [MissionItem(seq=0, frame=3, command=22, z=takeoff_m)]
    for lat, lon, alt in legs:
        items.append(MissionItem(seq=len(items), frame=0, command=16, x=round(lat * 1e7),
                                 y=round(lon * 1e7), z=alt))
    lat, lon, _ = legs[-1]  # a LAND in frame 0 at our DEM's height there
    items.append(MissionItem(seq=len(items), frame=0, command=21, x=round(lat * 1e7),
                             y=round(lon * 1e7), z=DEM.height_at(lat, lon)))
    return Mission(tuple(items), HOME, Firmware.ARDUPILOT)


def _safe_legs(distances_m: list[float], *, above_m: float) -> list[tuple[float, float, float]]:
    """Waypoints due west of home, each ``above_m`` over the highest ground of the leg into it
    (the ground falls away westward, so the climb out of home is the steepest)."""
    legs, before = [], (HOME_LAT, HOME_LON)
    for d in distances_m:
        lat, lon = _toward(270.0, d)
        top = DEM.height(np.linspace(before[0], lat, 100), np.linspace(before[1], lon, 100))
        legs.append((lat, lon, float(top.max()) + above_m))
        before = (lat, lon)
    return legs


def _lowest_agl(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    """The lowest height above our DEM of the straight 3-D leg from ``a`` to ``b``."""
    t = np.linspace(0.0, 1.0, 200)
    ground = DEM.height(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
    return float(np.min(a[2] + t * (b[2] - a[2]) - ground))


def _flying(sim_udp, gcs, mission: Mission):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=HOME, speedup=20.0,
                                    position_s=0.05, terrain=DEM)
    link = gcs(conn)
    assert upload_mission(link, mission, timeouts=QUICK).verified
    return vehicle, server, link, for_vehicle(mission, link.require_vehicle())


@pytest.mark.slow
def test_a_leg_into_a_hill_ends_at_the_contact_in_loiter_naming_where(sim_udp, gcs):
    # south-east of home the ground rises from 1585 m to 2400 m within 2.4 km: a leg at
    # 1700 m AMSL runs into the slope a few hundred metres out
    lat, lon = _toward(120.0, 3000.0)
    ground = DEM.height(np.linspace(HOME_LAT, lat, 200), np.linspace(HOME_LON, lon, 200))
    assert ground.max() > 1700.0 + 500.0
    vehicle, server, link, items = _flying(sim_udp, gcs, _mission([(lat, lon, 1700.0)]))
    with pytest.raises(OperationError) as caught:
        fly_mission(link, items, timeout_s=120.0, terrain=DEM, on_alarm="loiter",
                    stall_s=60.0)
    err, line = caught.value, str(caught.value)
    with server.lock:
        wreck = (vehicle.flight.lat, vehicle.flight.lon, vehicle.flight.alt)
        mode, armed = vehicle.mode, vehicle.armed
    assert err.result == "GROUND_CONTACT" and "\n" not in line
    assert "ground contact: " in line and "on item 2 NAV_WAYPOINT, last reached 1" in line
    assert "commanded LOITER: the vehicle took it (the vehicle is armed in LOITER)" in line
    assert mode == CopterMode.LOITER and armed  # left in LOITER, armed, for the operator
    # where: the line names the wreck's position (the last one heard), over the slope
    found = re.search(r"at (-?\d+\.\d+), (-?\d+\.\d+), (-?\d+\.\d+) m AMSL, (-?\d+\.\d+) m "
                      r"above our DEM, (\d+\.\d) s after the mission start", line)
    assert found, line
    said = [float(x) for x in found.groups()]
    assert said[0] == pytest.approx(wreck[0], abs=3e-4)
    assert said[1] == pytest.approx(wreck[1], abs=3e-4)
    assert wreck[2] == pytest.approx(DEM.height_at(wreck[0], wreck[1]), abs=1.0)
    assert said[3] < 5.0  # the AGL it names: at the ground
    assert 1000.0 > math.hypot((wreck[0] - HOME_LAT) * 111_320.0,
                               (wreck[1] - HOME_LON) * 77_000.0) > 50.0


@pytest.mark.slow
def test_a_pass_below_the_required_clearance_commands_rtl(sim_udp, gcs):
    # safe legs west of home, each 80 m above the highest ground under it, while the
    # operator asked for 40 m more than the lowest pass between the first waypoint and the
    # last: the watch sees the vehicle below that less the 10 m margin and calls RTL
    legs = _safe_legs([800.0, 1600.0, 2400.0], above_m=80.0)
    low = min(_lowest_agl(a, b) for a, b in itertools.pairwise(legs))
    required = round(low) + 40.0
    vehicle, server, link, items = _flying(sim_udp, gcs, _mission(legs))
    with pytest.raises(OperationError) as caught:
        fly_mission(link, items, timeout_s=120.0, terrain=DEM, on_alarm="rtl",
                    required_clearance_m=required, alarm_margin_m=10.0)
    with server.lock:
        mode = vehicle.mode
    assert caught.value.result == "LOW_CLEARANCE"
    assert f"less than {required:g} m clearance - 10 m margin" in str(caught.value)
    assert "commanded RTL: the vehicle took it" in str(caught.value)
    assert mode == CopterMode.RTL


@pytest.mark.slow
def test_from_item_on_the_ground_takes_off_then_flies_from_that_item(sim_udp, gcs):
    legs = _safe_legs([500.0, 1000.0, 1500.0], above_m=60.0)
    vehicle, server, link, items = _flying(sim_udp, gcs, _mission(legs))
    with pytest.raises(InputError, match="item 9 is not in the mission"):
        fly_mission(link, items, timeout_s=60.0, terrain=DEM, start_item=9)
    log = fly_mission(link, items, timeout_s=60.0, terrain=DEM, start_item=4)
    assert log.started_from == 4
    assert log.reached[0] == 1 and 2 not in log.reached and 3 not in log.reached
    assert log.reached[-1] == 4 and log.landed  # then its LAND (reported by disarming)
