"""Deconfliction by departure holds: each vehicle keeps its terrain-checked mission and waits
on the ground until it can fly it apart from every vehicle scheduled before it.

Why holds, not replanning or altitude layers: a hold changes no mission item, so every
clearance, ceiling and turn the single-vehicle checks proved still holds; a layer or a replan
would have to be proved again and can break a ceiling. Holds cannot separate a vehicle from
one that loiters at its goal for good across its path, nor any pair within ``max_delay_s``
when their flights are long; those fleets are refused, naming the pair and where.

The model. A mission's flight is a timed trajectory in one local east/north/up frame of the
fleet (``timing.flight_profile``), from the first metre of its takeoff to touchdown (a
LOITER_UNLIM keeps it in the air for good: a copter at its last point, a plane anywhere on
its circle, ``FlightProfile.hold_radius_m`` about ``hold_centre``). A pair conflicts when at
one instant both are airborne and closer than ``horizontal_m`` horizontally and
``vertical_m`` vertically (``separation.first_conflict``, exact per interval); against a
circle that is its centre closer than ``horizontal_m`` plus its radius: where on it the
plane is after minutes of circling the model cannot say, so the whole circle is held. A
vehicle standing on the ground, before its hold ends or after landing, is not traffic: the
terrain clearance keeps every en-route leg above it, and vehicles sharing a field must be
able to take off in turn.

Timing margin. Each vehicle may run early or late by up to its margin (``time_margin_s`` plus
``time_margin_pct`` of its flight time), so a pair's true relative shift is anywhere within
the sum of their margins. Shifts are tested on a lattice of
``delay_step_s``; between lattice points a vehicle moves at most its top speed times half a
step, and the minima are widened by that much, so a schedule the lattice clears is clear for
every shift in the range (the airborne span is padded by half a step on the ground at each
end, so that a shifted takeoff or touchdown is covered too).

Order. Vehicles are scheduled in request order (the first has priority and never waits);
each gets the least hold, a multiple of ``delay_step_s`` up to ``max_delay_s``, that clears
all before it. Greedy: a different order might separate a fleet this one cannot.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.fleet.request import Separation
from gcs_planner.fleet.timing import FlightProfile, LocalFrame
from gcs_planner.planning.separation import (
    Trajectory,
    closest_approach,
    first_conflict,
    vertical_within,
)

__all__ = ["PairReport", "Schedule", "schedule_fleet"]

FloatArray = NDArray[np.float64]
_HORIZON_S = 1e6  # "for good": before departure and after landing


def _airborne(profile: FlightProfile, delay_s: float,
              pad_s: float) -> tuple[tuple[Trajectory, float], ...]:
    """Where the vehicle is in the air when departing at ``delay_s``, each piece with the
    radius it fills about its trajectory: its flight (padded by ``pad_s`` on the pad and at
    touchdown, 0), and its hold for good (its circle's radius; a copter's is 0)."""
    air = profile.air
    t = air.t + delay_s
    first, last = air.positions[0], air.positions[-1]
    flying = Trajectory(t, air.positions)
    if pad_s > 0:
        flying = Trajectory(np.concatenate(([t[0] - pad_s], t, [t[-1] + pad_s])),
                            np.vstack((first, air.positions, last)))
    if not profile.ends_airborne:
        return ((flying, 0.0),)
    at = last if profile.hold_centre is None else profile.hold_centre
    return ((flying, 0.0), (Trajectory(np.array([t[-1], _HORIZON_S]), np.vstack((at, at))),
                            profile.hold_radius_m))


@dataclass(frozen=True, slots=True)
class PairReport:
    """How one pair is kept apart on the schedule as planned (no timing error).

    ``horizontal_m`` is the least horizontal distance, at ``horizontal_s`` (seconds after the
    fleet's start) near ``horizontal_at`` (lat, lon, alt AMSL midway), with ``vertical_m``
    between them then. ``vertical_within_m`` is the least height difference while closer than
    the horizontal minimum (None if never that close), at ``vertical_within_s``.
    """

    a: str
    b: str
    horizontal_m: float
    horizontal_s: float
    horizontal_at: tuple[float, float, float]
    vertical_m: float
    vertical_within_m: float | None
    vertical_within_s: float | None

    def separated(self, separation: Separation) -> bool:
        """Apart by the minima: horizontally, or vertically wherever horizontally close."""
        return self.horizontal_m >= separation.horizontal_m or (
            self.vertical_within_m is not None
            and self.vertical_within_m >= separation.vertical_m)


@dataclass(frozen=True, slots=True)
class Schedule:
    """Departure holds (seconds after the fleet's start, in request order), the per-pair
    report, and whether the fleet is separated (``reason`` says why not)."""

    names: tuple[str, ...]
    delays_s: tuple[float, ...]
    durations_s: tuple[float, ...]
    pairs: tuple[PairReport, ...]
    feasible: bool
    reason: str

    def delay_of(self, name: str) -> float:
        return self.delays_s[self.names.index(name)]


class _Pair:
    """Conflicts of one pair (``b`` shifted against ``a``), memoized per lattice offset."""

    def __init__(self, a: FlightProfile, b: FlightProfile, separation: Separation) -> None:
        self.a, self.b, self.step = a, b, separation.delay_step_s
        margin = separation.margin_s(a.duration_s) + separation.margin_s(b.duration_s)
        self.reach = math.ceil(margin / self.step - 1e-9)
        half = self.step / 2
        self.horizontal = separation.horizontal_m + b.speed_m_s * half
        self.vertical = separation.vertical_m + b.vertical_m_s * half
        self.a_pieces = _airborne(a, 0.0, half)
        self.memo: dict[int, tuple[float, FloatArray, FloatArray] | None] = {}

    def at(self, offset: int) -> tuple[float, FloatArray, FloatArray] | None:
        """The first conflict with ``b`` departing ``offset`` steps after ``a``, widened."""
        if offset not in self.memo:
            found = None
            for pa, ra in self.a_pieces:
                for pb, rb in _airborne(self.b, offset * self.step, self.step / 2):
                    hit = first_conflict(pa, pb, self.horizontal + ra + rb, self.vertical)
                    if hit is not None and (found is None or hit.time_s < found[0]):
                        found = (hit.time_s, hit.position_a, hit.position_b)
            self.memo[offset] = found
        return self.memo[offset]

    def blocked(self, offset: int) -> tuple[float, float, FloatArray, FloatArray] | None:
        """A conflict for some timing error within the margin (the one nearest none): the
        relative timing error (s), then the conflict's time and positions."""
        for shift in sorted(range(-self.reach, self.reach + 1), key=abs):
            hit = self.at(offset + shift)
            if hit is not None:
                return (shift * self.step, *hit)
        return None


def schedule_fleet(profiles: Sequence[FlightProfile], separation: Separation,
                   frame: LocalFrame) -> Schedule:
    """Hold departures until every pair is separated (see the module docstring)."""
    step = separation.delay_step_s
    most = int(math.floor(separation.max_delay_s / step + 1e-9))
    delays: list[int] = []
    reason = "ok"
    for k, vehicle in enumerate(profiles):
        pairs = [_Pair(profiles[j], vehicle, separation) for j in range(k)]
        chosen = next((d for d in range(most + 1)
                       if all(p.blocked(d - delays[j]) is None for j, p in enumerate(pairs))),
                      None)
        if chosen is None:
            reason = _refusal(vehicle, pairs, delays, separation, frame)
            delays += [0] * (len(profiles) - k)
            break
        delays.append(chosen)
    delays_s = tuple(d * step for d in delays)
    reports = tuple(_report(profiles[i], profiles[j], delays_s[i], delays_s[j], separation,
                            frame)
                    for i in range(len(profiles)) for j in range(i + 1, len(profiles)))
    return Schedule(tuple(p.name for p in profiles), delays_s,
                    tuple(p.duration_s for p in profiles), reports, reason == "ok", reason)


def _refusal(vehicle: FlightProfile, pairs: list[_Pair], delays: list[int],
             separation: Separation, frame: LocalFrame) -> str:
    """Why no hold separates ``vehicle``: the pair that blocks it with no hold, and where."""
    for j, pair in enumerate(pairs):
        hit = pair.blocked(-delays[j])
        if hit is None:
            continue
        shift, t, pa, pb = hit
        lat, lon, alt = frame.to_geodetic((pa + pb) / 2)
        how = ("as scheduled" if shift == 0 else
               f"if {vehicle.name} runs {abs(shift):g} s {'late' if shift > 0 else 'early'} "
               f"against {pair.a.name}")
        return (f"{vehicle.name} cannot be separated from {pair.a.name} by a departure hold "
                f"of up to {separation.max_delay_s:g} s: with none, {how}, they come within "
                f"{pair.horizontal:.0f} m horizontally and {pair.vertical:.0f} m vertically "
                f"{t:.0f} s after the fleet's start, near {lat:.5f}, {lon:.5f}, {alt:.0f} m "
                f"AMSL (the minima {separation.horizontal_m:g} m / {separation.vertical_m:g} m "
                f"plus what {vehicle.name} flies in half a {separation.delay_step_s:g} s step; "
                f"timing margin +-{separation.time_margin_s:g} s + "
                f"{separation.time_margin_pct:g} % each)")
    return (f"{vehicle.name} cannot be separated by a departure hold of up to "
            f"{separation.max_delay_s:g} s")


def _report(a: FlightProfile, b: FlightProfile, delay_a: float, delay_b: float,
            separation: Separation, frame: LocalFrame) -> PairReport:
    """Exact minima of the pair on the planned schedule, over the time both are airborne."""
    best = None
    within = None
    for pa, ra in _airborne(a, delay_a, 0.0):
        for pb, rb in _airborne(b, delay_b, 0.0):
            approach = closest_approach(pa, pb)
            if approach is not None:  # from a circle: from its edge
                near = dataclasses.replace(approach.horizontal, distance_m=max(
                    approach.horizontal.distance_m - ra - rb, 0.0))
                if best is None or near.distance_m < best.distance_m:
                    best = near
            close = vertical_within(pa, pb, separation.horizontal_m + ra + rb)
            if close is not None and (within is None or close.distance_m < within.distance_m):
                within = close
    if best is None:  # never airborne at the same time
        return PairReport(a.name, b.name, math.inf, math.nan, (math.nan,) * 3, math.nan,
                          None, None)
    rel = best.position_b - best.position_a
    return PairReport(a.name, b.name, best.distance_m, best.time_s,
                      frame.to_geodetic((best.position_a + best.position_b) / 2),
                      float(abs(rel[2])), None if within is None else within.distance_m,
                      None if within is None else within.time_s)
