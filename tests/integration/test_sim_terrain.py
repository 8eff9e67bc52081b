"""The simulated ArduPilot vehicle's terrain database (issue 12 item 4), on a fake clock.

SITL facts (ArduCopter, May 2025 build, homed at 46.06,-29.94, measured for this module): no
terrain messages after SET_MESSAGE_INTERVAL(GLOBAL_POSITION_INT) or the POSITION stream;
after REQUEST_DATA_STREAM ALL, TERRAIN_REQUEST lat 460431193 lon -299637768 spacing 100
mask 2^56-1 every 2 s and TERRAIN_REPORT spacing 0, pending 504, loaded 0 at the stream rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_messages import of_type, send_to

from gcs_planner.link import Peer, UploadMachine
from gcs_planner.link.faults import FaultConfig
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import PX4, SimConfig, SimVehicle
from gcs_planner.link.sim.vehicle import FORCE_ARM, RTL
from gcs_planner.link.terrain_server import TerrainServer
from gcs_planner.mission import Mission, to_vehicle_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home
from gcs_planner.terrain.ardupilot_grid import (
    MASK_ALL,
    Block,
    block_heights,
    block_posts,
    grid_info,
    request_blocks,
)

VEHICLE = Peer(1, 1)
SITL_HOME = Home.from_deg(46.06, -29.94, 1417.0)
SITL_CORNER = (460431193, -299637768)  # the TERRAIN_REQUEST SITL sent from there
ACCEPTED, FAILED = 0, 4
EXTRA3 = mavlink.MAV_DATA_STREAM_EXTRA3


class Hills:
    """Smooth ground near SITL_HOME (m AMSL): a tilted plane plus a bump, no voids."""

    def __init__(self, tilt: float = 0.0) -> None:
        self.tilt = tilt

    def height(self, lat, lon):
        lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
        north, east = (lat - 46.06) * 111_195.0, (lon + 29.94) * 77_236.0
        return (1400.0 + 0.02 * north - 0.015 * east + 35.0 * np.sin(north / 900.0)
                * np.cos(east / 700.0) + self.tilt * north)

    def height_at(self, lat: float, lon: float) -> float:
        return float(self.height(lat, lon))


class Responder:
    """A ground station answering every block of every TERRAIN_REQUEST from ``dem``."""

    done = False

    def __init__(self, dem) -> None:
        self.dem = dem
        self.requests: list = []
        self.served: dict[Block, np.ndarray] = {}

    def on_message(self, msg, now: float) -> list:
        if msg.get_type() != "TERRAIN_REQUEST":
            return []
        self.requests.append(msg)
        out = []
        for block in request_blocks(msg.lat, msg.lon, msg.grid_spacing, msg.mask):
            heights = block_heights(self.dem, block)
            assert heights is not None  # Hills has no voids
            self.served[block] = heights
            out.append(mavlink.MAVLink_terrain_data_message(
                block.lat_e7, block.lon_e7, block.spacing_m, block.bit, [int(h) for h in heights]))
        return out

    def on_tick(self, now: float) -> list:
        return []


class Serving:
    """The link's own TerrainServer, as a machine the loopback drives."""

    done = False

    def __init__(self, dem) -> None:
        self.server = TerrainServer(dem, VEHICLE)
        self.started = False

    def on_message(self, msg, now: float) -> list:
        return self.server.on_message(msg, now)

    def on_tick(self, now: float) -> list:
        if not self.started:
            self.started = True
            return self.server.start(now)
        return self.server.on_tick(now)






def _texts(msgs) -> list[str]:
    return [m.text for m in of_type(msgs, "STATUSTEXT")]


def _tick(vehicle: SimVehicle, start: float, end: float, step: float = 0.05) -> list:
    out, now = [], start
    while now < end:
        out += [(now, m) for m in vehicle.on_tick(now)]
        now = round(now + step, 9)
    return out


def _vehicle(**config) -> SimVehicle:
    config.setdefault("home", SITL_HOME)
    config.setdefault("prearm_s", 0.5)
    vehicle = SimVehicle(SimConfig(**config))
    vehicle.on_tick(0.0)
    return vehicle


