"""The words of the flight watch's alarm lines, what came of the mode it commanded, and when
the vehicle last made progress."""

from __future__ import annotations

import math

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.modes import armed, mode_name
from gcs_planner.link.flight.state import Position
from gcs_planner.link.flight.switch import Switch, Verdict
from gcs_planner.link.mav import Message, result_name

__all__ = ["PROGRESS_M", "where_text", "vehicle_text", "switch_text", "ProgressTracker"]

PROGRESS_M = 2.0
"""Closer to the item flown, or beyond the altitudes seen on it, by this much (metres): progress.
Above the GPS noise of a vehicle at rest, below what a flying one covers in a second."""


def where_text(position: Position | None) -> str:
    """``at lat, lon, alt m AMSL, agl m above our DEM`` for an alarm line."""
    if position is None:
        return "at an unknown position (no GLOBAL_POSITION_INT heard)"
    p = position
    agl = ("AGL unknown (not over our DEM)" if math.isnan(p.agl_m)
           else f"{p.agl_m:.1f} m above our DEM")
    return f"at {p.lat_deg:.6f}, {p.lon_deg:.6f}, {p.alt_amsl_m:.1f} m AMSL, {agl}"


def vehicle_text(vehicle: Vehicle, heartbeat: Message | None) -> str:
    """``the vehicle is armed in LOITER`` from its last HEARTBEAT."""
    if heartbeat is None:
        return "nothing heard from the vehicle"
    state = "armed" if armed(heartbeat) else "disarmed"
    return f"the vehicle is {state} in {mode_name(vehicle, heartbeat)}"



def switch_text(switch: Switch, name: str, verify_s: float) -> str:
    """What came of the mode ``name`` commanded after an alarm: took it, refused it, or not
    shown in time (and whether it was ACKed)."""
    if switch.verdict is Verdict.SHOWN:
        return "the vehicle took it"
    if switch.verdict is Verdict.REFUSED:
        assert switch.ack is not None
        return f"the vehicle refused it ({result_name(switch.ack, 'MAV_RESULT')})"
    said = "" if switch.ack is not None else ", no COMMAND_ACK"
    return f"no HEARTBEAT in {name} within {verify_s:g} s{said}"


class ProgressTracker:
    """When the vehicle last made progress on the item it flies: a new item, closer to it
    by ``PROGRESS_M``, or beyond the altitudes seen on it by as much (a takeoff climb, a
    landing descent, an RTL's climb). A wreck makes none; GPS noise at rest stays within."""

    def __init__(self) -> None:
        self.seq: int | None = None
        self.best_m = math.inf
        self.alt_lo = self.alt_hi = math.nan
        self.at = math.inf

    def restart(self, now: float) -> None:
        """Progress now (the start, an item reached)."""
        self.at = now

    def update(self, pos: Position, seq: int | None, away_m: float, now: float) -> None:
        """``pos`` heard while flying item ``seq``, ``away_m`` from it (NaN: not positional)."""
        if seq != self.seq:
            self.seq, self.best_m, self.at = seq, math.inf, now
            self.alt_lo = self.alt_hi = pos.alt_amsl_m
            return
        moved = False
        if math.isfinite(away_m) and (away_m < self.best_m - PROGRESS_M
                                      or not math.isfinite(self.best_m)):
            self.best_m, moved = away_m, True
        if pos.alt_amsl_m > self.alt_hi + PROGRESS_M:
            self.alt_hi, moved = pos.alt_amsl_m, True
        if pos.alt_amsl_m < self.alt_lo - PROGRESS_M:
            self.alt_lo, moved = pos.alt_amsl_m, True
        if moved:
            self.at = now
