"""How far real ArduCopter (SITL) and our simulator depart in time from the separation model.

``gcs_planner.planning.separation.trajectory_from_path`` times a mission's flight track leg by
leg: max(horizontal length / cruise speed, climb / max climb rate, descent / max descent rate),
with vertical takeoff and landing legs. Fleet deconfliction by departure delays relies on
those time stamps, so this bench plans ``missions/demo.toml``, builds that model trajectory
(home on the ground, the flight track, a vertical landing onto the DEM at the goal, local ENU
metres at home, timed with ArduCopter's vertical rates read from the vehicle), then flies the
same plan

- on ArduCopter SITL (``../shared/sitl``) exactly as ``tests/sitl/test_sitl_terrain.py`` does
  (``gcs_planner.testing.arducopter()`` at the route's start, ``PlannerService().fly``, which
  serves the DEM to SITL's terrain requests), recording a second connection (SERIAL1) with
  the vehicle's boot time of every GLOBAL_POSITION_INT (10 Hz), MISSION_ITEM_REACHED,
  arming, STATUSTEXT, and the timing parameters (PARAM_REQUEST_READ), and
- on our simulator (``gcs_planner.app.simulated_vehicle``), whose FlightLog carries
  positions in its simulated time.

Times run from the takeoff start (the vehicle first 1 m above home; the model's instant at
1 m). Reported per flight: the model's time at every reached item against the observed one,
per-leg durations, the along-track lead/lag (for each recorded position the model time at the
nearest point of the model path minus the observed time: > 0 means the vehicle is ahead of
the model), max |lag| and lag as % of elapsed time, and the horizontal/3D position error at
equal times. Model variants explained by a few ArduCopter parameters (landing at LAND_SPEED
below LAND_ALT_LOW, acceleration and jerk at every speed change, takeoff spool-up) are scored
the same way, and the timing margin that bounds the observed error is derived.

    python bench/trajectory_timing.py [--save /tmp/flights.json | --load /tmp/flights.json]
        [--no-sitl] [--no-sim] [--sim-speedup 10] [--sitl-speedup 10] [--speed M_S]
        [--top-speed M_S]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pymap3d
from rich.console import Console
from rich.table import Table

from gcs_planner.app import PlannerService, simulated_vehicle
from gcs_planner.fleet.timing import LocalFrame, flight_profile
from gcs_planner.geo import ceil_cm
from gcs_planner.mission.commands import NAV_LAND, NAV_TAKEOFF, NAV_WAYPOINT
from gcs_planner.mission.track import flight_track, track_array
from gcs_planner.planning.separation import Trajectory, trajectory_from_path
from gcs_planner.request import load_request
from gcs_planner.testing import default_sitl_dir

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "missions" / "demo.toml"
TAKEOFF_AGL_M = 1.0  # "takeoff start": first this high above home

PARAMS = ("WPNAV_SPEED", "WPNAV_SPEED_UP", "WPNAV_SPEED_DN", "WPNAV_ACCEL", "WPNAV_ACCEL_Z",
          "WPNAV_ACCEL_C", "WPNAV_JERK", "WPNAV_RADIUS", "WP_YAW_BEHAVIOR", "LAND_SPEED",
          "LAND_SPEED_HIGH", "LAND_ALT_LOW", "PSC_JERK_Z", "MOT_SPOOL_TIME", "ANGLE_MAX",
          "TKOFF_SLEW_TIME", "DISARM_DELAY", "TERRAIN_ENABLE", "SIM_SPEEDUP")
"""Read from the running SITL; units as ArduCopter's (cm, cm/s, cm/s/s, m/s/s/s, s)."""

console = Console(width=150)


# --- recording ---------------------------------------------------------------------------
@dataclass
class Flown:
    """One flight, times in the vehicle's seconds (SITL: since boot; sim: mission time)."""

    name: str
    t: list[float] = field(default_factory=list)
    lla: list[tuple[float, float, float]] = field(default_factory=list)
    vel: list[tuple[float, float, float]] = field(default_factory=list)  # vn, ve, vd m/s
    reached: list[tuple[int, float]] = field(default_factory=list)
    armed: list[tuple[float, bool]] = field(default_factory=list)
    texts: list[tuple[float, str]] = field(default_factory=list)
    params: dict[str, float] = field(default_factory=dict)
    wall_s: float = 0.0
    landed: bool = False


