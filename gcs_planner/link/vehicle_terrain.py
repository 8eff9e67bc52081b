"""The vehicle's own terrain database: TERRAIN_CHECK a terrain-frame mission before flying it."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.mav import is_from, mavlink
from gcs_planner.mission.commands import FRAME_TERRAIN
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.dem import flat_distance_m

__all__ = ["TERRAIN_CHECK_STEP_M", "TerrainCheck", "terrain_check_points",
           "require_vehicle_terrain"]

TERRAIN_CHECK_STEP_M = 1000.0
"""Along a terrain-frame leg, a TERRAIN_CHECK at least this often: ArduPilot's grid blocks
are 2.4 x 2.8 km at its default 100 m spacing, so no block a leg crosses goes unchecked."""


@dataclass(frozen=True, slots=True)
class TerrainCheck:
    """The vehicle had terrain at all ``points`` checked; its last TERRAIN_REPORT said
    ``pending`` blocks still missing (0: all it wants is loaded) and ``loaded``."""

    points: int
    pending: int
    loaded: int


def terrain_check_points(items: tuple[MissionItem, ...], *,
                         step_m: float = TERRAIN_CHECK_STEP_M) -> dict[tuple[int, int], int]:
    """Where to TERRAIN_CHECK a mission: every terrain-frame item's position, and points
    along the leg into it at most ``step_m`` apart; (lat_e7, lon_e7) -> the item's seq."""
    points: dict[tuple[int, int], int] = {}
    before: MissionItem | None = None
    for item in items:
        if not (item.positional and (item.x or item.y)):
            continue
        if item.frame == FRAME_TERRAIN:
            if before is not None:
                length = flat_distance_m(item.lat_deg, item.lon_deg, before.lat_deg,
                                         before.lon_deg)
                n = math.ceil(length / step_m)
                for k in range(1, n):
                    t = k / n
                    points.setdefault((round(before.x + t * (item.x - before.x)),
                                       round(before.y + t * (item.y - before.y))), item.seq)
            points.setdefault((item.x, item.y), item.seq)
        before = item
    return points


def require_vehicle_terrain(link: VehicleLink, items: tuple[MissionItem, ...], *,
                            timeout_s: float = 60.0, retry_s: float = 1.0,
                            progress: ProgressFn | None = None) -> TerrainCheck:
    """TERRAIN_CHECK the mission's terrain-frame points (``terrain_check_points``) until the
    vehicle's TERRAIN_REPORT for each says it has terrain there (``spacing`` not 0), then
    until it reports nothing pending (or ``timeout_s`` ends: blocks it wants beside the
    route may be ones no one can serve).

    A vehicle flying heights above its own terrain without terrain there falls back on
    extrapolation or a failsafe, never on our DEM; so this is checked before arming.
    Raises OperationError (stage ``terrain``) naming the items still without terrain.
    """
    vehicle = link.require_vehicle()
    missing = terrain_check_points(items)
    total, pending, loaded = len(missing), -1, 0
    end = link.clock() + timeout_s
    ask_at = -math.inf
    with link.subscribe("TERRAIN_REPORT") as inbox:
        while missing or pending != 0:
            now = link.clock()
            if now >= end:
                if missing:
                    raise _no_terrain(missing, pending, timeout_s)
                break
            if now >= ask_at:
                ask_at = now + retry_s
                for lat, lon in missing or list(terrain_check_points(items))[:1]:
                    link.send(mavlink.MAVLink_terrain_check_message(lat, lon))
            msg = link.next_message(inbox, 0.1)
            if msg is None or not is_from(msg, vehicle.peer):
                continue
            pending, loaded = int(msg.pending), int(msg.loaded)
            if msg.spacing:
                missing.pop((int(msg.lat), int(msg.lon)), None)
            report(progress, ProgressEvent(
                "terrain", total - len(missing), total,
                info=f"vehicle terrain: {pending} blocks pending, {loaded} loaded"))
    return TerrainCheck(total, max(pending, 0), loaded)


def _no_terrain(missing: dict[tuple[int, int], int], pending: int,
                timeout_s: float) -> OperationError:
    seqs = sorted(set(missing.values()))
    lat, lon = next(iter(missing))
    if pending < 0:
        why = ("it answered no TERRAIN_CHECK: it does not take terrain over MAVLink "
               "(ArduPilot with TERRAIN_ENABLE=1 does)")
    else:
        why = (f"no terrain at {len(missing)} point(s), first {lat / 1e7:.6f}, "
               f"{lon / 1e7:.6f} (its report: {pending} blocks pending; outside our DEM "
               "or a void?)")
    return OperationError(f"not flying a terrain-frame mission over ground the vehicle does "
                          f"not know: after {timeout_s:g} s {why}; legs into item(s) "
                          f"{', '.join(map(str, seqs))}", stage="terrain", result="NO_TERRAIN")
