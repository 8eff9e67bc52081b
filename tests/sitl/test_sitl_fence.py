"""Fence and rally lists against the real ArduPilot: ArduCopter and ArduPlane SITL from
``../shared/sitl`` (upload, download, the same items; what a broken upload leaves)."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import time
from collections.abc import Iterator

import pytest

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.errors import Interrupted
from gcs_planner.link import TransferError, VehicleLink
from gcs_planner.link.fence_ops import (
    clear_fence,
    download_fence,
    download_list,
    download_rally,
    upload_fence,
    upload_list,
    upload_rally,
)
from gcs_planner.link.param_ops import get_param
from gcs_planner.mission import Firmware
from gcs_planner.mission.fence import FENCE, RallyPoint, fence_items
from gcs_planner.testing import Sitl

pytestmark = pytest.mark.sitl

# around the SITL's home (46.06, -29.94)
SITE = Zone("site", Keep.IN, Polygon(((46.050, -29.960), (46.050, -29.920),
                                      (46.075, -29.920), (46.075, -29.960))))
AIRFIELD = Zone("airfield", Keep.OUT, Circle(46.0655, -29.9455, 150.25))
MAST = Zone("mast", Keep.OUT, Polygon(((46.0701234, -29.9301234), (46.0705678, -29.9301234),
                                       (46.0703456, -29.9295678))))
FENCE_ZONES = (SITE, AIRFIELD, MAST)


def _link(running: Sitl) -> Iterator[VehicleLink]:
    with VehicleLink.open(running.connection) as opened:
        assert opened.wait_vehicle(5.0).firmware is Firmware.ARDUPILOT
        yield opened


@pytest.fixture
def link(sitl: Sitl) -> Iterator[VehicleLink]:
    yield from _link(sitl)


def _wire(zones: tuple[Zone, ...]) -> list[tuple[int, int, int, float]]:
    return [(i.command, i.x, i.y, i.param1) for i in fence_items(zones)]


def _got(link: VehicleLink) -> list[tuple[int, int, int, float]]:
    return [(i.command, i.x, i.y, i.param1) for i in download_list(link, FENCE)]


def test_fence_round_trip_on_arducopter(sitl, link):
    report = upload_fence(link, FENCE_ZONES)
    assert report.verified and report.acked and report.count == 8, sitl.log_tail(15)
    assert _got(link) == _wire(FENCE_ZONES)  # degE7 and radius exact, frame 0 back
    zones = download_fence(link)
    assert [z.keep for z in zones] == [Keep.IN, Keep.OUT, Keep.OUT]
    assert zones[1].shape == AIRFIELD.shape
    assert get_param(link, "FENCE_TOTAL").value == 4 + 1 + 3 + 2  # write_fence's count
    clear_fence(link)
    assert download_fence(link) == ()
    assert get_param(link, "FENCE_TOTAL").value == 0


def test_rally_round_trip_on_arducopter(sitl, link):
    points = (RallyPoint(46.0612345, -29.9401234, 80.0), RallyPoint(46.07, -29.93, 45.2))
    report = upload_rally(link, points)
    assert report.verified and report.count == 2, sitl.log_tail(15)
    assert download_rally(link) == (points[0], RallyPoint(46.07, -29.93, 46.0))
    assert get_param(link, "RALLY_TOTAL").value == 2


def test_a_fence_refused_at_the_end_leaves_the_old_fence(sitl, link):
    upload_fence(link, (AIRFIELD,))
    short = fence_items((MAST,))[:2]  # every item accepted, write_fence's validation fails
    with pytest.raises(TransferError, match="ERROR.*the vehicle keeps its previous fence"):
        upload_list(link, short, FENCE, retries=0)
    assert _got(link) == _wire((AIRFIELD,))


def test_more_fence_items_than_arducopter_stores_is_no_space(sitl, link):
    many = tuple(Zone(f"c{i}", Keep.OUT, Circle(46.0 + 0.001 * i, -29.9, 20.0))
                 for i in range(71))  # 560 bytes of fence storage: max_items 70
    with pytest.raises(TransferError, match="NO_SPACE"):
        upload_fence(link, many, retries=0)


def _sigint_at(done: int):
    def at(event) -> None:
        if event.stage == "upload" and event.done == done:
            os.kill(os.getpid(), signal.SIGINT)
    return at


def _download_when_idle(link: VehicleLink, timeout_s: float = 10.0):
    """ArduPilot refuses downloads (DENIED) until its own 8 s upload timeout."""
    end = time.monotonic() + timeout_s
    while True:
        try:
            return _got(link)
        except TransferError:
            if time.monotonic() > end:
                raise
            time.sleep(0.3)


def test_an_interrupted_fence_upload_leaves_the_old_fence(sitl, link):
    upload_fence(link, FENCE_ZONES)
    ring = Zone("ring", Keep.IN, Polygon(tuple(  # a 40-vertex circle around home
        (46.06 + 0.01 * math.cos(math.tau * i / 40), -29.94 + 0.01 * math.sin(math.tau * i / 40))
        for i in range(40))))
    with pytest.raises(Interrupted, match="interrupted during upload: the upload was "
                                          "cancelled; the vehicle keeps its previous fence"):
        upload_fence(link, (ring,), progress=_sigint_at(12))
    assert _download_when_idle(link) == _wire(FENCE_ZONES), sitl.log_tail(15)


def test_fence_round_trip_on_arduplane(plane_factory):
    plane = plane_factory()
    for link in _link(plane):
        report = upload_fence(link, FENCE_ZONES)
        assert report.verified, plane.log_tail(15)
        assert _got(link) == _wire(FENCE_ZONES)


# --- fly --fence on ArduCopter ---------------------------------------------------------------
_open = contextlib.contextmanager(_link)
FLY_START, FLY_GOAL = (46.117, -29.93373), (46.11256, -29.91541)  # test_sitl_flight's valley
FLY_ZONES = [
    {"name": "valley", "keep": "in", "polygon": [[46.105, -29.945], [46.105, -29.905],
                                                 [46.125, -29.905], [46.125, -29.945]]},
    {"name": "mast", "keep": "out", "circle": {"lat": 46.122, "lon": -29.915,
                                               "radius_m": 150}},
]


def test_fly_fence_flies_inside_the_enforced_fence_on_arducopter(sitl_factory):
    """ArduCopter's FENCE_TYPE 7 also enforces its 150 m circle round home and the 100 m
    ceiling: the operator (this test) widens them, fly --fence changes only FENCE_ENABLE."""
    from gcs_planner.app import PlannerService
    from gcs_planner.app.fly import fly_plan
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.link.param_ops import set_param
    from gcs_planner.request import parse_request

    service = PlannerService()
    result = service.plan(parse_request({
        "route": {"start": {"lat": FLY_START[0], "lon": FLY_START[1], "alt_m": 40},
                  "goal": {"lat": FLY_GOAL[0], "lon": FLY_GOAL[1], "alt_m": 40}},
        "planner": {"iterations": 150, "seed": 2}, "airspace": {"margin_m": 25},
        "zones": FLY_ZONES, "mission": {"speed_m_s": 12, "takeoff_alt_m": 40}}))
    assert result.feasible, result.reason
    sitl = sitl_factory(home=result.mission.home)
    with _open(sitl) as link:
        set_param(link, "FENCE_RADIUS", 3000)
        set_param(link, "FENCE_ALT_MAX", 400)
    armed = []
    flown = fly_plan(result, Connection(sitl.connection, heartbeat_s=15.0, transfer_s=15.0),
                     fence=True, on_fence=armed.append, progress=None, backup_path=None,
                     backup_vehicle=None, on_preflight=None)
    assert flown.flight is not None and flown.flight.landed, sitl.log_tail(20)
    assert armed[0].report.verified and armed[0].enabled == 1 and armed[0].check.types == 7
    with _open(sitl) as link:
        assert get_param(link, "FENCE_ENABLE").value == 1
        assert get_param(link, "FENCE_TYPE").value == 7  # left as it was
        assert _got(link) == _wire(result.request.airspace.zones)
        assert get_param(link, "FENCE_TOTAL").value == 4 + 1 + 2