def _timed_recorder_class():
    from gcs_planner.link.mav import mavlink
    from gcs_planner.testing import ItemReached, TrackPoint, TrackRecorder

    class TimedRecorder(TrackRecorder):
        """``TrackRecorder`` that also keeps the vehicle's time_boot_ms, arming,
        STATUSTEXTs and the answers to PARAM_REQUEST_READ for ``PARAMS``."""

        def __init__(self, connection: str, rate_hz: int = 10) -> None:
            super().__init__(connection, rate_hz=rate_hz)
            self.flown = Flown("ArduCopter SITL")

        def run(self) -> None:
            f, conn = self.flown, self.conn
            asked_at, tries, now_s, armed = -1e9, 0, math.nan, None
            vehicle = None
            while not self.stop.is_set():
                if vehicle and tries < 15 and time.monotonic() - asked_at > 1.0 and \
                        any(p not in f.params for p in PARAMS[:-1]):
                    for name in PARAMS:
                        if name not in f.params:
                            conn.mav.param_request_read_send(*vehicle, name.encode(), -1)
                    asked_at, tries = time.monotonic(), tries + 1
                msg = conn.recv_match(blocking=True, timeout=0.2)
                if msg is None:
                    continue
                kind = msg.get_type()
                boot = getattr(msg, "time_boot_ms", None)
                if boot is not None and msg.get_srcSystem() == 1:
                    now_s = boot / 1000
                if kind == "HEARTBEAT" and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
                    if vehicle is None:
                        vehicle = (msg.get_srcSystem(), msg.get_srcComponent())
                        conn.mav.request_data_stream_send(*vehicle,
                                                          mavlink.MAV_DATA_STREAM_POSITION,
                                                          self.rate_hz, 1)
                    on = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                    if on != armed:
                        f.armed.append((now_s, on))
                        armed = on
                elif kind == "GLOBAL_POSITION_INT":
                    self.record(TrackPoint(msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000,
                                           time.monotonic()))
                    f.t.append(now_s)
                    f.lla.append((msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000))
                    f.vel.append((msg.vx / 100, msg.vy / 100, msg.vz / 100))
                elif kind == "MISSION_ITEM_REACHED":
                    self.record(ItemReached(msg.seq, time.monotonic()))
                    if not f.reached or f.reached[-1][0] != msg.seq:
                        f.reached.append((msg.seq, now_s))
                elif kind == "STATUSTEXT":
                    f.texts.append((now_s, msg.text))
                elif kind == "PARAM_VALUE":
                    f.params[msg.param_id] = float(msg.param_value)
            conn.close()

    return TimedRecorder


def fly_sitl(result, speedup: float) -> Flown:
    """The plan flown on ArduCopter SITL as ``tests/sitl/test_sitl_terrain.py`` flies it."""
    from gcs_planner.testing import arducopter, recording

    recorder_class = _timed_recorder_class()
    home = result.mission.home
    started = time.monotonic()
    with arducopter(home=(home.lat_deg, home.lon_deg, ceil_cm(home.alt_amsl_m), 0),
                    speedup=speedup) as s, recording(s.monitor, recorder_class) as recorder:
        flown = PlannerService().fly(result, s.connection, timeout_s=15.0)
        time.sleep(0.5)  # the last positions after the disarm
    out = recorder.flown
    out.wall_s = time.monotonic() - started
    out.landed = flown.flight.landed
    return out


def fly_sim(result, speedup: float) -> Flown:
    """The plan flown on our simulator; positions in its simulated mission time."""
    started = time.monotonic()
    with simulated_vehicle(result, speedup=speedup) as connection:
        flown = PlannerService().fly(result, connection, timeout_s=15.0)
    out = Flown("our simulator", wall_s=time.monotonic() - started, landed=flown.flight.landed)
    for p in flown.flight.positions:
        out.t.append(p.t_s)
        out.lla.append((p.lat_deg, p.lon_deg, p.alt_amsl_m))
    out.reached = [(seq, math.nan) for seq in flown.flight.reached]  # no times in the log
    return out


# --- geometry ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Path3:
    """The model path: ENU vertices, and which wire seq ends at which vertex."""

    enu: np.ndarray             # (n, 3) m
    kinds: tuple[str, ...]      # per leg: takeoff / climb / level / descent / land
    vertex_of: dict[int, int]   # wire seq -> vertex index
    origin: tuple[float, float, float]


def enu_of(lla: np.ndarray, origin: tuple[float, float, float]) -> np.ndarray:
    """East/north from pymap3d at h = 0 (as ``gcs_planner.geo``), up = AMSL - home AMSL."""
    lat0, lon0, alt0 = origin
    e, n, _ = pymap3d.geodetic2enu(lla[:, 0], lla[:, 1], 0.0, lat0, lon0, 0.0)
    return np.column_stack([e, n, lla[:, 2] - alt0])


