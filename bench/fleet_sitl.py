"""The shipped fleet (``missions/fleet.toml``) flown on three real ArduCopter SITLs at once.

Does the separation the fleet schedule promises hold on the real autopilot, and how far does
each vehicle's real timing depart from the model (``gcs_planner.fleet.timing``)?

The request is copied to a temporary folder (every output goes there: mission files, the
separation report, the upload backups, ``fleet_sitl.json``), planned with
``FleetService().plan`` and exported. Then three ArduCopter SITL instances boot at once
(``gcs_planner.testing.arducopter()``), each homed at its vehicle's start as
``tests/sitl/test_sitl_terrain.py`` homes one (the mission's home, altitude ``ceil_cm``), all at
the same ``--speedup``, and ``FleetService().fly(plan, connections, time_scale=speedup)``
uploads, verifies, waits at the gate, holds and flies them (the DEM is served to each SITL's
terrain requests). A second connection per vehicle (its SERIAL1) records every
GLOBAL_POSITION_INT with the vehicle's boot time and our receive time (one monotonic clock,
the gate's), MISSION_ITEM_REACHED, arming and STATUSTEXT; the gate is wrapped to record when
it opened and when each vehicle left it.

Reported per vehicle: verified, items reached, landed, lowest AGL (the link's FlightLog, and
the recorded track over our DEM), real flight time (takeoff start, 1 m above home, to
touchdown; vehicle seconds) against the model's ``schedule.durations_s``, the real departure
against its hold (vehicle seconds after the gate opened, and our clock x speedup), the SITL's
achieved speedup and CPU; the timing lag (model time at the nearest point of the model path
minus the observed time, as ``bench/trajectory_timing.py``), from the vehicle's own takeoff
("flight lag") and against the schedule from the gate ("schedule lag"), each against the
fleet's margin ``separation.margin_s(duration)``. Per pair: the planned exact minima
(``schedule.pairs``) against the observed (``flown.observed``, and the same from the recorded
tracks), whether any instant broke both minima, and the largest relative schedule lag against
the sum of both margins.

    python bench/fleet_sitl.py [--speedup 10] [--wait-ready] [--request missions/fleet.toml]
        [--clean]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
FLEET = ROOT / "missions" / "fleet.toml"
TAKEOFF_AGL_M = 1.0  # "takeoff start": first this high above home (as trajectory_timing.py)

console = Console(width=160)


def _fmt(x: float | None, spec: str = ".1f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


# --- recording ---------------------------------------------------------------------------
@dataclass
class Track:
    """One vehicle's recorded flight: our receive time (monotonic), vehicle boot time."""

    wall: list[float] = field(default_factory=list)
    boot: list[float] = field(default_factory=list)
    lla: list[tuple[float, float, float]] = field(default_factory=list)
    reached: list[tuple[int, float, float]] = field(default_factory=list)  # seq, wall, boot
    armed: list[tuple[float, float, bool]] = field(default_factory=list)
    texts: list[tuple[float, str]] = field(default_factory=list)
    ready: tuple[float, float] | None = None  # wall, boot: SYS_STATUS first said pre-arm OK
    gps: tuple[float, float] | None = None  # wall, boot: STATUSTEXT "EKF3 IMU0 is using GPS"
    ekf: list[tuple[float, float, int]] = field(default_factory=list)  # wall, boot, flags
    ekf_abs: tuple[float, float] | None = None  # wall, boot: first flags wait_ready accepts
    clock: list[tuple[float, float]] = field(default_factory=list)  # wall, boot (all msgs)


