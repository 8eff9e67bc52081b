"""The kinematic flight of each airframe: a copter's (``Flight``) or a plane's
(``PlaneFlight``), as the vehicle's facts say (``FirmwareProfile.kinematics``)."""

from __future__ import annotations

from gcs_planner.link.sim.flight import Flight
from gcs_planner.link.sim.plane import PlaneFlight
from gcs_planner.mission.model import Home
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["flight_for", "KINEMATICS"]

KINEMATICS = ("copter", "plane")


def flight_for(facts: FirmwareProfile, home: Home, *,
               terrain: HeightSource | None = None, heading_deg: float = 0.0) -> Flight:
    """The flight of ``facts``'s airframe from ``home`` at its firmware's rates; a plane's
    RTL altitude is its RTL_ALTITUDE default (100 m when the table has none), and it points
    at ``heading_deg`` on the ground."""
    if facts.kinematics == "plane":
        try:
            rtl_alt_m = facts.params.default("RTL_ALTITUDE")
        except KeyError:
            rtl_alt_m = 100.0
        return PlaneFlight(home, rates=facts.rates, terrain=terrain, rtl_alt_m=rtl_alt_m,
                           heading_deg=heading_deg)
    if facts.kinematics != "copter":
        raise ValueError(f"unknown kinematics {facts.kinematics!r}; expected one of "
                         f"{', '.join(KINEMATICS)}")
    return Flight(home, terrain=terrain, rates=facts.rates)
