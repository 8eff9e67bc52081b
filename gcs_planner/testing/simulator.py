"""Our simulated vehicle on free 127.0.0.1 UDP ports, for tests: one port for the link under
test and one for a monitor (a ``TrackRecorder``), as SITL has SERIAL0 and SERIAL1."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

from gcs_planner.link import FaultConfig, Timeouts, free_udp_port
from gcs_planner.link.sim import ARDUPILOT, GENERIC, PX4, SimConfig, SimServer, SimVehicle
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem

__all__ = ["BOOTED", "FAST_PROFILES", "LOOPBACK_TIMEOUTS", "RunningSim", "run_simulator",
           "sample_waypoints"]

FAST_PROFILES = {p.firmware: p.with_timing(rerequest_s=0.02, abort_s=1.0)
                 for p in (ARDUPILOT, PX4, GENERIC)}
"""Vehicle profiles with loopback-speed re-requests, so that lossy tests finish in seconds."""

BOOTED = {"boot_s": 0.0, "prearm_s": 0.0}
"""SimConfig options of a vehicle that has booted and passed its arming checks at t = 0, for
protocol tests that drive it directly from the first tick (a real one takes seconds)."""

LOOPBACK_TIMEOUTS = Timeouts(ack_s=0.1, retries=5, idle_s=0.8, item_retry_s=0.02,
                             error_grace_s=0.3, base_s=5.0, per_item_s=0.05)
"""GCS timeouts scaled to loopback; still longer than the FAST_PROFILES re-requests."""


def sample_waypoints(n: int, firmware: Firmware = Firmware.ARDUPILOT, *, alt_m: float = 500.0
                     ) -> Mission:
    """A neutral mission of ``n`` AMSL waypoints with distinct, exact values, each one the
    firmware keeps: ArduCopter stores a waypoint's delay but no acceptance radius
    (``AP_Mission``: WPNAV_RADIUS decides), so its sample has none; PX4's has 2 m."""
    radius = 0.0 if firmware is Firmware.ARDUPILOT else 2.0
    items = tuple(MissionItem(seq=i, frame=0, command=16, param2=radius,
                              x=461_000_000 + 137 * i, y=-299_000_000 - 91 * i,
                              z=alt_m + 0.25 * i) for i in range(n))
    return Mission(items, Home.from_deg(46.1, -29.9, 420.0), firmware)


@dataclass(frozen=True, slots=True)
class RunningSim:
    """A served simulator: connect the link under test to ``connection`` and a monitor (a
    ``TrackRecorder``) to ``monitor``; ``vehicle`` is the SimVehicle itself (take
    ``server.lock`` to inspect it while it runs)."""

    vehicle: SimVehicle
    server: SimServer
    connection: str
    monitor: str | None


@contextlib.contextmanager
def run_simulator(config: SimConfig | None = None, *, faults: FaultConfig | None = None,
                  seed: int = 0, monitor: bool = True) -> Iterator[RunningSim]:
    """Serve a ``SimVehicle(config)`` on free UDP ports of 127.0.0.1 until exit.

    Parameters
    ----------
    config
        The vehicle (None: ``SimConfig()``, an ArduPilot quadrotor at its default home).
    faults, seed
        The fault shim on both directions, and the seed of its generators.
    monitor
        Also serve a second port for a monitor (``RunningSim.monitor``); one port without.

    Raises
    ------
    OperationError
        On exit, when the server thread had died (naming why).
    """
    ports = [free_udp_port() for _ in range(2 if monitor else 1)]
    vehicle = SimVehicle(config if config is not None else SimConfig())
    with SimServer(vehicle, [f"udpin:127.0.0.1:{p}" for p in ports], faults=faults,
                   seed=seed) as server:
        yield RunningSim(vehicle, server, f"udpout:127.0.0.1:{ports[0]}",
                         f"udpout:127.0.0.1:{ports[1]}" if monitor else None)