def _recorder_class():
    from gcs_planner.link.mav import mavlink
    from gcs_planner.testing import ItemReached, TrackPoint, TrackRecorder

    class TimedRecorder(TrackRecorder):
        """``TrackRecorder`` keeping our receive time and the vehicle's boot time."""

        def __init__(self, connection: str, rate_hz: int = 10) -> None:
            super().__init__(connection, rate_hz=rate_hz)
            self.timed = Track()

        def run(self) -> None:
            tr, conn = self.timed, self.conn
            vehicle, armed, boot_s = None, None, math.nan
            while not self.stop.is_set():
                msg = conn.recv_match(blocking=True, timeout=0.2)
                if msg is None:
                    continue
                now = time.monotonic()
                kind = msg.get_type()
                boot = getattr(msg, "time_boot_ms", None)
                if boot is not None and msg.get_srcSystem() == 1:
                    boot_s = boot / 1000
                    if not tr.clock or tr.clock[-1][1] != boot_s:
                        tr.clock.append((now, boot_s))
                if kind == "HEARTBEAT" and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
                    if vehicle is None:
                        vehicle = (msg.get_srcSystem(), msg.get_srcComponent())
                        conn.mav.request_data_stream_send(*vehicle,
                                                          mavlink.MAV_DATA_STREAM_POSITION,
                                                          self.rate_hz, 1)
                        conn.mav.request_data_stream_send(
                            *vehicle, mavlink.MAV_DATA_STREAM_EXTENDED_STATUS, 2, 1)
                        conn.mav.command_long_send(  # this channel's own EKF_STATUS_REPORT
                            *vehicle, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                            mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT, 500000, 0, 0, 0, 0, 0)
                    on = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                    if on != armed:
                        tr.armed.append((now, boot_s, on))
                        armed = on
                elif kind == "SYS_STATUS" and tr.ready is None:
                    bit = mavlink.MAV_SYS_STATUS_PREARM_CHECK
                    if msg.onboard_control_sensors_present & bit and \
                            msg.onboard_control_sensors_health & bit:
                        tr.ready = (now, boot_s)
                elif kind == "GLOBAL_POSITION_INT":
                    if msg.lat == 0 and msg.lon == 0:
                        continue  # no position yet
                    lla = (msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000)
                    self.record(TrackPoint(*lla, now))
                    tr.wall.append(now)
                    tr.boot.append(msg.time_boot_ms / 1000)
                    tr.lla.append(lla)
                elif kind == "EKF_STATUS_REPORT" and msg.get_srcSystem() == 1:
                    if not tr.ekf or tr.ekf[-1][2] != msg.flags:
                        tr.ekf.append((now, boot_s, msg.flags))
                    if tr.ekf_abs is None and _ekf_ready(msg.flags):
                        tr.ekf_abs = (now, boot_s)
                elif kind == "MISSION_ITEM_REACHED":
                    self.record(ItemReached(msg.seq, now))
                    if not tr.reached or tr.reached[-1][0] != msg.seq:
                        tr.reached.append((msg.seq, now, boot_s))
                elif kind == "STATUSTEXT":
                    tr.texts.append((boot_s, msg.text))
                    if tr.gps is None and "is using GPS" in msg.text:
                        tr.gps = (now, boot_s)
            conn.close()

    return TimedRecorder


def _ekf_ready(flags: int) -> bool:
    """The test ``gcs_planner.link.flight.wait_ready_to_fly`` applies to EKF_STATUS_REPORT."""
    from gcs_planner.link.mav import mavlink

    return bool(flags & (mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_ABS)
                and not flags & mavlink.EKF_CONST_POS_MODE)


@dataclass
class ReadyCall:
    """One ``wait_ready_to_fly`` call on the link under test, seen from a second subscription
    to that link: what came (our clock) while it waited, and when it returned."""

    called: float = math.nan
    returned: float = math.nan
    raised: str | None = None
    seen: list[tuple[float, str, Any]] = field(default_factory=list)  # wall, type, detail


def _instrument_ready() -> dict[str, ReadyCall]:
    """Wrap ``fly.wait_ready_to_fly`` (the fleet service imports it at each ``fly``) to
    record, per vehicle (its ``fleet-NAME`` thread), the COMMAND_ACKs, EKF_STATUS_REPORTs
    and GLOBAL_POSITION_INTs the link received during the call."""
    from gcs_planner.link import flight as fly

    calls: dict[str, ReadyCall] = {}
    original = fly.wait_ready_to_fly

    def wrapped(link: Any, **kwargs: Any) -> None:
        name = threading.current_thread().name.removeprefix("fleet-")
        call = calls[name] = ReadyCall(called=time.monotonic())
        done = threading.Event()
        with link.subscribe("EKF_STATUS_REPORT", "COMMAND_ACK", "GLOBAL_POSITION_INT") as q:
            def drain() -> None:
                while not done.is_set() or not q.empty():
                    try:
                        msg = q.get(timeout=0.05)
                    except Exception:  # noqa: BLE001 - queue.Empty
                        continue
                    kind = msg.get_type()
                    detail: Any = (msg.flags if kind == "EKF_STATUS_REPORT" else
                                   (msg.command, msg.result) if kind == "COMMAND_ACK" else
                                   (msg.time_boot_ms / 1000, msg.lat, msg.lon))
                    call.seen.append((time.monotonic(), kind, detail))
            drainer = threading.Thread(target=drain, daemon=True)
            drainer.start()
            try:
                original(link, **kwargs)
                call.returned = time.monotonic()
            except BaseException as err:
                call.raised = f"{type(err).__name__}: {err}"
                raise
            finally:
                done.set()
                drainer.join(2.0)

    fly.wait_ready_to_fly = wrapped
    return calls