def _extra3(rate_hz: int = 4):
    return mavlink.MAVLink_request_data_stream_message(1, 1, EXTRA3, rate_hz, 1)


def _loop(vehicle: SimVehicle, **kw) -> Loopback:
    lb = Loopback(vehicle, step_s=0.02, **kw)
    lb.advance(0.6)
    lb.send([_extra3()])
    return lb


def _brute_force_height(served: dict[Block, np.ndarray], lat: float, lon: float) -> float:
    """The vehicle's terrain at a point from the served posts alone: the post nearest SW of
    it, its three neighbours (same grid, next post north/east), blended by distance. Grids
    overlap by a row of blocks, each placing its posts from its own corner; a point belongs
    to the grid in which it is not in that overlap (posts x < 24, y < 28 of a grid). The
    posts a ground station places (``block_posts``) lie up to ~2 m from where the vehicle's
    index arithmetic puts them, so this agrees to a few centimetres, not exactly."""
    posts = {}
    for block, heights in served.items():
        plat, plon = block_posts(block)
        for i in range(4):
            for j in range(4):
                key = (block.lat_e7, block.lon_e7, 4 * block.north + i, 4 * block.east + j)
                posts[key] = (plat[i, j], plon[i, j], float(heights[i * 4 + j]))
    scale = math.cos(math.radians(lat))
    best = min((key for key, (a, b, _) in posts.items() if a <= lat and b <= lon
                and key[2] < 24 and key[3] < 28 and (key[0], key[1], key[2] + 1, key[3] + 1)
                in posts),
               key=lambda k: (lat - posts[k][0]) ** 2 + ((lon - posts[k][1]) * scale) ** 2)
    g_lat, g_lon, x, y = best
    h00 = posts[best]
    h10, h01 = posts[(g_lat, g_lon, x + 1, y)], posts[(g_lat, g_lon, x, y + 1)]
    h11 = posts[(g_lat, g_lon, x + 1, y + 1)]
    fx = (lat - h00[0]) / (h10[0] - h00[0])
    fy = (lon - h00[1]) / (h01[1] - h00[1])
    return ((1 - fy) * ((1 - fx) * h00[2] + fx * h10[2])
            + fy * ((1 - fx) * h01[2] + fx * h11[2]))


# --- requests --------------------------------------------------------------------------
def test_no_terrain_messages_until_the_extra3_stream_is_asked_for():
    vehicle = _vehicle()
    assert not [m for _, m in _tick(vehicle, 0.0, 5.0) if m.get_type().startswith("TERRAIN")]
    interval = mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 33, 200_000, 0, 0, 0, 0, 0)
    send_to(vehicle, interval, 5.0)
    send_to(vehicle, mavlink.MAVLink_request_data_stream_message(
        1, 1, mavlink.MAV_DATA_STREAM_POSITION, 5, 1), 5.0)
    out = [m for _, m in _tick(vehicle, 5.0, 8.0)]
    assert of_type(out, "GLOBAL_POSITION_INT") and not of_type(out, "TERRAIN_REQUEST")


def test_first_request_and_report_are_what_sitl_sends_from_the_same_home():
    vehicle = _vehicle()
    send_to(vehicle, mavlink.MAVLink_request_data_stream_message(1, 1, 0, 4, 1), 1.0)
    out = _tick(vehicle, 1.0, 7.05)
    requests = [(t, m) for t, m in out if m.get_type() == "TERRAIN_REQUEST"]
    assert [(m.lat, m.lon, m.grid_spacing, m.mask) for _, m in requests] == [
        (*SITL_CORNER, 100, MASK_ALL)] * 4
    assert [t for t, _ in requests] == [1.0, 3.0, 5.0, 7.0]  # re-asked every 2 s
    reports = [m for t, m in out if m.get_type() == "TERRAIN_REPORT"]
    assert len(reports) == 25  # the stream rate, 4 Hz
    r = reports[0]
    assert (r.lat, r.lon, r.spacing, r.terrain_height, r.pending, r.loaded) == (
        SITL_HOME.lat_e7, SITL_HOME.lon_e7, 0, 0.0, 504, 0)
    assert r.current_height == pytest.approx(1417.0)


