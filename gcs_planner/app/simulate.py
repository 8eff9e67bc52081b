"""Simulated vehicles: the configuration ``sim`` boots one with, a simulator serving on
MAVLink connections, and one beside a plan on a free loopback port (``demo``, tests)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.result import PlanResult
from gcs_planner.app.terrain import load_terrain
from gcs_planner.errors import InputError
from gcs_planner.mission.model import Home

if TYPE_CHECKING:
    from gcs_planner.link.sim import SimConfig, SimServer

__all__ = ["sim_config", "simulator", "simulated_vehicle"]


def sim_config(profile: str, *, home: tuple[float, float, float | None] | None = None,
               dem: Path | None = None, capacity: int | None = None, speedup: float = 1.0,
               airframe: str | None = None, gps_fix: str = "3d", battery_pct: float = 100.0
               ) -> SimConfig:
    """A simulated vehicle of ``profile`` booting at ``home`` (lat, lon degrees, AMSL metres
    or None: the ground of ``dem`` there, else the default's), with ``dem`` as its ground;
    its faults: the airframe its HEARTBEAT reports (``airframe``, a name of
    ``link.sim.AIRFRAMES``; None: a quadrotor), the best GPS fix (``SimConfig.gps_fix``)
    and the charge at boot.

    InputError names ``dem`` (a file that cannot be read) or ``home`` (no ground there).
    """
    from gcs_planner.link.sim import AIRFRAMES, SimConfig, vehicle_profile

    terrain = load_terrain(dem, field="dem")
    default = SimConfig()
    lat, lon, alt = (default.home.lat_deg, default.home.lon_deg, None) if home is None else home
    try:
        return SimConfig(profile=vehicle_profile(profile), capacity=capacity, speedup=speedup,
                         home=Home.from_deg(lat, lon,
                                            default.home.alt_amsl_m if alt is None else alt),
                         terrain=terrain, home_on_terrain=alt is None and terrain is not None,
                         mav_type=default.mav_type if airframe is None else AIRFRAMES[airframe],
                         gps_fix=gps_fix, battery_pct=battery_pct)
    except ValueError as err:  # no ground height there
        hint = "; give --home LAT,LON[,ALT]" if home is None else ""
        raise InputError(f"{err} in {dem}{hint}", field="home") from None


def simulator(config: SimConfig, listen: Sequence[str], *, loss: float = 0.0,
              duplicate: float = 0.0, reorder: float = 0.0, delay_s: float = 0.0,
              seed: int = 0) -> SimServer:
    """A simulated vehicle of ``config`` on every connection of ``listen``, each packet
    through the seeded fault shim (probabilities per packet and direction); a context
    manager whose exit closes the sockets, ``serve_forever`` until Ctrl-C."""
    from gcs_planner.link import FaultConfig
    from gcs_planner.link.sim import SimServer, SimVehicle

    faults = FaultConfig(loss=loss, duplicate=duplicate, reorder=reorder, delay_s=delay_s)
    return SimServer(SimVehicle(config), list(listen), faults=faults, seed=seed)


@contextmanager
def simulated_vehicle(result: PlanResult, *, speedup: float = 50.0,
                      profile: str | None = None) -> Iterator[str]:
    """A simulated vehicle at the plan's start on a free loopback port; yields the GCS side."""
    from gcs_planner.link import free_udp_port
    from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, vehicle_profile

    port = free_udp_port()
    name = profile or result.request.mission.firmware
    config = SimConfig(profile=vehicle_profile(name), home=result.mission.home or Home(0, 0, 0),
                       speedup=speedup, terrain=result.terrain)
    with SimServer(SimVehicle(config), f"udpin:127.0.0.1:{port}"):
        yield f"udpout:127.0.0.1:{port}"