def _recording_gate():
    """``app.fleet_gate.Gate`` that remembers when it opened and when each vehicle left."""
    from gcs_planner.app import fleet_gate

    class RecordingGate(fleet_gate.Gate):
        instances: list[RecordingGate] = []

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.left_at: dict[str, float] = {}
            self.hold_s: dict[str, float] = {}
            RecordingGate.instances.append(self)

        def depart(self, name: str, hold_s: float) -> None:
            self.hold_s[name] = hold_s
            super().depart(name, hold_s)
            self.left_at[name] = time.monotonic()

    return RecordingGate


def _cpu_s(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return math.nan


class Status(threading.Thread):
    """Every ``every_s``: each vehicle's last progress event, and the machine's load."""

    def __init__(self, names: tuple[str, ...], every_s: float = 15.0) -> None:
        super().__init__(daemon=True)
        self.names, self.every_s = names, every_s
        self.last: dict[str, str] = {n: "-" for n in names}
        self.stop = threading.Event()
        self.started_at = time.monotonic()
        self.loads: list[float] = []

    def progress(self, name: str):
        def note(event: Any) -> None:
            info = f" {event.info}" if event.info else ""
            self.last[name] = f"{event.stage} {event.done}/{event.total}{info}"
        return note

    def run(self) -> None:
        while not self.stop.wait(self.every_s):
            load = os.getloadavg()[0]
            self.loads.append(load)
            states = "; ".join(f"{n}: {self.last[n]}" for n in self.names)
            console.print(f"[dim]{time.monotonic() - self.started_at:6.0f} s  load "
                          f"{load:.2f}  {states}[/dim]")


# --- analysis ----------------------------------------------------------------------------
@dataclass
class Vehicle:
    name: str
    hold_s: float            # planned, vehicle seconds
    duration_s: float        # model, ground to touchdown
    margin_s: float
    model_t1_s: float        # model time at 1 m above home
    speedup: float = math.nan
    cpu_pct: float = math.nan
    t0_boot: float = math.nan            # observed takeoff start (boot s)
    touchdown_boot: float = math.nan
    gate_boot: float = math.nan          # the gate's opening on this vehicle's clock
    left_boot: float = math.nan          # when it left the gate (hold over) on its clock
    left_wall_s: float = math.nan        # our clock: left - opened
    flight_s: float = math.nan           # takeoff start to touchdown
    departure_s: float = math.nan        # takeoff start after the gate opened (vehicle s)
    lag_t: np.ndarray = field(default_factory=lambda: np.zeros(0))      # flight time
    flight_lag: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sched_lag: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lag_wall: np.ndarray = field(default_factory=lambda: np.zeros(0))
    off_path: np.ndarray = field(default_factory=lambda: np.zeros(0))
    track_agl_min: float = math.nan
    n_pos: int = 0
    ready_boot: float = math.nan         # pre-arm checks first passed (SYS_STATUS)
    gps_boot: float = math.nan           # the EKF first used GPS (STATUSTEXT)
    armed_boot: float = math.nan
    air_wall: np.ndarray = field(default_factory=lambda: np.zeros(0))
    air_enu: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def analyse(name: str, result: Any, profile: Any, frame: Any, track: Track, hold_s: float,
            margin_s: float, gate: Any, speedup: float) -> Vehicle:
    from trajectory_timing import crossing_time, nearest_on_path, touchdown

    from gcs_planner.mission.commands import NAV_WAYPOINT

    air = profile.air
    home_up = float(air.positions[0, 2])
    m1 = crossing_time(air.t, air.positions[:, 2] - home_up, TAKEOFF_AGL_M)
    v = Vehicle(name, hold_s, profile.duration_s, margin_s, m1)
    if len(track.boot) < 10:
        return v
    wall, boot = np.array(track.wall), np.array(track.boot)
    lla = np.array(track.lla)
    order = np.argsort(boot, kind="stable")
    wall, boot, lla = wall[order], boot[order], lla[order]
    keep = np.concatenate(([True], np.diff(boot) > 0))
    wall, boot, lla = wall[keep], boot[keep], lla[keep]
    v.n_pos = len(boot)
    if track.ready is not None:
        v.ready_boot = track.ready[1]
    if track.gps is not None:
        v.gps_boot = track.gps[1]
    v.armed_boot = next((b for _, b, on in track.armed if on), math.nan)
    enu = frame.to_enu(lla)
    z = lla[:, 2] - result.mission.home.alt_amsl_m
    # achieved speedup: vehicle seconds per our second, over the whole recording
    if wall[-1] - wall[0] > 5:
        v.speedup = float(np.polyfit(wall - wall[0], boot - boot[0], 1)[0])
    v.t0_boot = crossing_time(boot, z, TAKEOFF_AGL_M)
    if not math.isfinite(v.t0_boot):
        return v
    after = boot >= v.t0_boot - 1.0
    v.touchdown_boot = touchdown(boot[after], np.column_stack([enu[after, :2], z[after]]))
    v.flight_s = v.touchdown_boot - v.t0_boot
    if gate is not None and gate.opened_at is not None:
        v.gate_boot = float(np.interp(gate.opened_at, wall, boot))
        v.departure_s = v.t0_boot - v.gate_boot
        if name in gate.left_at:
            v.left_boot = float(np.interp(gate.left_at[name], wall, boot))
            v.left_wall_s = gate.left_at[name] - gate.opened_at
    m = (boot >= v.t0_boot) & (boot <= v.touchdown_boot)
    k, u, dist = nearest_on_path(air.positions, enu[m])
    t_model = air.t[k] + u * (air.t[k + 1] - air.t[k])
    v.lag_t = boot[m] - v.t0_boot
    v.flight_lag = (t_model - m1) - v.lag_t
    v.lag_wall = wall[m]
    v.air_wall, v.air_enu = wall[m], enu[m]
    v.off_path = dist
    if math.isfinite(v.gate_boot):
        v.sched_lag = (hold_s + t_model) - (boot[m] - v.gate_boot)
    # lowest AGL over our DEM, between the first and the last waypoint (as FlightLog)
    waypoints = [i.seq + 1 for i in result.mission.items if i.command == NAV_WAYPOINT]
    seqs = [(s, b) for s, _, b in track.reached]
    first = next((b for s, b in seqs if s == waypoints[0]), math.nan)
    last = next((b for s, b in seqs if s == waypoints[-1]), math.nan)
    if math.isfinite(first) and math.isfinite(last):
        w = (boot > first) & (boot < last)
        if w.any():
            agl = lla[w, 2] - result.terrain.height(lla[w, 0], lla[w, 1])
            v.track_agl_min = float(np.nanmin(agl))
    return v


def pair_from_tracks(a: Vehicle, b: Vehicle, horizontal_m: float, vertical_m: float
                     ) -> dict[str, float] | None:
    """From the recordings, while both were airborne (takeoff start to touchdown, as the
    schedule counts traffic): the least horizontal distance (and the height difference then),
    the least height difference while horizontally within the minimum, and whether both
    minima broke at once; b's positions interpolated at a's receive times (our clock)."""
    wa, pa, wb, pb = a.air_wall, a.air_enu, b.air_wall, b.air_enu
    if wa.size < 2 or wb.size < 2:
        return None
    inside = (wa >= wb[0]) & (wa <= wb[-1])
    if not inside.any():
        return {"horizontal_m": math.inf, "vertical_m": math.nan,
                "vertical_within_m": math.nan, "conflict": False, "n": 0}
    other = np.column_stack([np.interp(wa[inside], wb, pb[:, k]) for k in range(3)])
    rel = other - pa[inside]
    h, dz = np.hypot(rel[:, 0], rel[:, 1]), np.abs(rel[:, 2])
    k = int(np.argmin(h))
    close = h < horizontal_m
    return {"horizontal_m": float(h[k]), "vertical_m": float(dz[k]),
            "vertical_within_m": float(dz[close].min()) if close.any() else math.nan,
            "conflict": bool(np.any(close & (dz < vertical_m))), "n": int(inside.sum())}


def relative_lag(a: Vehicle, b: Vehicle) -> tuple[float, float]:
    """Largest |schedule lag a - schedule lag b| while both fly (our clock), and its time
    after a's takeoff start (vehicle s)."""
    if a.sched_lag.size < 2 or b.sched_lag.size < 2:
        return math.nan, math.nan
    lo, hi = max(a.lag_wall[0], b.lag_wall[0]), min(a.lag_wall[-1], b.lag_wall[-1])
    w = (a.lag_wall >= lo) & (a.lag_wall <= hi)
    if not w.any():
        return math.nan, math.nan
    diff = a.sched_lag[w] - np.interp(a.lag_wall[w], b.lag_wall, b.sched_lag)
    k = int(np.argmax(np.abs(diff)))
    return float(diff[k]), float(a.lag_t[w][k])


# --- main --------------------------------------------------------------------------------
def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speedup", type=float, default=10.0,
                    help="SITL --speedup for all three, and the fleet's time_scale")
    ap.add_argument("--request", type=Path, default=FLEET)
    ap.add_argument("--wait-ready", action="store_true",
                    help="fly only once every SITL reports its pre-arm checks passed "
                         "(SYS_STATUS) and its EKF using GPS (STATUSTEXT), so that the wait "
                         "for arming does not eat the holds")
    ap.add_argument("--clean", action="store_true",
                    help="remove the temporary folder at the end (kept by default)")
    args = ap.parse_args()

    from gcs_planner.testing import SitlUnavailable, find_sitl

    try:
        find_sitl()
    except SitlUnavailable as err:
        console.print(f"[yellow]SKIPPED: {err}[/yellow]")
        return 0

    from gcs_planner.app import Connection, FleetService, fleet_gate
    from gcs_planner.fleet.request import load_fleet
    from gcs_planner.fleet.timing import fleet_frame, flight_profile
    from gcs_planner.geo import ceil_cm
    from gcs_planner.testing import arducopter, recording

    folder = Path(tempfile.mkdtemp(prefix="fleet-sitl-"))
    source = folder / args.request.name
    shutil.copyfile(args.request, source)
    os.chdir(folder)  # the upload backups go to ./out
    console.print(f"working folder: {folder}")

    # 1. plan
    fleet = load_fleet(source)
    planned = FleetService().plan(fleet)
    if not planned.feasible:
        console.print(f"[red]the fleet is not separated: {planned.reason}[/red]")
        return 1
    planned = FleetService().export(planned)
    sched = planned.schedule
    sep = planned.request.separation
    names = planned.names
    frame = fleet_frame([r.mission for r in planned.results])
    profiles = [flight_profile(n, r.mission, r.terrain, frame)
                for n, r in zip(names, planned.results, strict=True)]
    holds = Table(title=f"{fleet.name}: planned in {planned.timing_s['plan']:.1f} s, "
                        f"deconflicted in {planned.timing_s['deconflict']:.2f} s (feasible: "
                        f"{planned.reason})")
    for c in ("vehicle", "speed m/s", "items", "home lat, lon, alt AMSL", "hold s",
              "model flight s", "margin s", "hold on our clock s"):
        holds.add_column(c, justify="right")
    for i, (n, r) in enumerate(zip(names, planned.results, strict=True)):
        h = r.mission.home
        holds.add_row(n, f"{r.mission.cruise_speed_m_s:g}", str(len(r.mission.items)),
                      f"{h.lat_deg:.4f}, {h.lon_deg:.4f}, {h.alt_amsl_m:.1f}",
                      f"{sched.delays_s[i]:g}", f"{sched.durations_s[i]:.1f}",
                      f"{sep.margin_s(sched.durations_s[i]):.1f}",
                      f"{sched.delays_s[i] / args.speedup:.1f}")
    console.print(holds)
    console.print(f"minima: {sep.horizontal_m:g} m horizontally or {sep.vertical_m:g} m "
                  f"vertically; margin {sep.time_margin_s:g} s + {sep.time_margin_pct:g} %")

    # 2.-3. boot three SITLs, fly
    gate_class = _recording_gate()
    fleet_gate.Gate = gate_class  # this process only: records the gate's times
    ready_calls = _instrument_ready()
    recorder_class = _recorder_class()
    status = Status(names)
    tracks: dict[str, Track] = {}
    pids: dict[str, int] = {}
    cpu: dict[str, float] = {}
    boot_info: dict[str, str] = {}
    flown = None
    error: str | None = None
    wall = 0.0
    with contextlib.ExitStack() as stack:
        try:
            sitls = {}
            for n, r in zip(names, planned.results, strict=True):
                h = r.mission.home
                s = stack.enter_context(arducopter(
                    home=(h.lat_deg, h.lon_deg, ceil_cm(h.alt_amsl_m), 0),
                    speedup=args.speedup))
                sitls[n] = s
                pids[n] = s.pid
                boot_info[n] = (f"instance {s.instance} (tcp {s.port}), pid {s.pid}, ready "
                                f"in {s.boot_s:.1f} s")
                console.print(f"{n}: SITL {boot_info[n]}")
            recorders = {n: stack.enter_context(recording(s.monitor, recorder_class))
                         for n, s in sitls.items()}
            connections = {n: Connection(s.connection, heartbeat_s=30, transfer_s=30)
                           for n, s in sitls.items()}
            if args.wait_ready:
                _wait_ready(recorders, 120.0 / args.speedup + 30.0)
            cpu0 = {n: _cpu_s(p) for n, p in pids.items()}
            status.start()
            started = time.monotonic()
            console.print(f"flying {len(names)} vehicles at speedup {args.speedup:g} ...")
            try:
                flown = FleetService(vehicle_progress=status.progress).fly(
                    planned, connections, time_scale=args.speedup)
            except BaseException as err:  # noqa: BLE001 - reported, the SITLs still stopped
                error = f"{type(err).__name__}: {err}"
            wall = time.monotonic() - started
            cpu = {n: 100 * (_cpu_s(p) - cpu0[n]) / max(wall, 1e-9) for n, p in pids.items()}
            time.sleep(1.0)  # the last positions after the disarms
            for n, rec in recorders.items():
                tracks[n] = rec.timed
        except BaseException as err:  # noqa: BLE001 - pytest.fail/skip from the harness
            error = error or f"{type(err).__name__}: {err}"
        finally:
            status.stop.set()
    stopped = {n: not Path(f"/proc/{p}").exists() for n, p in pids.items()}
    console.print(f"SITL processes stopped: {stopped}; flight wall time {wall:.0f} s; "
                  f"load average samples {[round(x, 2) for x in status.loads]}")
    if error:
        console.print(f"[red]ERROR: {error}[/red]")
    if flown is None:
        return 1
    if flown.errors:
        for n, e in flown.errors.items():
            console.print(f"[red]{n}: {e}[/red]")

    # 4. report
    gate = gate_class.instances[-1] if gate_class.instances else None
    vehicles = {}
    for i, n in enumerate(names):
        vehicles[n] = analyse(n, flown.results[i], profiles[i], frame,
                              tracks.get(n, Track()), sched.delays_s[i],
                              sep.margin_s(sched.durations_s[i]), gate, args.speedup)
        vehicles[n].cpu_pct = cpu.get(n, math.nan)

    per = Table(title=f"Per vehicle: the flight (vehicle seconds; speedup {args.speedup:g})")
    for c in ("vehicle", "verified", "reached (last/items)", "landed", "min AGL m (link)",
              "min AGL m (rec.)", "model flight s", "real flight s", "real - model s",
              "%", "speedup achieved", "SITL CPU %"):
        per.add_column(c, justify="right")
    for i, n in enumerate(names):
        r, v = flown.results[i], vehicles[n]
        f = r.flight
        last_item = r.mission.items[-1].seq + 1
        reached = (f"{len(f.reached)} ({f.reached[-1] if f.reached else '-'}/{last_item})"
                   if f else "-")
        diff = v.flight_s - v.duration_s
        per.add_row(n, str(r.upload.verified if r.upload else "-"), reached,
                    str(f.landed) if f else "-", _fmt(f.min_agl_m if f else None),
                    _fmt(v.track_agl_min), f"{v.duration_s:.1f}", _fmt(v.flight_s),
                    _fmt(diff, "+.1f"), _fmt(100 * diff / v.duration_s, "+.1f"),
                    _fmt(v.speedup, ".2f"), _fmt(v.cpu_pct, ".0f"))
    console.print(per)
    console.print("real flight: takeoff start (1 m above home) to touchdown; model: "
                  "schedule.durations_s (ground to touchdown). min AGL over our DEM between the "
                  "first and last waypoint. reached: items reported reached (ArduPilot "
                  "reports none for the final LAND).")

    dep = Table(title="Per vehicle: the departure (vehicle seconds after the gate opened)")
    for c in ("vehicle", "hold s", "released s (our clock x K)", "pre-arm OK s",
              "EKF uses GPS s", "armed s",
              "takeoff start s", "planned s", "error s", "error vs first s"):
        dep.add_column(c, justify="right")
    first = vehicles[names[0]]
    first_err = first.departure_s - (first.hold_s + first.model_t1_s)
    for n in names:
        v = vehicles[n]
        planned_dep = v.hold_s + v.model_t1_s
        err = v.departure_s - planned_dep
        dep.add_row(n, f"{v.hold_s:g}", _fmt(v.left_wall_s * args.speedup),
                    _fmt(v.ready_boot - v.gate_boot), _fmt(v.gps_boot - v.gate_boot),
                    _fmt(v.armed_boot - v.gate_boot),
                    _fmt(v.departure_s), f"{planned_dep:.1f}", _fmt(err, "+.1f"),
                    _fmt(err - first_err, "+.1f"))
    console.print(dep)
    console.print("released: when FleetService let it go (hold over); pre-arm OK: SYS_STATUS "
                  "first said the pre-arm checks pass, EKF uses GPS: its STATUSTEXT (< 0: "
                  "before the gate opened; it cannot arm before); planned "
                  "= hold + the model's time to 1 m; error vs first: the departure error "
                  f"relative to {names[0]}'s (what the pair separation feels).")
    _report_ready(names, vehicles, tracks, ready_calls, gate)

    lag = Table(title="Timing lag (model time at the nearest point of the model path - "
                      "observed time; > 0: ahead of the model)")
    for c in ("vehicle", "margin s", "flight lag max|.| s", "at s", "end s",
              "within margin", "schedule lag max|.| s", "at s", "start/end s",
              "within margin", "max off-path m", "positions"):
        lag.add_column(c, justify="right")
    for n in names:
        v = vehicles[n]
        if v.flight_lag.size == 0:
            lag.add_row(n, f"{v.margin_s:.1f}", *["-"] * 9, str(v.n_pos))
            continue
        kf = int(np.argmax(np.abs(v.flight_lag)))
        row = [n, f"{v.margin_s:.1f}", f"{v.flight_lag[kf]:+.1f}", f"{v.lag_t[kf]:.0f}",
               f"{v.flight_lag[-1]:+.1f}",
               "yes" if abs(v.flight_lag[kf]) <= v.margin_s else "NO"]
        if v.sched_lag.size:
            ks = int(np.argmax(np.abs(v.sched_lag)))
            row += [f"{v.sched_lag[ks]:+.1f}", f"{v.lag_t[ks]:.0f}",
                    f"{v.sched_lag[0]:+.1f}/{v.sched_lag[-1]:+.1f}",
                    "yes" if abs(v.sched_lag[ks]) <= v.margin_s else "NO"]
        else:
            row += ["-"] * 4
        row += [f"{v.off_path.max():.1f}", str(v.n_pos)]
        lag.add_row(*row)
    console.print(lag)

    over = Table(title="Flight lag over time (s since takeoff start: lag s)")
    over.add_column("vehicle")
    over.add_column("samples")
    for n in names:
        v = vehicles[n]
        if v.flight_lag.size:
            idx = np.unique(np.linspace(0, v.flight_lag.size - 1, 9).astype(int))
            over.add_row(n, "  ".join(f"{v.lag_t[i]:.0f}: {v.flight_lag[i]:+.1f}"
                                      for i in idx))
    console.print(over)

    pairs = Table(title=f"Per pair: planned exact minima vs observed (minima "
                        f"{sep.horizontal_m:g} m / {sep.vertical_m:g} m)")
    for c in ("pair", "planned horiz m", "at s", "dz then m", "planned vert-within m",
              "observed horiz m (link)", "dz then m", "at s", "conflict (link)",
              "recorded horiz m", "dz then m", "recorded vert-within m",
              "conflict (recorded)", "rel. sched lag s", "margin sum s"):
        pairs.add_column(c, justify="right")
    observed = {(o.a, o.b): o for o in flown.observed}
    for p in sched.pairs:
        o = observed.get((p.a, p.b))
        rec = pair_from_tracks(vehicles[p.a], vehicles[p.b], sep.horizontal_m,
                               sep.vertical_m)
        rl, _ = relative_lag(vehicles[p.a], vehicles[p.b])
        pairs.add_row(f"{p.a}-{p.b}", _fmt(p.horizontal_m), _fmt(p.horizontal_s, ".0f"),
                      _fmt(p.vertical_m), _fmt(p.vertical_within_m),
                      _fmt(o.horizontal_m if o else None), _fmt(o.vertical_m if o else None),
                      _fmt(o.at_s * args.speedup if o else None, ".0f"),
                      str(o.conflict) if o else "-",
                      _fmt(rec["horizontal_m"] if rec else None),
                      _fmt(rec["vertical_m"] if rec else None),
                      _fmt(rec["vertical_within_m"] if rec else None),
                      str(rec["conflict"]) if rec else "-", _fmt(rl, "+.1f"),
                      f"{vehicles[p.a].margin_s + vehicles[p.b].margin_s:.1f}")
    console.print(pairs)
    console.print("planned 'at s': seconds after the fleet's start on the schedule; observed "
                  "'at s': the link's at_s (our clock after the first position) x speedup. "
                  "'recorded': the SERIAL1 recordings, b interpolated at a's receive times. "
                  "rel. sched lag: the largest difference of the two schedule lags while both "
                  "flew.")

    for i, n in enumerate(names):
        r = flown.results[i]
        texts = [t for _, t in tracks.get(n, Track()).texts]
        if r.warnings:
            console.print(f"{n} warnings: {list(r.warnings)}")
        console.print(f"{n} STATUSTEXT ({len(texts)}): {texts[:4]} ... {texts[-6:]}")
        armed = tracks.get(n, Track()).armed
        console.print(f"{n} arming (boot s): {[(round(b, 1), on) for _, b, on in armed]}; "
                      f"gate opened at boot {_fmt(vehicles[n].gate_boot)}, left it at "
                      f"{_fmt(vehicles[n].left_boot)}, takeoff start "
                      f"{_fmt(vehicles[n].t0_boot)}, touchdown "
                      f"{_fmt(vehicles[n].touchdown_boot)}")

    out = folder / "fleet_sitl.json"
    out.write_text(json.dumps({
        "speedup": args.speedup, "wall_s": wall, "errors": dict(flown.errors), "error": error,
        "sitl": boot_info,
        "observed": [dataclasses.asdict(o) for o in flown.observed],
        "vehicles": {n: {"flight_s": v.flight_s, "model_s": v.duration_s, "hold_s": v.hold_s,
                         "departure_s": v.departure_s, "speedup": v.speedup,
                         "flight_lag_max": float(np.max(np.abs(v.flight_lag)))
                         if v.flight_lag.size else None,
                         "sched_lag_max": float(np.max(np.abs(v.sched_lag)))
                         if v.sched_lag.size else None, "margin_s": v.margin_s}
                     for n, v in vehicles.items()},
        "tracks": {n: dataclasses.asdict(t) for n, t in tracks.items()},
    }, default=str))
    console.print(f"recorded flights: {out}")
    if args.clean:
        os.chdir("/")
        shutil.rmtree(folder, ignore_errors=True)
    return 0 if not flown.errors and error is None else 1