def test_answered_blocks_are_stored_and_only_the_rest_asked_for():
    dem = Hills()
    vehicle = _vehicle()
    send_to(vehicle, _extra3(), 1.0)
    first = of_type([m for _, m in _tick(vehicle, 1.0, 1.1)], "TERRAIN_REQUEST")[0]
    blocks = request_blocks(first.lat, first.lon, first.grid_spacing, first.mask)[:10]
    for block in blocks:
        heights = [int(h) for h in block_heights(dem, block)]
        send_to(vehicle, mavlink.MAVLink_terrain_data_message(
            block.lat_e7, block.lon_e7, 100, block.bit, heights), 1.5)
    out = [m for _, m in _tick(vehicle, 1.5, 3.1)]
    again = of_type(out, "TERRAIN_REQUEST")[0]
    assert (again.lat, again.lon, again.mask) == (first.lat, first.lon, MASK_ALL & ~0x3FF)
    report = of_type(out, "TERRAIN_REPORT")[-1]
    assert (report.pending, report.loaded) == (494, 10)
    block = blocks[3]  # bit 3: posts x 0..3 north, y 12..15 east of the grid corner
    stored = vehicle.terrain_db._cache[SITL_CORNER].heights[0:4, 12:16]
    assert stored.ravel().tolist() == [int(h) for h in block_heights(dem, block)]


def test_data_for_another_grid_or_spacing_is_ignored():
    vehicle = _vehicle()
    send_to(vehicle, _extra3(), 1.0)
    _tick(vehicle, 1.0, 1.1)
    data = [0] * 16
    send_to(vehicle, mavlink.MAVLink_terrain_data_message(SITL_CORNER[0] + 1, SITL_CORNER[1],
                                                        100, 0, data), 1.2)
    send_to(vehicle, mavlink.MAVLink_terrain_data_message(*SITL_CORNER, 30, 0, data), 1.2)
    send_to(vehicle, mavlink.MAVLink_terrain_data_message(*SITL_CORNER, 100, 56, data), 1.2)
    assert vehicle.terrain_db.statistics() == (504, 0)


def test_full_grids_move_the_requests_on_to_the_surrounding_grids():
    vehicle = _vehicle()
    gcs = Responder(Hills())
    lb = _loop(vehicle)
    lb.advance(30.0, gcs)
    corners = [(m.lat, m.lon) for m in gcs.requests]
    assert corners[0] == SITL_CORNER and len(set(corners)) == 9 == len(corners)
    assert vehicle.terrain_db.statistics() == (0, 504)
    report = of_type(lb.sent_by_vehicle, "TERRAIN_REPORT")[-1]
    assert report.spacing == 100 and report.pending == 0
    here = _brute_force_height(gcs.served, SITL_HOME.lat_deg, SITL_HOME.lon_deg)
    assert report.terrain_height == pytest.approx(here, abs=0.05)


def test_lost_answers_are_asked_for_again_on_a_lossy_link():
    vehicle = _vehicle()
    gcs = Responder(Hills())
    lb = _loop(vehicle, faults=FaultConfig(loss=0.3, duplicate=0.05, reorder=0.05), seed=7)
    lb.advance(120.0, gcs)  # EXTRA3 also carries EKF_STATUS_REPORT and BATTERY_STATUS
    assert vehicle.terrain_db.statistics() == (0, 504)
    corners = [(m.lat, m.lon) for m in gcs.requests]
    assert len(set(corners)) == 9 and len(corners) > 9  # some answers were lost: re-asked
    repeat = next(m for m in gcs.requests[1:] if (m.lat, m.lon) == corners[0])
    assert 0 < bin(repeat.mask).count("1") < 56  # only the blocks still missing
    for block, heights in gcs.served.items():
        grid = vehicle.terrain_db._find((block.lat_e7, block.lon_e7))
        x, y = 4 * block.north, 4 * block.east
        assert grid.heights[x:x + 4, y:y + 4].ravel().tolist() == heights.tolist()


