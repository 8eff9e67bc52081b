"""Shared helpers for the link tests: a simulator on UDP, a connected link."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import ExitStack

import pytest

from gcs_planner.link import FaultConfig, Timeouts, VehicleLink, free_udp_port
from gcs_planner.link.sim import ARDUPILOT, GENERIC, PX4, SimConfig, SimServer, SimVehicle
from gcs_planner.link.sim.profiles import VehicleProfile
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem

FAST = {Firmware.ARDUPILOT: ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0),
        Firmware.PX4: PX4.with_timing(rerequest_s=0.02, abort_s=1.0),
        Firmware.GENERIC: GENERIC.with_timing(rerequest_s=0.02, abort_s=1.0)}
"""Profiles with loopback-speed re-requests so lossy tests finish in seconds."""

BOOTED = {"boot_s": 0.0, "prearm_s": 0.0}
"""SimConfig options of a vehicle that has booted and passed its arming checks at t = 0, for
protocol tests that drive it directly from the first tick (a real one takes seconds)."""

QUICK = Timeouts(ack_s=0.1, retries=5, idle_s=0.8, item_retry_s=0.02, error_grace_s=0.3,
                 base_s=5.0, per_item_s=0.05)
"""GCS timeouts scaled to loopback; still longer than the FAST vehicle re-requests."""


def waypoints(n: int, firmware: Firmware = Firmware.ARDUPILOT, *, alt_m: float = 500.0
              ) -> Mission:
    """A neutral mission of ``n`` AMSL waypoints with distinct, exact values."""
    items = tuple(MissionItem(seq=i, frame=0, command=16, param2=2.0,
                              x=461_000_000 + 137 * i, y=-299_000_000 - 91 * i,
                              z=alt_m + 0.25 * i) for i in range(n))
    return Mission(items, Home.from_deg(46.1, -29.9, 420.0), firmware)


SimFactory = Callable[..., tuple[SimVehicle, SimServer, str]]


@pytest.fixture
def sim_udp() -> Iterator[SimFactory]:
    """Start simulators on free UDP ports; every one is stopped after the test."""
    with ExitStack() as stack:
        def start(profile: VehicleProfile = FAST[Firmware.ARDUPILOT], *,
                  faults: FaultConfig | None = None, seed: int = 0,
                  **config: object) -> tuple[SimVehicle, SimServer, str]:
            port = free_udp_port()
            vehicle = SimVehicle(SimConfig(profile=profile, **config))  # type: ignore[arg-type]
            server = stack.enter_context(
                SimServer(vehicle, f"udpin:127.0.0.1:{port}", faults=faults, seed=seed))
            return vehicle, server, f"udpout:127.0.0.1:{port}"

        yield start


@pytest.fixture
def gcs() -> Iterator[Callable[[str], VehicleLink]]:
    """Open GCS links that are closed after the test, each with its vehicle found."""
    with ExitStack() as stack:
        def connect(conn: str, **kwargs: object) -> VehicleLink:
            link = stack.enter_context(VehicleLink.open(conn, **kwargs))  # type: ignore[arg-type]
            link.wait_vehicle(3.0)
            return link

        yield connect
