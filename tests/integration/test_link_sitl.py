"""Scripted SITL-style flight: plan over the default tile, upload, arm, AUTO, watch it fly."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.link import fly_mission, for_vehicle, upload_mission
from gcs_planner.mission import BuildOptions, Finish, Firmware, Home, build_mission
from gcs_planner.mission.track import mission_clearance
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK

CLEARANCE_M = 30.0


def _planned_nodes(dem, start, goal, n: int = 6) -> np.ndarray:
    """Straight-line nodes, each leg lifted above the highest ground under it plus margin."""
    t = np.linspace(0.0, 1.0, 400)
    lat = start[0] + t * (goal[0] - start[0])
    lon = start[1] + t * (goal[1] - start[1])
    ground = dem.height(lat, lon)
    idx = np.linspace(0, 399, n).astype(int)
    alts = [float(np.nanmax(ground[max(0, i - 70):i + 70])) + CLEARANCE_M + 25 for i in idx]
    return np.column_stack([lat[idx], lon[idx], alts])


@pytest.mark.slow
@pytest.mark.parametrize("firmware", [Firmware.ARDUPILOT, Firmware.PX4], ids=["ap", "px4"])
def test_planned_mission_flies_in_order_above_terrain_plus_clearance(sim_udp, gcs, firmware):
    dem = default_dem()
    start, goal = (46.10, -29.95), (46.14, -29.90)
    home = Home.from_deg(*start, float(dem.height(np.array([start[0]]),
                                                  np.array([start[1]]))[0]))
    nodes = _planned_nodes(dem, start, goal)
    options = BuildOptions(firmware=firmware, finish=Finish.LAND, cruise_speed_m_s=12.0,
                           takeoff_alt_m=80.0)
    mission = build_mission(nodes, home, options, terrain=dem)
    _, planned = mission_clearance(mission, dem)
    assert planned.min_clearance >= CLEARANCE_M  # the plan itself is safe

    vehicle, server, conn = sim_udp(FAST[firmware], home=home, speedup=200.0,
                                    position_s=0.02, terrain=dem)
    link = gcs(conn)
    assert upload_mission(link, mission, timeouts=QUICK).verified
    first = 1 if firmware is Firmware.ARDUPILOT else 0
    last = first + len(mission.items) - 1
    log = fly_mission(link, for_vehicle(mission, link.require_vehicle()), timeout_s=30.0,
                      terrain=dem)
    # ArduPilot ends the final LAND by disarming, without reporting it reached; PX4 reports it
    final = last if firmware is Firmware.PX4 else last - 1
    assert log.reached == tuple(range(first, final + 1))
    assert log.landed  # fly waits for the LAND to end in a disarm
    assert log.min_agl_m >= CLEARANCE_M  # what the GCS heard en route, over our DEM
    with server.lock:
        track = list(vehicle.flight.track)
    assert vehicle.armed is False  # landed and disarmed

    first_wp = first + 2  # takeoff, speed, then the first node
    cruise = [s for s in track if first_wp < s.seq < last]
    assert len(cruise) > 20
    lat = np.array([s.lat_deg for s in cruise])
    lon = np.array([s.lon_deg for s in cruise])
    alt = np.array([s.alt_amsl_m for s in cruise])
    assert np.all(alt - dem.height(lat, lon) >= CLEARANCE_M)
    heard = [p for p in log.positions if p.alt_amsl_m > home.alt_amsl_m + 50]
    assert heard, "GLOBAL_POSITION_INT reached the GCS"
    ground = dem.height(np.array([p.lat_deg for p in heard]), np.array([p.lon_deg for p in heard]))
    assert np.all(np.array([p.alt_amsl_m for p in heard]) - ground > 0)


@pytest.mark.slow
@pytest.mark.parametrize("finish", [Finish.RTL, Finish.LOITER])
def test_rtl_and_loiter_finishes_end_as_ardupilot_reports_them(sim_udp, gcs, finish):
    # Measured on ArduCopter SITL: an RTL is reported reached, then the copter lands and
    # disarms; a LOITER_UNLIM is never reported reached (it never completes): the flight
    # ends once the vehicle loiters over it.
    dem = default_dem()
    start, goal = (46.10, -29.95), (46.14, -29.90)
    home = Home.from_deg(*start, float(dem.height(np.array([start[0]]),
                                                  np.array([start[1]]))[0]))
    options = BuildOptions(finish=finish, cruise_speed_m_s=12.0, takeoff_alt_m=80.0)
    nodes = _planned_nodes(dem, start, goal)
    nodes[-1, 2] = nodes[:, 2].max()  # RTL flies home straight at this height: over it all
    mission = build_mission(nodes, home, options, terrain=dem)
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=home, speedup=200.0,
                               position_s=0.02, terrain=dem)
    link = gcs(conn)
    assert upload_mission(link, mission, timeouts=QUICK).verified
    items = for_vehicle(mission, link.require_vehicle())
    log = fly_mission(link, items, timeout_s=30.0, terrain=dem)
    if finish is Finish.RTL:
        assert log.reached[-1] == items[-1].seq and log.landed and not vehicle.armed
    else:
        assert log.reached[-1] == items[-1].seq - 1 and not log.landed and vehicle.armed