def test_the_link_terrain_server_fills_the_vehicle_through_loss():
    vehicle = _vehicle()
    lb = Loopback(vehicle, step_s=0.02, faults=FaultConfig(loss=0.2), seed=3)
    lb.advance(120.0, Serving(Hills()))  # EXTRA3 at 1 Hz: a grid per 2 s at best
    assert vehicle.terrain_db.statistics() == (0, 504)
    assert of_type(lb.sent_by_vehicle, "TERRAIN_REPORT")[-1].pending == 0


# --- TERRAIN_CHECK -----------------------------------------------------------------------
def test_terrain_check_is_answered_and_its_grid_then_requested():
    dem = Hills()
    vehicle = _vehicle()
    gcs = Responder(dem)
    lb = _loop(vehicle)
    lb.advance(30.0, gcs)
    far = Home.from_deg(46.16, -29.80, 0.0)  # 11 km NE: outside the 3x3 around home
    lb.send([mavlink.MAVLink_terrain_check_message(far.lat_e7, far.lon_e7)])
    lb.advance(0.1, gcs)
    report = of_type(lb.sent_by_vehicle, "TERRAIN_REPORT")[-1]
    assert (report.lat, report.lon, report.spacing, report.terrain_height) == (
        far.lat_e7, far.lon_e7, 0, 0.0)
    assert report.pending == 56  # its grid is now in the cache, empty
    lb.advance(5.0, gcs)
    info = grid_info(far.lat_e7, far.lon_e7, 100)
    assert (gcs.requests[-1].lat, gcs.requests[-1].lon) == (int(info.grid_lat_e7),
                                                            int(info.grid_lon_e7))
    lb.send([mavlink.MAVLink_terrain_check_message(far.lat_e7, far.lon_e7)])
    lb.advance(0.1, gcs)
    report = of_type(lb.sent_by_vehicle, "TERRAIN_REPORT")[-1]
    assert report.spacing == 100 and report.lat == far.lat_e7
    assert report.terrain_height == pytest.approx(
        _brute_force_height(gcs.served, far.lat_deg, far.lon_deg), abs=0.05)


# --- flying over it ----------------------------------------------------------------------
def _terrain_mission(north_m: float, east_m: float, agl_m: float) -> tuple[MissionItem, ...]:
    """Takeoff to 30 m (home frame), one terrain-frame waypoint, land there."""
    lat = SITL_HOME.lat_e7 + round(north_m / 111_195.0 * 1e7)
    lon = SITL_HOME.lon_e7 + round(east_m / 77_236.0 * 1e7)
    items = (MissionItem(seq=0, frame=3, command=22, z=30.0),
             MissionItem(seq=1, frame=10, command=16, x=lat, y=lon, z=agl_m),
             MissionItem(seq=2, frame=3, command=21, x=lat, y=lon, z=0.0))
    return to_vehicle_items(Mission(items, SITL_HOME, Firmware.ARDUPILOT))


def _command(lb: Loopback, command: int, *params: float) -> tuple[int, list[str]]:
    before = len(lb.sent_by_vehicle)
    p = [*params, *[0.0] * (7 - len(params))]
    lb.send([mavlink.MAVLink_command_long_message(1, 1, command, 0, *p)])
    lb.advance(0.1)
    out = lb.sent_by_vehicle[before:]
    acks = [m.result for m in of_type(out, "COMMAND_ACK") if m.command == command]
    return acks[0], _texts(out)


def test_arming_waits_for_the_terrain_of_a_terrain_frame_mission():
    vehicle = _vehicle(terrain=Hills(), home_on_terrain=True, speedup=20.0)
    lb = _loop(vehicle)
    assert lb.run(UploadMachine(_terrain_mission(1500.0, 4000.0, 60.0), VEHICLE)).result().acked
    assert _command(lb, 400, 1) == (FAILED, ["Arm: waiting for terrain data"])
    gcs = Responder(Hills())
    lb.advance(40.0, gcs)
    assert vehicle.terrain_db.ready()
    corners = {(m.lat, m.lon) for m in gcs.requests}
    wp = _terrain_mission(1500.0, 4000.0, 60.0)[2]
    info = grid_info(wp.x, wp.y, 100)
    assert (int(info.grid_lat_e7), int(info.grid_lon_e7)) in corners  # the waypoint's grid
    assert _command(lb, 400, 1) == (ACCEPTED, ["Arming motors"])