def _report_ready(names: tuple[str, ...], vehicles: dict[str, Vehicle],
                  tracks: dict[str, Track], calls: dict[str, ReadyCall], gate: Any) -> None:
    """What ``wait_ready_to_fly`` saw on each link and when it returned, against the EKF
    flags (SERIAL1), the "using GPS" STATUSTEXT and arming, all in boot s (and after the
    gate, vehicle s)."""
    from gcs_planner.link.mav import mavlink

    table = Table(title="wait_ready_to_fly on the link under test (boot s; in brackets: "
                        "vehicle s after the gate opened)")
    for c in ("vehicle", "SET_MESSAGE_INTERVAL ack", "EKF reports (link)",
              "first EKF report", "flags at return", "returned", "EKF abs pos (SERIAL1)",
              "EKF3 using GPS", "pre-arm OK", "armed", "arm refusals after return"):
        table.add_column(c, justify="right")
    for n in names:
        tr, call, v = tracks.get(n, Track()), calls.get(n), vehicles[n]
        if not tr.clock or call is None:
            table.add_row(n, *["-"] * 10)
            continue
        cw, cb = np.array([w for w, _ in tr.clock]), np.array([b for _, b in tr.clock])

        def at(wall: float, cw: np.ndarray = cw, cb: np.ndarray = cb,
               gate_boot: float = v.gate_boot) -> str:
            if not math.isfinite(wall):
                return "-"
            b = float(np.interp(wall, cw, cb))
            return f"{b:.1f} ({_fmt(b - gate_boot, '+.1f')})"

        def boot(b: float, gate_boot: float = v.gate_boot) -> str:
            return "-" if not math.isfinite(b) else f"{b:.1f} ({_fmt(b - gate_boot, '+.1f')})"

        acks = [d[1] for _, k, d in call.seen if k == "COMMAND_ACK"
                and d[0] == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL]
        ekf = [(w, d) for w, k, d in call.seen if k == "EKF_STATUS_REPORT"]
        before = [d for w, d in ekf if w <= call.returned]
        returned_boot = float(np.interp(call.returned, cw, cb)) if math.isfinite(
            call.returned) else math.nan
        refusals = [(b, t) for b, t in tr.texts if math.isfinite(returned_boot)
                    and b >= returned_boot and ("Arm" in t or "PreArm" in t)]
        table.add_row(n, ",".join(map(str, acks)) or "none", str(len(ekf)),
                      at(ekf[0][0]) if ekf else "-",
                      f"0x{before[-1]:x}" if before else "-",
                      at(call.returned) if call.raised is None else call.raised,
                      boot(tr.ekf_abs[1] if tr.ekf_abs else math.nan),
                      boot(v.gps_boot), boot(v.ready_boot), boot(v.armed_boot),
                      "; ".join(f"{b:.1f} {t}" for b, t in refusals[:4]) or "none")
    console.print(table)
    for n in names:
        tr = tracks.get(n, Track())
        console.print(f"{n} EKF flags over time (SERIAL1, boot s: flags): "
                      + ", ".join(f"{b:.1f}: 0x{f:x}" for _, b, f in tr.ekf[:12]))
        arm_texts = [(b, t) for b, t in tr.texts if "Arm" in t or "GPS" in t or "EKF" in t]
        console.print(f"{n} arm/GPS/EKF STATUSTEXT (boot s): "
                      + "; ".join(f"{b:.1f} {t}" for b, t in arm_texts[:14]))


def _wait_ready(recorders: dict[str, Any], timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if all(r.timed.ready is not None and r.timed.gps is not None
               for r in recorders.values()):
            time.sleep(2.0)
            console.print("pre-arm OK and EKF using GPS on all: "
                          + ", ".join(f"{n} at boot {r.timed.ready[1]:.1f}/"
                                      f"{r.timed.gps[1]:.1f} s" for n, r in recorders.items()))
            return
        time.sleep(0.2)
    console.print("[yellow]not all SITLs reported pre-arm OK within "
                  f"{timeout_s:.0f} s: {[n for n, r in recorders.items() if r.timed.gps is None]}"
                  "[/yellow]")


if __name__ == "__main__":
    raise SystemExit(main())