def model_path(result) -> Path3:
    mission, terrain = result.mission, result.terrain
    home = mission.home
    track = flight_track(mission, terrain)
    arr = track_array(track)
    goal_ground = float(terrain.height_at(arr[-1, 0], arr[-1, 1]))
    rows = [(home.lat_deg, home.lon_deg, home.alt_amsl_m)]
    seqs: list[int | None] = [0]
    for p, row in zip(track, arr, strict=True):
        if p.command == NAV_LAND:
            row = (row[0], row[1], goal_ground)
        rows.append(tuple(row))
        seqs.append(p.wire_seq)
    origin = (home.lat_deg, home.lon_deg, home.alt_amsl_m)
    enu_all = enu_of(np.array(rows), origin)
    keep, vertex_of = [0], {0: 0}
    for i in range(1, len(rows)):
        if np.linalg.norm(enu_all[i] - enu_all[keep[-1]]) > 1e-3:
            keep.append(i)
        vertex_of[seqs[i]] = len(keep) - 1
    enu = enu_all[keep]
    kinds = []
    legs = np.diff(enu, axis=0)
    for k, leg in enumerate(legs):
        h = math.hypot(leg[0], leg[1])
        if k == 0:
            kinds.append("takeoff")
        elif k == len(legs) - 1 and h < 1e-3:
            kinds.append("land")
        elif abs(leg[2]) < 0.05 * max(h, 1e-9):
            kinds.append("level")
        else:
            kinds.append("climb" if leg[2] > 0 else "descent")
    return Path3(enu, tuple(kinds), vertex_of, origin)


def nearest_on_path(path: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """For each point: leg index, fraction along it, distance to the nearest path point."""
    a, b = path[:-1], path[1:]
    d = b - a
    dd = np.maximum(np.einsum("kj,kj->k", d, d), 1e-12)
    rel = points[:, None, :] - a[None, :, :]
    u = np.clip(np.einsum("mkj,kj->mk", rel, d) / dd, 0.0, 1.0)
    near = a[None] + u[..., None] * d[None]
    dist = np.linalg.norm(points[:, None, :] - near, axis=2)
    k = np.argmin(dist, axis=1)
    m = np.arange(len(points))
    return k, u[m, k], dist[m, k]


def crossing_time(t: np.ndarray, z: np.ndarray, level: float) -> float:
    """First time z reaches ``level``, linearly interpolated."""
    i = int(np.argmax(z >= level))
    if z[i] < level:
        return math.nan
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - z[i - 1]) / (z[i] - z[i - 1]) * (t[i] - t[i - 1]))


