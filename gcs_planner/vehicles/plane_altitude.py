"""How ArduPlane flies the altitudes of a run of waypoints, and the altitudes to command so
that it flies a given profile (a survey's height above the ground).

ArduPlane slopes its target altitude along a leg only when the leg changes the altitude by
ALT_SLOPE_MIN (15 m) or more (``Plane::set_offset_altitude_location``: the offset from
the previous waypoint's altitude is zeroed below it); a smaller change is targeted at once,
from the leg's start. TECS then follows the target as a first-order lag.

Measured on ArduPlane SITL (4.7.0-dev, plane.parm) over nine survey lines of 960 m up a
7-9 % slope, 100 m above our DEM: commanded at the held height, it flew 8.6 m below it and
7.9 m above; this model, with a time constant of ``TECS_TIME_CONSTANT_S`` (100 m of flight
at its 23.3 m/s there), predicted every flown altitude on the lines within 1.4-2.7 m.
Commanded by ``commanded_altitudes`` instead, it flew 96.9-104.4 m above our DEM there
(the model said 96.5-102.8 m), and 98.5-100.7 m over gentler ground.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import lsq_linear

from gcs_planner.vehicles.flight_limits import ALT_SLOPE_MIN_M

__all__ = ["TECS_TIME_CONSTANT_S", "flown_altitudes", "commanded_altitudes"]

FloatArray = NDArray[np.float64]

TECS_TIME_CONSTANT_S = 4.3
WINDOW = 60
OVERLAP = 20
"""Waypoints solved together by ``commanded_altitudes``, and how many of them are solved
again with the next window (a survey's are 50 m apart at most: 1 km, ten lags)."""


def _legs(s_wp: FloatArray, s: FloatArray) -> NDArray[np.intp]:
    """The leg (from waypoint i to i + 1) each distance ``s`` lies on; a waypoint's own
    distance starts the leg after it, the last waypoint's ends the last leg."""
    return np.clip(np.searchsorted(s_wp, s, side="right") - 1, 0, len(s_wp) - 2)


def _on_leg(z_from: FloatArray, z_to: FloatArray, y: FloatArray, length: FloatArray,
            x: FloatArray, lag_m: float, slope_min_m: float) -> FloatArray:
    """The altitude flown ``x`` m into legs ``length`` m long from waypoints at ``z_from``
    to ones at ``z_to``, entered at ``y``: the target at ``z_to`` at once when the leg
    changes by less than ``slope_min_m``, else sloped along it; the lag either way."""
    w = np.exp(-x / lag_m)
    rise = z_to - z_from
    at_once = (np.abs(rise) < slope_min_m) | (length <= 0)
    g = np.divide(rise, length, out=np.zeros_like(rise), where=~at_once)
    sloped = z_from + g * x - g * lag_m * (1.0 - w) + (y - z_from) * w
    return np.where(at_once, z_to + (y - z_to) * w, sloped)


def flown_altitudes(s_wp: FloatArray, z_wp: FloatArray, lag_m: float, s: FloatArray, *,
                    y0: float | None = None, slope_min_m: float = ALT_SLOPE_MIN_M
                    ) -> FloatArray:
    """The altitude flown at the distances ``s`` along a run of waypoints at distances
    ``s_wp`` (increasing) commanded at ``z_wp``, entered at the first at ``y0`` (its own
    altitude by default), by a plane whose height lags its target by ``lag_m`` of flight
    (NaN outside the run)."""
    s_wp, z_wp, s = (np.asarray(a, dtype=np.float64) for a in (s_wp, z_wp, s))
    length = np.diff(s_wp)
    entered = np.empty(len(length))  # the altitude each leg is entered at
    y = float(z_wp[0]) if y0 is None else float(y0)
    for i in range(len(length)):
        entered[i] = y
        y = float(_on_leg(z_wp[i:i + 1], z_wp[i + 1:i + 2], entered[i:i + 1],
                          length[i:i + 1], length[i:i + 1], lag_m, slope_min_m)[0])
    leg = _legs(s_wp, s)
    out = _on_leg(z_wp[leg], z_wp[leg + 1], entered[leg], length[leg], s - s_wp[leg],
                  lag_m, slope_min_m)
    out[(s < s_wp[0]) | (s > s_wp[-1])] = np.nan
    return out


def _response(s_wp: FloatArray, lag_m: float, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The altitude flown at ``s`` as ``A @ z + b * y0`` for waypoint altitudes ``z`` whose
    legs all change by less than ALT_SLOPE_MIN (each targeted at once, from its start)."""
    n = len(s_wp)
    leg = _legs(s_wp, s)
    w = np.exp(-(s - s_wp[leg]) / lag_m)
    e = np.exp(-np.diff(s_wp) / lag_m)
    entered = np.zeros((n - 1, n + 1))  # row i: the altitude entering leg i, over (z, y0)
    entered[0, n] = 1.0
    for i in range(1, n - 1):
        entered[i] = e[i - 1] * entered[i - 1]
        entered[i, i] += 1.0 - e[i - 1]
    rows = w[:, None] * entered[leg]
    rows[np.arange(len(s)), leg + 1] += 1.0 - w
    return rows[:, :n], rows[:, n]


def commanded_altitudes(s_wp: FloatArray, s: FloatArray, target: FloatArray,
                        weight: FloatArray, lag_m: float, *, max_step_m: FloatArray,
                        smooth_m: float = 0.1) -> FloatArray:
    """The waypoint altitudes (at distances ``s_wp`` along a run, increasing) that make the
    plane fly nearest, by weighted least squares, the altitudes ``target`` at distances
    ``s``; the first waypoint is at its own target (it is arrived at) and the plane enters
    there at it. Each leg changes the altitude by ``max_step_m`` (one per leg) at most: the
    climb it may be written with, and less than ALT_SLOPE_MIN, as this model assumes.
    ``smooth_m`` weighs the change of climb from leg to leg (per metre of target), so that
    the commands stay a smooth run of small steps rather than a ringing one: inverting the
    lag exactly amplifies every bump of the ground. ``flown_altitudes`` says what they
    give.

    Solved ``WINDOW`` waypoints at a time, each window's first ``WINDOW - OVERLAP`` kept
    and the next entered where the plane is then modelled to be: a command's effect has
    decayed to nothing ``OVERLAP`` waypoints on, and a survey of thousands of waypoints
    is solved in linear time and memory."""
    s_wp, s, target, weight, max_step_m = (np.asarray(a, dtype=np.float64)
                                           for a in (s_wp, s, target, weight, max_step_m))
    n = len(s_wp)
    z = np.empty(n)
    z[0] = float(np.interp(s_wp[0], s, target))
    y, i = float(z[0]), 0
    while i < n - 1:
        j = min(n - 1, i + WINDOW)
        mine = (s >= s_wp[i]) & (s <= s_wp[j])
        z[i + 1:j + 1] = _window(s_wp[i:j + 1], s[mine], target[mine], weight[mine], lag_m,
                                 max_step_m[i:j], smooth_m, float(z[i]), y)
        keep = j if j == n - 1 else i + WINDOW - OVERLAP
        y = float(flown_altitudes(s_wp[i:keep + 1], z[i:keep + 1], lag_m, s_wp[keep:keep + 1],
                                  y0=y)[0])
        i = keep
    return z


def _window(s_wp: FloatArray, s: FloatArray, target: FloatArray, weight: FloatArray,
            lag_m: float, max_step_m: FloatArray, smooth_m: float, z0: float, y0: float
            ) -> FloatArray:
    """``commanded_altitudes`` of the waypoints after the first (at ``z0``, the plane
    entering it at ``y0``): the legs' steps, bounded, by least squares."""
    n = len(s_wp)
    a, b = _response(s_wp, lag_m, s)
    bend = np.zeros((max(n - 2, 0), n))
    idx = np.arange(n - 2)
    bend[idx, idx], bend[idx, idx + 1], bend[idx, idx + 2] = 1.0, -2.0, 1.0
    scale = math.sqrt(smooth_m * len(s) / max(n - 2, 1))
    rows = np.vstack([a * weight[:, None], scale * bend])
    rhs = np.concatenate([(target - b * y0) * weight, np.zeros(len(bend))])
    steps = np.tril(np.ones((n, n - 1)), -1)  # z = z0 + the steps before
    fit = lsq_linear(rows @ steps, rhs - rows.sum(axis=1) * z0,
                     bounds=(-max_step_m, max_step_m), method="bvls")
    return z0 + (steps @ fit.x)[1:]
