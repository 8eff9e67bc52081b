"""The terrain server's protocol on a fake clock: stream request, pacing, merged and lost
requests, voids and DEM edges, a lossy link (the background runner on a real link is
tested against ArduPilot SITL in test_sitl_terrain.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.link.mav import Peer, mavlink
from gcs_planner.link.terrain_server import BLOCKS_PER_S, TerrainServer
from gcs_planner.terrain.ardupilot_grid import MASK_ALL, Block, block_heights, grid_info
from gcs_planner.terrain.default_tile import default_dem

VEHICLE = Peer(1, 1)
HOME = grid_info(460_600_000, -299_400_000, 100)
CORNER = (int(HOME.grid_lat_e7), int(HOME.grid_lon_e7))
NORTH_EDGE = grid_info(462_490_000, -299_000_000, 100)  # rows beyond 46.25 N, off the tile


def _from(peer: Peer, msg):
    """``msg`` as the link would hand it over: packed by ``peer`` and decoded."""
    mav = mavlink.MAVLink(None, srcSystem=peer.system, srcComponent=peer.component)
    return mav.decode(bytearray(msg.pack(mav)))


def _request(corner=CORNER, mask=MASK_ALL, peer=VEHICLE, spacing=100):
    return _from(peer, mavlink.MAVLink_terrain_request_message(*corner, spacing, mask))


def _report(pending, loaded):
    return _from(VEHICLE, mavlink.MAVLink_terrain_report_message(
        *CORNER, 100, 1400.0, 10.0, pending, loaded))


def _drain(server, t0, t1, dt=0.02):
    """Tick from t0 to t1; every TERRAIN_DATA sent, with its send time."""
    sent, t = [], t0
    while t <= t1 + 1e-9:
        sent += [(t, m) for m in server.on_tick(t) if m.get_type() == "TERRAIN_DATA"]
        t += dt
    return sent


@pytest.fixture(scope="module")
def dem():
    return default_dem()


def test_it_asks_for_the_terrain_stream_until_the_vehicle_speaks(dem):
    server = TerrainServer(dem, VEHICLE)
    (ask,) = server.start(0.0)
    assert ask.get_type() == "REQUEST_DATA_STREAM"
    assert (ask.target_system, ask.req_stream_id, ask.start_stop) == (
        1, mavlink.MAV_DATA_STREAM_EXTRA3, 1)
    asks = [m for t in np.arange(0, 60, 0.5) for m in server.on_tick(float(t))]
    assert len(asks) == 5  # 6 in all, 5 s apart, then it gives up
    server = TerrainServer(dem, VEHICLE)
    server.start(0.0)
    server.on_message(_report(56, 0), 1.0)
    assert [m for t in np.arange(1, 30, 0.5) for m in server.on_tick(float(t))] == []


def test_a_full_request_is_answered_block_by_block_from_the_dem(dem):
    server = TerrainServer(dem, VEHICLE)
    server.start(0.0)
    assert server.on_message(_request(), 0.0) == []
    sent = _drain(server, 0.0, 3.0)
    assert len(sent) == 56
    assert sorted(m.gridbit for _, m in sent) == list(range(56))
    for _, m in sent:
        assert (m.lat, m.lon, m.grid_spacing) == (*CORNER, 100)
        want = block_heights(dem, Block(*CORNER, 100, m.gridbit))
        assert want is not None and list(m.data) == want.tolist()
    s = server.stats
    assert (s.requests, s.sent, s.blocks, s.unavailable, s.queued) == (1, 56, 56, 0, 0)


def test_sending_is_paced_for_a_radio(dem):
    server = TerrainServer(dem, VEHICLE, blocks_per_s=20.0)
    server.start(0.0)
    server.on_message(_request(), 0.0)
    times = np.array([t for t, _ in _drain(server, 0.0, 5.0)])
    assert (times <= 1e-9).sum() == 8  # a burst of 8, then 20 per second
    assert times[-1] == pytest.approx((56 - 8) / 20.0, abs=0.05)
    assert BLOCKS_PER_S * 55 < 0.5 * 57600 / 10  # under half a 57600-baud radio's bytes


def test_a_repeated_request_merges_and_a_lost_block_is_sent_again(dem):
    server = TerrainServer(dem, VEHICLE)
    server.start(0.0)
    server.on_message(_request(mask=0b1111), 0.0)
    server.on_message(_request(mask=0b1111), 0.0)  # re-asked before anything went out
    first = _drain(server, 0.0, 1.0)
    assert [m.gridbit for _, m in first] == [0, 1, 2, 3]
    server.on_message(_request(mask=0b0100), 2.0)  # bit 2 was lost on the way
    assert [m.gridbit for _, m in _drain(server, 2.0, 3.0)] == [2]
    assert (server.stats.sent, server.stats.blocks, server.stats.requests) == (5, 4, 3)


def test_the_latest_asked_grid_is_served_first(dem):
    server = TerrainServer(dem, VEHICLE, blocks_per_s=1.0)
    server.start(0.0)
    other = grid_info(460_900_000, -299_400_000, 100)
    server.on_message(_request(mask=0b11), 0.0)
    server.on_message(_request((int(other.grid_lat_e7), int(other.grid_lon_e7)), 0b1), 0.0)
    (first, *_) = [m for _, m in _drain(server, 0.0, 0.0)]
    assert (first.lat, first.gridbit) == (int(other.grid_lat_e7), 0)


def test_blocks_off_the_dem_are_not_sent_and_reported_once(dem):
    warnings: list[str] = []
    server = TerrainServer(dem, VEHICLE, warn=warnings.append)
    server.start(0.0)
    corner = (int(NORTH_EDGE.grid_lat_e7), int(NORTH_EDGE.grid_lon_e7))
    for t in (0.0, 2.0, 4.0):
        server.on_message(_request(corner), t)
    sent = _drain(server, 0.0, 6.0)
    rows = {m.gridbit // 8 for _, m in sent}
    s = server.stats
    assert s.blocks == len({m.gridbit for _, m in sent}) and s.blocks + s.unavailable == 56
    assert 0 in rows and 6 not in rows and s.unavailable >= 8
    assert len(warnings) == 1 and "outside our DEM" in warnings[0]


def test_other_systems_and_bad_spacings_are_ignored(dem):
    server = TerrainServer(dem, VEHICLE)
    server.start(0.0)
    server.on_message(_request(peer=Peer(2, 1)), 0.0)
    server.on_message(_request(spacing=0), 0.0)
    assert _drain(server, 0.0, 2.0) == []
    server.on_message(_report(3, 53), 0.0)
    assert (server.stats.pending, server.stats.loaded) == (3, 53)


def test_a_lossy_link_still_fills_the_vehicle_grid(dem):
    """A vehicle modelled as AP_Terrain: re-asks for its missing bits every 2 s; 30 % of the
    TERRAIN_DATA and of its requests are lost (seeded)."""
    rng = np.random.default_rng(7)
    server = TerrainServer(dem, VEHICLE)
    server.start(0.0)
    have, t, ask_at = 0, 0.0, 0.0
    while have != MASK_ALL and t < 60.0:
        if t >= ask_at:
            ask_at = t + 2.0
            if rng.random() > 0.3:
                server.on_message(_request(mask=MASK_ALL & ~have), t)
        for msg in server.on_tick(t):
            if msg.get_type() == "TERRAIN_DATA" and rng.random() > 0.3:
                have |= 1 << msg.gridbit
        t += 0.02
    assert have == MASK_ALL
    assert t < 20.0
    assert server.stats.sent > 56  # some went twice
