"""The flight watch and ``start_item`` on the real ArduCopter SITL from ``../shared/sitl``.

A hand-made mission on the valley floor of the default tile (our DEM served to the SITL's
terrain requests, so its ground is ours): flown with a required clearance above what it
flies, the watch raises LOW_CLEARANCE between the first waypoint and the last, commands
RTL, and the next HEARTBEAT shows RTL. Flown with ``start_item``, the copter takes off on
its NAV_TAKEOFF and then, made current once the takeoff is complete, flies from that item.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from gcs_planner.app.vehicle import Connection, open_vehicle
from gcs_planner.errors import OperationError
from gcs_planner.link import VehicleLink, fly_mission, for_vehicle, upload_mission
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import Sitl

pytestmark = pytest.mark.sitl

DEM = default_dem()
START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)  # test_sitl_flight's valley floor
ABOVE_M = 40.0


def _mission() -> Mission:
    """Takeoff 40 m, four waypoints along the valley each 40 m over the highest ground of
    the leg into it, LAND at the last (frame 0, at our DEM's height)."""
    home = Home.from_deg(*START, DEM.height_at(*START))
    items = [MissionItem(seq=0, frame=3, command=22, z=ABOVE_M)]
    before = START
    for t in (0.25, 0.5, 0.75, 1.0):
        lat, lon = START[0] + t * (GOAL[0] - START[0]), START[1] + t * (GOAL[1] - START[1])
        ground = DEM.height(np.linspace(before[0], lat, 50), np.linspace(before[1], lon, 50))
        items.append(MissionItem(seq=len(items), frame=0, command=16, x=round(lat * 1e7),
                                 y=round(lon * 1e7), z=float(ground.max()) + ABOVE_M))
        before = (lat, lon)
    items.append(MissionItem(seq=len(items), frame=0, command=21, x=round(GOAL[0] * 1e7),
                             y=round(GOAL[1] * 1e7), z=DEM.height_at(*GOAL)))
    return Mission(tuple(items), home, Firmware.ARDUPILOT)


@contextmanager
def _uploaded(sitl_factory: Callable[..., Sitl], mission: Mission
              ) -> Iterator[tuple[VehicleLink, tuple[MissionItem, ...]]]:
    home = mission.home
    assert home is not None
    sitl = sitl_factory(home=home)
    with open_vehicle(Connection(sitl.connection, heartbeat_s=15.0), terrain=DEM) as link:
        assert upload_mission(link, mission).verified
        yield link, for_vehicle(mission, link.require_vehicle())


def test_below_the_required_clearance_sitl_is_commanded_rtl_and_shows_it(sitl_factory):
    mission = _mission()
    with _uploaded(sitl_factory, mission) as (link, items), pytest.raises(OperationError) as caught:
        fly_mission(link, items, timeout_s=240.0, terrain=DEM, on_alarm="rtl",
                    required_clearance_m=ABOVE_M + 60.0, alarm_margin_m=10.0)
    err, line = caught.value, str(caught.value)
    assert err.result == "LOW_CLEARANCE" and "\n" not in line
    assert f"less than {ABOVE_M + 60:g} m clearance - 10 m margin" in line
    assert "s after the mission start, on item 3 NAV_WAYPOINT, last reached 2" in line
    assert "commanded RTL: the vehicle took it (the vehicle is armed in RTL)" in line


def test_from_item_on_the_ground_takes_off_then_flies_from_that_item_on_sitl(sitl_factory):
    mission = _mission()
    with _uploaded(sitl_factory, mission) as (link, items):
        log = fly_mission(link, items, timeout_s=240.0, terrain=DEM, start_item=4)
    assert log.started_from == 4
    assert log.reached[0] == 1  # the NAV_TAKEOFF, flown from the ground
    assert not {2, 3} & set(log.reached) and log.reached[-1] == 5 and log.landed
