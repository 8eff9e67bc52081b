"""Mission transfers against the real ArduPilot: ArduCopter SITL from ``../shared/sitl``.

Each test boots a fresh SITL (about a second with ``--speedup 10``), so no test sees another's
mission. Skips when the binary is absent (the plugin's ``sitl`` fixture, docs/testing.md).
"""

from __future__ import annotations

import random
from collections.abc import Iterator

import pytest

from gcs_planner.link import (
    VehicleLink,
    clear_mission,
    download_items,
    download_mission,
    upload_mission,
)
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.testing import Sitl
from gcs_planner.testing import sample_waypoints as waypoints

pytestmark = pytest.mark.sitl

CM = 0.01


@pytest.fixture
def link(sitl: Sitl) -> Iterator[VehicleLink]:
    """A VehicleLink to the SITL's SERIAL0 with the vehicle found."""
    with VehicleLink.open(sitl.connection) as opened:
        vehicle = opened.wait_vehicle(5.0)
        assert vehicle.firmware is Firmware.ARDUPILOT
        yield opened


def _explain(running: Sitl) -> str:
    return f"SITL I{running.instance} pid {running.pid}; log tail:\n{running.log_tail(15)}"


def test_300_item_upload_verifies_and_downloads_the_same_items(sitl, link):
    mission = waypoints(300)
    assert all(round(i.z * 100) == i.z * 100 for i in mission.items)  # whole centimetres

    report = upload_mission(link, mission, verify=True)
    assert report.verified and report.acked and report.count == 301, _explain(sitl)

    got = download_mission(link)
    assert len(got.items) == 300
    for sent, back in zip(mission.items, got.items, strict=True):
        assert (back.seq, back.command, back.frame) == (sent.seq, sent.command, sent.frame)
        assert (back.x, back.y) == (sent.x, sent.y)  # lat/lon degE7, exact
        assert abs(back.z - sent.z) <= CM, (sent.seq, sent.z, back.z)


def test_clear_then_download_is_empty(sitl, link):
    assert upload_mission(link, waypoints(10), verify=True).verified
    assert len(download_mission(link).items) == 10

    clear_mission(link)
    assert download_items(link) == ()  # ArduPilot reports count 0, not even home
    assert download_mission(link).items == ()


def _fractional_mission(n: int = 40, seed: int = 7) -> Mission:
    """Waypoints at planner-like AMSL altitudes: arbitrary doubles, not whole centimetres.

    Includes values just above a centimetre (500.0101: sent and stored as 500.02), just
    below one (2999.99999: 3000.00) and a few centimetres (0.015: 0.02).
    """
    rng = random.Random(seed)
    alts = [1079.5895157572866, 500.0101, 1417.00049, 2999.99999, 123.456789, 250.0050001,
            0.015, 1.2345, 12.3456]
    alts += [rng.uniform(100.0, 3000.0) for _ in range(n - len(alts))]
    items = tuple(MissionItem(seq=i, frame=0, command=16, x=461_000_000 + 211 * i,
                              y=-299_000_000 - 173 * i, z=z) for i, z in enumerate(alts))
    assert all(round(z * 100) != z * 100 for z in alts)
    return Mission(items, Home.from_deg(46.1, -29.9, 420.0), Firmware.ARDUPILOT)


def test_fractional_altitudes_are_never_stored_lower(sitl, link):
    mission = _fractional_mission()

    report = upload_mission(link, mission, verify=False)
    assert report.acked, _explain(sitl)

    got = download_mission(link)
    assert len(got.items) == len(mission.items)
    for sent, back in zip(mission.items, got.items, strict=True):
        assert (back.x, back.y) == (sent.x, sent.y)
        # the sender rounds up on the wire; ArduPilot truncates to whole centimetres
        assert back.z >= sent.z - 1e-4, (sent.seq, sent.z, back.z)
        assert back.z <= sent.z + CM + 1e-4, (sent.seq, sent.z, back.z)


def test_fractional_altitudes_verify(sitl, link):
    # verify compares with what ArduPilot stores (whole centimetres, rounded up on the wire)
    report = upload_mission(link, _fractional_mission(), verify=True)
    assert report.verified, _explain(sitl)