def pass_times(t: np.ndarray, p: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Time the recorded track passes closest to each target (in order, monotone)."""
    out, start = [], 0
    seg_a, seg_b = p[:-1], p[1:]
    for q in targets:
        d = seg_b[start:] - seg_a[start:]
        dd = np.maximum(np.einsum("kj,kj->k", d, d), 1e-12)
        u = np.clip(np.einsum("kj,kj->k", q - seg_a[start:], d) / dd, 0, 1)
        dist = np.linalg.norm(seg_a[start:] + u[:, None] * d - q, axis=1)
        k = int(np.argmin(dist))
        out.append(t[start + k] + u[k] * (t[start + k + 1] - t[start + k]))
        start += k
    return np.array(out)


# --- models ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Rates:
    cruise: float       # m/s, the mission's DO_CHANGE_SPEED
    up: float           # WPNAV_SPEED_UP m/s
    down: float         # WPNAV_SPEED_DN m/s
    accel: float        # WPNAV_ACCEL m/s/s
    accel_z: float      # WPNAV_ACCEL_Z m/s/s
    jerk: float         # WPNAV_JERK m/s/s/s
    jerk_z: float       # PSC_JERK_Z m/s/s/s
    land: float         # LAND_SPEED m/s
    land_high: float    # LAND_SPEED_HIGH m/s (0: WPNAV_SPEED_DN)
    land_low_m: float   # LAND_ALT_LOW m
    spool_s: float      # MOT_SPOOL_TIME s


def rates_from(params: dict[str, float], cruise: float) -> Rates:
    g = params.get
    land_high = g("LAND_SPEED_HIGH", 0.0) / 100
    return Rates(cruise, g("WPNAV_SPEED_UP", 250) / 100, g("WPNAV_SPEED_DN", 150) / 100,
                 g("WPNAV_ACCEL", 250) / 100, g("WPNAV_ACCEL_Z", 100) / 100,
                 g("WPNAV_JERK", 1.0), g("PSC_JERK_Z", 5.0), g("LAND_SPEED", 50) / 100,
                 land_high, g("LAND_ALT_LOW", 1000) / 100, g("MOT_SPOOL_TIME", 0.5))


def leg_speed(leg: np.ndarray, r: Rates, cruise: float) -> tuple[float, float, float]:
    """Along-track (3D) speed, accel and jerk limits of a leg, as ArduPilot's
    ``kinematic_limit``: the largest along the leg whose horizontal part keeps the xy limit
    and whose vertical part keeps the z limit (up or down)."""
    length = float(np.linalg.norm(leg))
    h, dz = math.hypot(leg[0], leg[1]) / length, leg[2] / length
    vz = r.up if dz > 0 else r.down

    def limit(xy: float, z: float) -> float:
        lim = math.inf
        if h > 1e-9:
            lim = xy / h
        if abs(dz) > 1e-9:
            lim = min(lim, z / abs(dz))
        return lim

    return limit(cruise, vz), limit(r.accel, r.accel_z), limit(r.jerk, r.jerk_z)


@dataclass(frozen=True)
class Variant:
    """A timing model: the separation model's per-leg max(h/v, climb/up, descent/down) with
    optional corrections, each explained by a parameter.

    ``cruise``: horizontal speed (the mission's, or the vehicle's top speed if lower).
    ``accel``: time lost at every change of the along-track speed limit, including a stop at
    the top of the takeoff and before the landing descent (ArduCopter completes TAKEOFF at
    rest and starts LAND's descent at rest): a jerk-limited ramp of dv takes
    T = dv/a + a/j (a, j: WPNAV_ACCEL/_Z, WPNAV_JERK/PSC_JERK_Z along the leg) and costs
    T * dv / (2 v_fast) over flying at the faster speed; charged to the faster leg.
    ``land``: the landing descends at WPNAV_SPEED_DN down to ``land_switch_up`` (LAND_ALT_LOW
    above the ground the vehicle believes in), then at LAND_SPEED, onto ``land_ground_up``.
    ``pause_s``: hover at the top of the takeoff before the first leg starts.
    """

    key: str
    label: str
    cruise: float
    accel: bool = False
    land: bool = False
    land_ground_up: float | None = None
    land_switch_up: float | None = None
    pause_s: float = 0.0


def timed(enu: np.ndarray, r: Rates, v: Variant) -> Trajectory:
    p = np.array(enu, dtype=float)
    n_land = 1  # legs from the landing descent's start to the end
    if v.land:
        if v.land_ground_up is not None:
            p[-1, 2] = v.land_ground_up
        switch = v.land_switch_up
        if switch is not None and p[-1, 2] < switch < p[-2, 2]:
            mid = p[-1].copy()
            mid[2] = switch
            p = np.vstack([p[:-1], mid, p[-1:]])
            n_land = 2
    legs = np.diff(p, axis=0)
    speeds, accels, jerks = [], [], []
    for k, leg in enumerate(legs):
        s, a, j = leg_speed(leg, r, v.cruise)
        if v.land and n_land == 2 and k == len(legs) - 1:
            s = r.land
        elif v.land and k >= len(legs) - n_land and r.land_high > 0:
            s = min(s, r.land_high)
        speeds.append(s)
        accels.append(a)
        jerks.append(j)
    dur = np.array([float(np.linalg.norm(leg)) / s for leg, s in zip(legs, speeds,
                                                                      strict=True)])
    if v.accel:
        first_land = len(legs) - n_land
        # (speed before, speed after, leg before, leg after) at every vertex, with stops
        changes = [(0.0, speeds[0], None, 0)]
        for k in range(1, len(legs)):
            if k in (1, first_land):  # TAKEOFF ends at rest; LAND's descent starts at rest
                changes += [(speeds[k - 1], 0.0, k - 1, None), (0.0, speeds[k], None, k)]
            else:
                changes.append((speeds[k - 1], speeds[k], k - 1, k))
        changes.append((speeds[-1], 0.0, len(legs) - 1, None))
        for v1, v2, before, after in changes:
            leg = after if v2 > v1 else before
            if leg is None or v1 == v2:
                continue
            dv, fast = abs(v2 - v1), max(v1, v2)
            a, j = accels[leg], jerks[leg]
            dur[leg] += (dv / a + a / j) * dv / (2 * fast)
    if v.pause_s > 0:  # hover at the top of the takeoff: a repeated vertex
        dur = np.insert(dur, 1, v.pause_s)
        p = np.insert(p, 1, p[1], axis=0)
    t = np.concatenate(([0.0], np.cumsum(dur)))
    return Trajectory(t, p)


# --- comparison ----------------------------------------------------------------------------
@dataclass
class Score:
    name: str
    t_obs: np.ndarray          # s since takeoff start
    lag: np.ndarray            # model time at nearest path point - observed time, s
    off_path: np.ndarray       # distance to the model path, m
    h_err: np.ndarray          # horizontal position error at equal times, m
    e3_err: np.ndarray         # 3D position error at equal times, m
    end_obs: float             # touchdown, s
    end_model: float

    @property
    def max_abs(self) -> tuple[float, float]:
        k = int(np.argmax(np.abs(self.lag)))
        return float(self.lag[k]), float(self.t_obs[k])

    def pct(self, after_s: float = 60.0) -> float:
        m = self.t_obs > after_s
        return float(np.max(np.abs(self.lag[m]) / self.t_obs[m]) * 100) if m.any() else math.nan


def model_t0(traj: Trajectory) -> float:
    return crossing_time(traj.t, traj.positions[:, 2], TAKEOFF_AGL_M)


def touchdown(t: np.ndarray, p: np.ndarray) -> float:
    """First time, after the highest point, within 0.3 m of the final resting height."""
    top = int(np.argmax(p[:, 2]))
    rest = float(p[-1, 2])
    i = top + int(np.argmax(p[top:, 2] <= rest + 0.3))
    return float(t[i])


def observed(flown: Flown, path: Path3) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.array(flown.t, dtype=float)
    p = enu_of(np.array(flown.lla, dtype=float), path.origin)
    order = np.argsort(t, kind="stable")
    t, p = t[order], p[order]
    keep = np.concatenate(([True], np.diff(t) > 0))
    t, p = t[keep], p[keep]
    t0 = crossing_time(t, p[:, 2], TAKEOFF_AGL_M)
    # from the takeoff start to the end; ignore samples before the climb starts
    first = max(int(np.argmax(t >= t0)) - 1, 0)
    return t[first:] - t0, p[first:], t0


def score(name: str, t: np.ndarray, p: np.ndarray, traj: Trajectory) -> Score:
    m0 = model_t0(traj)
    k, u, dist = nearest_on_path(traj.positions, p)
    t_model = traj.t[k] + u * (traj.t[k + 1] - traj.t[k]) - m0
    at = traj.at(np.clip(t + m0, traj.t[0], traj.t[-1]))
    h = np.hypot(*(at[:, :2] - p[:, :2]).T)
    e3 = np.linalg.norm(at - p, axis=1)
    mask = (t >= 0) & (t <= touchdown(t, p))
    return Score(name, t[mask], (t_model - t)[mask], dist[mask], h[mask], e3[mask],
                 touchdown(t, p), float(traj.t[-1] - m0))


def margin_fit(scores: list[Score], pcts=(0.0, 1.0, 2.0, 5.0)) -> list[tuple[float, float]]:
    """Smallest constant a (s) with |lag| <= a + pct% of elapsed, for each pct."""
    out = []
    for pct in pcts:
        a = max(float(np.max(np.abs(s.lag) - pct / 100 * s.t_obs)) for s in scores)
        out.append((pct, max(a, 0.0)))
    return out


# --- reports ------------------------------------------------------------------------------
def param_table(params: dict[str, float]) -> Table:
    table = Table(title="ArduCopter timing parameters (PARAM_REQUEST_READ from the running "
                        "SITL, --wipe with copter.parm)")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    table.add_column("in copter.parm")
    parm = default_sitl_dir() / "copter.parm"
    text = parm.read_text() if parm.is_file() else ""
    for name in PARAMS:
        value = params.get(name)
        listed = any(line.split()[:1] == [name] for line in text.splitlines())
        table.add_row(name, "-" if value is None else f"{value:g}", "yes" if listed else "no")
    return table


def items_table(path: Path3, traj: Trajectory, flights: dict[str, tuple[Flown, float]],
                rows_of) -> Table:
    table = Table(title="Model time vs observed time at each item (s since takeoff start; "
                        "SITL: MISSION_ITEM_REACHED and closest pass, sim: closest pass)")
    table.add_column("wire seq", justify="right")
    table.add_column("kind")
    table.add_column("model", justify="right")
    for name in flights:
        table.add_column(f"{name} reached", justify="right")
        table.add_column("model-reached", justify="right")
        table.add_column(f"{name} pass", justify="right")
        table.add_column("model-pass", justify="right")
    m0 = model_t0(traj)
    for seq, vertex, kind in rows_of:
        cells = [str(seq), kind, f"{traj.t[vertex] - m0:.1f}"]
        for _flown, _t0, reached_t, pass_t in flights.values():
            r = reached_t.get(seq, math.nan)
            ps = pass_t.get(seq, math.nan)
            cells += [f"{r:.1f}", f"{traj.t[vertex] - m0 - r:+.1f}", f"{ps:.1f}",
                      f"{traj.t[vertex] - m0 - ps:+.1f}"]
        table.add_row(*[c.replace("nan", "-") for c in cells])
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--save", type=Path, help="write the recorded flights to this JSON")
    ap.add_argument("--load", type=Path, help="replay flights recorded with --save")
    ap.add_argument("--no-sitl", action="store_true")
    ap.add_argument("--no-sim", action="store_true")
    ap.add_argument("--sitl-speedup", type=float, default=10.0)
    ap.add_argument("--sim-speedup", type=float, default=10.0)
    ap.add_argument("--speed", type=float, default=None,
                    help="override the mission's speed_m_s (DO_CHANGE_SPEED), m/s")
    ap.add_argument("--top-speed", type=float, default=None,
                    help="the vehicle's top horizontal speed, m/s (default: measured on SITL)")
    args = ap.parse_args()

    request = load_request(DEMO)
    if args.speed is not None:
        request = dataclasses.replace(request, mission=dataclasses.replace(
            request.mission, cruise_speed_m_s=args.speed))
    result = PlannerService().plan(request)
    if not result.feasible:
        raise SystemExit(f"demo plan infeasible: {result.reason}")
    path = model_path(result)
    cruise = result.request.mission.cruise_speed_m_s

    flights: list[Flown] = []
    if args.load:
        for d in json.loads(args.load.read_text()):
            flights.append(Flown(**{**d, "lla": [tuple(x) for x in d["lla"]]}))
    else:
        if not args.no_sitl:
            console.print(f"flying {DEMO.name} on ArduCopter SITL (speedup "
                          f"{args.sitl_speedup:g}) ...")
            flights.append(fly_sitl(result, args.sitl_speedup))
        if not args.no_sim:
            console.print(f"flying {DEMO.name} on our simulator (speedup "
                          f"{args.sim_speedup:g}) ...")
            flights.append(fly_sim(result, args.sim_speedup))
        if args.save:
            args.save.write_text(json.dumps([f.__dict__ for f in flights]))
    sitl = next((f for f in flights if f.params), None)
    params = sitl.params if sitl else {}
    if sitl:
        console.print(param_table(params))
    r = rates_from(params, cruise)
    console.print(f"model rates: mission speed {cruise:g} m/s (DO_CHANGE_SPEED), climb "
                  f"{r.up:g} m/s, descent {r.down:g} m/s, accel {r.accel:g}/{r.accel_z:g} m/s/s"
                  f" (xy/z), jerk {r.jerk:g}/{r.jerk_z:g} m/s/s/s, land {r.land:g} m/s below "
                  f"{r.land_low_m:g} m")

    # observed tracks
    obs: dict[str, tuple[Flown, np.ndarray, np.ndarray, float]] = {}
    for f in flights:
        t, p, t0 = observed(f, path)
        obs[f.name] = (f, t, p, t0)

    # the vehicle's top speed and ground, for the variants
    top = args.top_speed
    if top is None and sitl is not None:
        _, t, p, _ = obs[sitl.name]
        hs = np.hypot(*(np.diff(p[:, :2], axis=0) / np.diff(t)[:, None]).T)
        top = float(np.median(hs[hs > 0.95 * np.percentile(hs, 99.9)]))
    top = min(cruise, top) if top else cruise
    from gcs_planner.terrain.terrain_follow import served_terrain, vehicle_height

    served = served_terrain(result.terrain)
    home = result.mission.home
    goal = result.request.goal
    dem_ground_up = float(path.enu[-1, 2])
    vehicle_ground_up = float(vehicle_height(served, goal.lat, goal.lon)
                              - vehicle_height(served, home.lat_deg, home.lon_deg))
    how = "--top-speed" if args.top_speed else "median of the SITL plateau"
    console.print(f"vehicle top speed {top:.2f} m/s ({how});"
                  f" ground at the goal: DEM {home.alt_amsl_m + dem_ground_up:.1f} m AMSL, "
                  f"vehicle terrain (served at 100 m, relative to home as SITL's ground) "
                  f"{home.alt_amsl_m + vehicle_ground_up:.1f} m AMSL")
    land = dict(land=True, land_ground_up=vehicle_ground_up,
                land_switch_up=dem_ground_up + r.land_low_m)
    specs = [
        Variant("A", "separation.py as is: h/mission speed, climb/WPNAV_SPEED_UP, "
                     "descent/WPNAV_SPEED_DN, landing onto the DEM", cruise),
        Variant("B", "A, horizontal speed = the vehicle's top speed", top),
        Variant("C", "A + accel/jerk at every speed change, stops after takeoff and before "
                     "the landing", cruise, accel=True),
        Variant("D", "A + ArduCopter landing (LAND_SPEED below LAND_ALT_LOW over the DEM, "
                     "onto the vehicle's ground)", cruise, **land),
        Variant("E", "B + C + D", top, accel=True, **land),
        Variant("F", "E + 1 s hover at the takeoff top (TAKEOFF done -> next leg)", top,
                accel=True, pause_s=1.0, **land),
    ]
    variants = {v.key: timed(path.enu, r, v) for v in specs}
    # S: the model as shipped (gcs_planner.fleet.timing.flight_profile), in this frame
    frame = LocalFrame(*path.origin)
    shipped = flight_profile("demo", result.mission, result.terrain, frame).air
    lla = np.array([frame.to_geodetic(q) for q in shipped.positions])
    variants["S"] = Trajectory(shipped.t, enu_of(lla, path.origin))
    base = trajectory_from_path(path.enu, cruise, 0.0, r.up, r.down)
    assert np.allclose(variants["A"].t, base.t) and np.allclose(variants["A"].positions,
                                                                 base.positions)
    legend = Table(title="Model variants")
    for c in ("key", "model", "horiz speed m/s", "duration s (takeoff start to touchdown)"):
        legend.add_column(c)
    for v in specs:
        traj = variants[v.key]
        legend.add_row(v.key, v.label, f"{v.cruise:.2f}", f"{traj.t[-1] - model_t0(traj):.1f}")
    legend.add_row("S", "as shipped: gcs_planner.fleet.timing.flight_profile (A + ramps at "
                   "ArduCopter's accel/jerk + LAND_SPEED below LAND_ALT_LOW over the DEM)",
                   f"{cruise:.2f}", f"{shipped.t[-1] - model_t0(variants['S']):.1f}")
    console.print(legend)

    # items: seqs on the track, with the vertex each ends at
    rows_of = []
    seen = set()
    for item in result.mission.items:
        wire = item.seq + 1
        if wire in path.vertex_of and item.command in (NAV_TAKEOFF, NAV_WAYPOINT, NAV_LAND):
            v = path.vertex_of[wire]
            kind = {NAV_TAKEOFF: "takeoff", NAV_LAND: "land"}.get(item.command, "wp")
            rows_of.append((wire, v, kind + (" (dup)" if v in seen else "")))
            seen.add(v)
    item_flights = {}
    for name, (f, t, p, t0) in obs.items():
        reached = {seq: ts - t0 for seq, ts in f.reached if math.isfinite(ts)}
        vertices = np.array([path.enu[v] for _, v, _ in rows_of])
        vertices[-1, 2] = p[-1, 2]  # the land "item": where it came to rest
        passes = pass_times(t, p, vertices)
        pass_t = {seq: float(ps) for (seq, _, _), ps in zip(rows_of, passes, strict=True)}
        pass_t[rows_of[-1][0]] = touchdown(t, p)  # the land "item": touchdown
        item_flights[name] = (f, t0, reached, pass_t)
    console.print(items_table(path, base, item_flights, rows_of))

    # per-leg durations (observed between passes of its end vertices)
    best = variants["E"]
    legs = Table(title="Per-leg duration (s): models A and E vs observed (between closest "
                       "passes of its ends; takeoff from 1 m AGL, land to touchdown)")
    for c in ("leg", "kind", "horiz m", "dz m", "A", "E", *obs, *[f"{n} - A" for n in obs],
              *[f"{n} - E" for n in obs]):
        legs.add_column(c, justify="right")
    vt = base.t - model_t0(base)
    # E's vertex times at the path's vertices (it may have extra vertices: match by position)
    ve = best.t - model_t0(best)
    e_at = []
    for k, q in enumerate(path.enu):
        if k == len(path.enu) - 1:
            e_at.append(ve[-1])
            continue
        j = int(np.argmin(np.linalg.norm(best.positions - q, axis=1)))
        e_at.append(ve[j])
    vertex_rows: dict[int, int] = {}
    for seq, v, _kind in rows_of:
        vertex_rows.setdefault(v, seq)
    for k in range(len(path.enu) - 1):
        d = path.enu[k + 1] - path.enu[k]
        da = vt[k + 1] - max(vt[k], 0)
        de = e_at[k + 1] - max(e_at[k], 0)
        cells = [f"{k}->{k + 1}", path.kinds[k], f"{math.hypot(d[0], d[1]):.0f}",
                 f"{d[2]:+.0f}", f"{da:.1f}", f"{de:.1f}"]
        obs_d = []
        for name in obs:
            _, _, _, pass_t = item_flights[name]
            end = pass_t.get(vertex_rows.get(k + 1, -1), math.nan)
            start = 0.0 if k == 0 else pass_t.get(vertex_rows.get(k, -1), math.nan)
            obs_d.append(end - start)
        cells += [f"{x:.1f}" for x in obs_d]
        cells += [f"{x - da:+.1f}" for x in obs_d]
        cells += [f"{x - de:+.1f}" for x in obs_d]
        legs.add_row(*cells)
    console.print(legs)

    # scores per model variant and flight
    summary = Table(title="Timing error per model (lag = model time at the nearest path point "
                          "- observed time, takeoff start to touchdown; > 0: vehicle ahead)")
    for c in ("model", "flight", "model end s", "touchdown s", "end diff s", "max |lag| s",
              "at s", "mean lag s", "max |lag|/elapsed % (t>60 s)", "max horiz err m",
              "max 3D err m", "max off-path m"):
        summary.add_column(c, justify="right")
    all_scores: dict[str, list[Score]] = {}
    for key, traj in variants.items():
        for name, (_f, t, p, _t0) in obs.items():
            s = score(name, t, p, traj)
            all_scores.setdefault(key, []).append(s)
            lag, at = s.max_abs
            summary.add_row(key, name, f"{s.end_model:.1f}", f"{s.end_obs:.1f}",
                            f"{s.end_model - s.end_obs:+.1f}", f"{lag:+.1f}", f"{at:.0f}",
                            f"{s.lag.mean():+.1f}", f"{s.pct():.1f}",
                            f"{s.h_err.max():.0f}", f"{s.e3_err.max():.0f}",
                            f"{s.off_path.max():.1f}")
    console.print(summary)

    # lag over time
    for name, (_f, t, p, _t0) in obs.items():
        lag_table = Table(title=f"{name}: lag (s) over time per model, and the horizontal "
                                "position error at equal times (m)")
        for c in ("t s", "height over home m", *variants, "A horiz err m", "E horiz err m"):
            lag_table.add_column(c, justify="right")
        scores = {v: next(s for s in all_scores[v] if s.name == name) for v in variants}
        sa = scores["A"]
        idx = np.unique(np.linspace(0, len(sa.t_obs) - 1, 13).astype(int))
        i0 = int(np.argmax(t >= 0))
        for i in idx:
            lag_table.add_row(f"{sa.t_obs[i]:.0f}", f"{p[i0 + i, 2]:.0f}",
                              *[f"{scores[v].lag[i]:+.1f}" for v in variants],
                              f"{sa.h_err[i]:.0f}", f"{scores['E'].h_err[i]:.0f}")
        console.print(lag_table)

    # observed speeds
    for name, (f, t, p, t0) in obs.items():
        v = np.diff(p, axis=0) / np.maximum(np.diff(t), 1e-6)[:, None]
        hs, vz = np.hypot(v[:, 0], v[:, 1]), v[:, 2]
        console.print(f"{name}: wall {f.wall_s:.0f} s, landed {f.landed}, {len(t)} positions;"
                      f" horizontal speed max {np.percentile(hs, 99.5):.2f} m/s, climb max "
                      f"{np.percentile(vz, 99.5):.2f} m/s, descent max "
                      f"{-np.percentile(vz, 0.5):.2f} m/s (99.5th percentiles)")
        if f.armed:
            console.print(f"  armed/disarmed at boot s {[(round(a, 1), b) for a, b in f.armed]};"
                          f" takeoff start (1 m) at boot {t0:.1f} s")

    # our simulator against SITL directly (closest passes of the same items)
    if len(item_flights) == 2:
        (na, (_, _, _, pa)), (nb, (_, _, _, pb)) = item_flights.items()
        diffs = [(seq, pb[seq] - pa[seq]) for seq in pa if seq in pb]
        worst = max(diffs, key=lambda d: abs(d[1]))
        console.print(f"{nb} - {na} at the same items: touchdown {pb[rows_of[-1][0]]:.1f} vs "
                      f"{pa[rows_of[-1][0]]:.1f} s ({diffs[-1][1]:+.1f} s, "
                      f"{100 * diffs[-1][1] / pa[rows_of[-1][0]]:+.0f}%); largest gap "
                      f"{worst[1]:+.1f} s at wire seq {worst[0]}")

    # margins
    margins = Table(title="Timing margin a + b% * elapsed bounding |lag| vs SITL (smallest a "
                          "per b), takeoff start to touchdown")
    margins.add_column("model")
    for pct in (0, 1, 2, 5):
        margins.add_column(f"a (s) at b={pct}%", justify="right")
    for key in variants:
        sitl_scores = [s for s in all_scores[key] if s.name == "ArduCopter SITL"]
        if sitl_scores:
            margins.add_row(key, *[f"{a:.1f}" for _, a in margin_fit(sitl_scores)])
    console.print(margins)


if __name__ == "__main__":
    main()
