"""How a plane moves in ``fleet.timing``'s model, vertex by vertex at one ground speed: the
takeoff run and climb-out, straight legs sloping at most at its climb/sink rate, circles
joined at their tangent and flown in ``RING_CHORDS`` chords a lap (``FlownPlane``), with the
constants measured on ArduPlane SITL.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gcs_planner.mission.plane_track import RING_CHORDS
from gcs_planner.planning.separation import Trajectory
from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["FlownPlane", "CIRCLE_VZ_SHARE", "CLIMB_OUT_DEG", "LIFT_OFF_M", "LIFT_OFF_S"]

LIFT_OFF_M, LIFT_OFF_S, CLIMB_OUT_DEG = 14.0, 2.5, 19.5
"""NAV_TAKEOFF on SITL: lift-off after 14 m in 2.5 s, then a climb at 18-20 deg along the heading
(``mission.plane_track`` proves the takeoff up to the latest it can end: 60 m, TECS_CLMB_MAX)."""

CIRCLE_VZ_SHARE = 0.68
"""What a plane climbs or sinks banked on a circle, of TECS_CLMB_MAX/TECS_SINK_MAX: SITL made
3.4 m/s up and 3.3 down where 5 were asked."""

FloatArray = NDArray[np.float64]


class FlownPlane:
    """A plane's timed vertices (east, north, up), appended leg by leg at one ground speed.

    Bearings are radians clockwise from north, a point on a circle ``c + r (sin, cos)``;
    ``course`` the unit horizontal direction it flies last (None before it moves).
    """

    def __init__(self, start: FloatArray, speed_m_s: float, flight: PlaneFlight) -> None:
        self.t, self.p = [0.0], [np.asarray(start, dtype=np.float64)]
        self.speed, self.flight = speed_m_s, flight
        self.course: FloatArray | None = None

    @property
    def here(self) -> FloatArray:
        return self.p[-1]

    def _add(self, dt: float, point: FloatArray) -> None:
        if dt > 1e-9:
            self.t.append(self.t[-1] + dt)
            self.p.append(np.asarray(point, dtype=np.float64))

    def take_off(self, top: FloatArray) -> None:
        """The ground run towards ``top`` (the latest the climb-out can end), then the climb
        at ``CLIMB_OUT_DEG`` to its altitude: where the next item is flown from."""
        start = self.here
        way = top[:2] - start[:2]
        length = float(np.hypot(*way))
        if length < 1e-6:
            return
        self.course = way / length
        run = min(LIFT_OFF_M, length)
        out = min(length, run + max(float(top[2] - start[2]), 0.0)
                  / math.tan(math.radians(CLIMB_OUT_DEG)))
        self._add(LIFT_OFF_S * run / LIFT_OFF_M, np.append(start[:2] + self.course * run,
                                                           start[2]))
        self._add((out - run) / self.speed, np.append(start[:2] + self.course * out, top[2]))

    def line(self, to: FloatArray, share: float | None = None) -> None:
        """Straight to ``to`` at the ground speed, sloping to its altitude no faster than the
        climb/sink rate (what it cannot make it makes up on the next leg); with ``share``
        (towards a circle) climbing or sinking at that share of the rate until there."""
        here = self.here
        way = to[:2] - here[:2]
        length = float(np.hypot(*way))
        if length < 1e-6:
            return
        dt = length / self.speed
        dz = float(to[2] - here[2])
        rate = self.flight.climb_m_s if dz > 0 else self.flight.sink_m_s
        self.course = way / length
        if share is not None and abs(dz) < share * rate * dt:  # level before the end
            s = abs(dz) / (share * rate * dt)
            self._add(s * dt, np.append(here[:2] + s * way, to[2]))
            self._add((1.0 - s) * dt, to)
            return
        dz = math.copysign(min(abs(dz), (share or 1.0) * rate * dt), dz)
        self._add(dt, np.array((to[0], to[1], here[2] + dz)))

    def join(self, centre: FloatArray, radius: float, sense: float) -> float:
        """Fly onto the circle (from outside at its tangent, from inside straight out along
        the course), towards ``centre``'s altitude at the circle's rate (its altitude is
        the target from the item's start: no slope); the bearing where it joins."""
        rel = self.here[:2] - centre[:2]
        d = float(np.hypot(*rel))
        if d > radius + 1e-6:
            theta = math.atan2(rel[0], rel[1]) + sense * math.acos(radius / d)
        elif d < radius - 1e-6:
            u = self.course if self.course is not None else (
                rel / d if d > 1e-9 else np.array((0.0, 1.0)))
            along = float(rel @ u)
            out = rel + (-along + math.sqrt(along**2 - d**2 + radius**2)) * u
            theta = math.atan2(out[0], out[1])
        else:
            return math.atan2(rel[0], rel[1])
        self.line(np.array((centre[0] + radius * math.sin(theta),
                            centre[1] + radius * math.cos(theta), centre[2])), CIRCLE_VZ_SHARE)
        return theta

    def orbit(self, centre: FloatArray, radius: float, sense: float, theta: float,
              leave_to: FloatArray | None, sweep: float | None = None) -> None:
        """Round the circle from bearing ``theta``: until at ``centre``'s altitude (at
        ``CIRCLE_VZ_SHARE`` of the climb/sink rate) and then on until its tangent points at
        ``leave_to`` (None: no further), or for ``sweep`` radians whatever its altitude."""
        z0 = float(self.here[2])
        dz = float(centre[2]) - z0
        rate = CIRCLE_VZ_SHARE * (self.flight.climb_m_s if dz > 0 else self.flight.sink_m_s)
        omega = self.speed / radius
        level = omega * abs(dz) / rate  # the angle flown to the altitude
        if sweep is None:
            sweep = level
            if leave_to is not None:
                rel = leave_to - centre[:2]
                d = float(np.hypot(*rel))
                exit_at = math.atan2(rel[0], rel[1]) - sense * math.acos(min(radius / d, 1.0))
                more = (sense * (exit_at - (theta + sense * level))) % (2.0 * math.pi)
                sweep += 0.0 if more > 2.0 * math.pi - 1e-9 else more
        chord = 2.0 * math.pi / RING_CHORDS
        angles = np.unique(np.concatenate((np.arange(chord, sweep, chord),
                                           [level] if 0 < level < sweep else [], [sweep])))
        t0 = self.t[-1]
        for a in angles[angles > 1e-12]:
            bearing = theta + sense * a
            dt = a / omega
            z = z0 + math.copysign(min(rate * dt, abs(dz)), dz)
            self.t.append(t0 + dt)
            self.p.append(np.array((centre[0] + radius * math.sin(bearing),
                                    centre[1] + radius * math.cos(bearing), z)))
        end = theta + sense * sweep
        self.course = sense * np.array((math.cos(end), -math.sin(end)))

    def trajectory(self) -> Trajectory:
        return Trajectory(np.array(self.t), np.array(self.p))
