"""Fence and rally lists against the real ArduPilot: ArduCopter and ArduPlane SITL from
``../shared/sitl`` (upload, download, the same items; what a broken upload leaves)."""

from __future__ import annotations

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