@pytest.mark.slow
def test_a_terrain_frame_item_flies_over_the_served_terrain_not_the_dem():
    dem, served = Hills(), Hills(tilt=0.01)  # what the vehicle is given differs from its DEM
    vehicle = _vehicle(terrain=dem, home_on_terrain=True, speedup=20.0)
    gcs = Responder(served)
    lb = _loop(vehicle)
    mission = _terrain_mission(1500.0, 1200.0, 60.0)
    assert lb.run(UploadMachine(mission, VEHICLE)).result().acked
    lb.advance(40.0, gcs)
    assert _command(lb, 400, 1)[0] == ACCEPTED
    assert _command(lb, mavlink.MAV_CMD_MISSION_START)[0] == ACCEPTED
    lb.advance(40.0, gcs)
    assert 2 in vehicle.reached
    home = vehicle.home
    v_home = _brute_force_height(gcs.served, home.lat_deg, home.lon_deg)
    leg = [s for s in vehicle.flight.track if s.seq == 2]  # flying to the terrain waypoint
    agl = [s.alt_amsl_m - home.alt_amsl_m
           - (_brute_force_height(gcs.served, s.lat_deg, s.lon_deg) - v_home) for s in leg]
    assert agl[-1] == pytest.approx(60.0, abs=0.05)  # at the waypoint: its terrain + 60 m
    assert all(b >= a - 0.05 for a, b in zip(agl, agl[1:], strict=False))  # 30 m rel -> 60 AGL
    wp = mission[2]
    over_dem = dem.height_at(wp.lat_deg, wp.lon_deg) + 60.0
    assert abs(leg[-1].alt_amsl_m - over_dem) > 5.0  # not what the DEM would give


def test_a_terrain_item_without_terrain_triggers_the_failsafe_and_rtl():
    vehicle = _vehicle(terrain=Hills(), home_on_terrain=True, speedup=20.0)
    lb = _loop(vehicle)
    assert lb.run(UploadMachine(_terrain_mission(800.0, 0.0, 60.0), VEHICLE)).result().acked
    assert _command(lb, 400, 1, FORCE_ARM)[0] == ACCEPTED  # skips the terrain pre-arm check
    assert _command(lb, mavlink.MAV_CMD_MISSION_START)[0] == ACCEPTED
    before = len(lb.sent_by_vehicle)
    lb.advance(5.0)
    assert "Failsafe: Terrain data missing" in _texts(lb.sent_by_vehicle[before:])
    assert vehicle.mode == RTL and 1 in vehicle.reached and 2 not in vehicle.reached


# --- configuration -------------------------------------------------------------------------
def test_terrain_following_off_sends_nothing_and_refuses_terrain_missions():
    vehicle = _vehicle(terrain_following=False)
    lb = _loop(vehicle)
    lb.advance(5.0)
    assert not [m for m in lb.sent_by_vehicle if m.get_type().startswith("TERRAIN")]
    assert lb.run(UploadMachine(_terrain_mission(800.0, 0.0, 60.0), VEHICLE)).result().acked
    assert _command(lb, 400, 1) == (FAILED, ["Arm: terrain disabled"])


def test_only_the_ardupilot_profile_has_a_terrain_database():
    assert SimVehicle(SimConfig(profile=PX4)).terrain_db is None
    with pytest.raises(ValueError, match="terrain_following needs the ArduPilot profile"):
        SimConfig(profile=PX4, terrain_following=True)
    with pytest.raises(ValueError, match="terrain_spacing_m must be an int in 1..65535"):
        SimConfig(terrain_spacing_m=0)
