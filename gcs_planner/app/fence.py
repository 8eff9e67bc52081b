"""Fence and rally lists on a vehicle from files: what ``fence``/``rally`` upload, download
and clear call (issue 23 point 4); and ``fly --fence``'s fence, checked against the
vehicle's fence parameters, uploaded and enforced before arming (``fence_check``,
``arm_fence``). Their ``--json`` documents are in ``app.serialize``.

Zone files: a request ``.toml`` (its ``[airspace]``/``[[zones]]``) or a ``.geojson`` zones
file, read here; ``.plan``, ``QGC WPL`` and MAVProxy fence and rally files through
``gcs_planner.mission.fence_files`` when that module is installed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gcs_planner.airspace.model import Keep, Zone
from gcs_planner.airspace.parse import parse_airspace
from gcs_planner.app.vehicle import Connection, PreflightFn, VehicleFn, gated, open_vehicle
from gcs_planner.errors import InputError
from gcs_planner.fileio import require_folder
from gcs_planner.mission import fence_files
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.preflight import Action
from gcs_planner.progress import ProgressFn
from gcs_planner.request import read_toml

if TYPE_CHECKING:
    from gcs_planner.app.result import PlanResult
    from gcs_planner.link import VehicleLink
    from gcs_planner.link.fence_ops import ListReport
    from gcs_planner.link.gate import GateOptions

__all__ = ["ListFile", "load_zones", "load_rally_points", "upload_fence_file",
           "upload_rally_file", "download_fence", "download_rally", "clear_list_on",
           "read_zones", "FenceCheck", "FenceArmed", "fence_check", "arm_fence"]

def read_zones(path: Path) -> tuple[tuple[Zone, ...], float | None]:
    """The zones of ``path`` and the margin it states: a request .toml's ``[[zones]]`` (and
    ``[airspace]``: its margin), or any fence file ``fence_files.load_fence`` reads (.plan,
    QGC WPL, MAVProxy, GeoJSON; no margin); InputError naming the file, zone and key."""
    if path.suffix.lower() == ".toml":
        read = parse_airspace(read_toml(path), base=path.parent, where=str(path))
        return read.zones, read.margin_m
    return fence_files.load_fence(path), None


def load_zones(path: Path) -> tuple[Zone, ...]:
    """The zones of ``path`` (``read_zones``), refusing a file that holds none."""
    zones = read_zones(path)[0]
    if not zones:
        raise InputError("no zones to upload as a fence", path=str(path), field="zones")
    return zones


def load_rally_points(path: Path) -> tuple[RallyPoint, ...]:
    """The rally points of a .plan / QGC WPL / MAVProxy rally file (fence_files)."""
    points = fence_files.load_rally(path)
    if not points:
        raise InputError("no rally points to upload", path=str(path), field="rallyPoints")
    return points


@dataclass(frozen=True, slots=True)
class ListFile:
    """What a download got: the zones or points, and the file written (None: none)."""

    zones: tuple[Zone, ...] = ()
    points: tuple[RallyPoint, ...] = ()
    path: Path | None = None


def _upload(connection: Connection, send: Callable[[Any], ListReport], *,
            on_vehicle: VehicleFn | None, gate: GateOptions | None,
            on_preflight: PreflightFn | None, progress: ProgressFn | None) -> ListReport:
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        gated(link, Action.UPLOAD, gate, progress=progress, on_preflight=on_preflight)
        return send(link)


def upload_fence_file(path: Path, connection: Connection, *, verify: bool = True,
                      retries: int = 3, progress: ProgressFn | None = None,
                      on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                      on_preflight: PreflightFn | None = None
                      ) -> tuple[tuple[Zone, ...], ListReport]:
    """Read ``path``'s zones (InputError: nothing sent), then replace the vehicle's fence
    with them (``fence_ops.upload_fence``: verified, transactional)."""
    from gcs_planner.link.fence_ops import upload_fence

    zones = load_zones(path)
    report = _upload(connection, lambda link: upload_fence(
        link, zones, verify=verify, retries=retries, timeouts=connection.timeouts(),
        progress=progress), on_vehicle=on_vehicle, gate=gate, on_preflight=on_preflight,
        progress=progress)
    return zones, report


def upload_rally_file(path: Path, connection: Connection, *, verify: bool = True,
                      retries: int = 3, progress: ProgressFn | None = None,
                      on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                      on_preflight: PreflightFn | None = None
                      ) -> tuple[tuple[RallyPoint, ...], ListReport]:
    """Read ``path``'s rally points, then replace the vehicle's rally list with them."""
    from gcs_planner.link.fence_ops import upload_rally

    points = load_rally_points(path)
    report = _upload(connection, lambda link: upload_rally(
        link, points, verify=verify, retries=retries, timeouts=connection.timeouts(),
        progress=progress), on_vehicle=on_vehicle, gate=gate, on_preflight=on_preflight,
        progress=progress)
    return points, report


def _check_out(out: Path | None, allowed: tuple[str, ...]) -> None:
    """Before anything is read: never download what cannot be written."""
    if out is None:
        return
    if out.suffix.lower() not in allowed:
        raise InputError(f"expected one of {', '.join(allowed)}", path=str(out), field="out")
    require_folder(out, field="out")


def download_fence(connection: Connection, out: Path | None = None, *,
                   progress: ProgressFn | None = None, on_vehicle: VehicleFn | None = None
                   ) -> ListFile:
    """The vehicle's fence as zones, written to ``out`` (fence_files.save_fence) if given."""
    from gcs_planner.link.fence_ops import download_fence as read

    _check_out(out, fence_files.FENCE_WRITE_SUFFIXES)
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        zones = read(link, timeouts=connection.timeouts(), progress=progress)
    if out is not None:
        fence_files.save_fence(zones, out)
    return ListFile(zones=zones, path=out)


def download_rally(connection: Connection, out: Path | None = None, *,
                   progress: ProgressFn | None = None, on_vehicle: VehicleFn | None = None
                   ) -> ListFile:
    """The vehicle's rally points, written to ``out`` (fence_files.save_rally) if given."""
    from gcs_planner.link.fence_ops import download_rally as read

    _check_out(out, fence_files.RALLY_WRITE_SUFFIXES)
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        points = read(link, timeouts=connection.timeouts(), progress=progress)
    if out is not None:
        fence_files.save_rally(points, out)
    return ListFile(points=points, path=out)


def clear_list_on(connection: Connection, mission_type: int, *,
                  on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                  on_preflight: PreflightFn | None = None) -> None:
    """Delete the vehicle's fence (1) or rally list (2), after the pre-flight gate."""
    from gcs_planner.link.fence_ops import clear_list

    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        gated(link, Action.CLEAR, gate, on_preflight=on_preflight)
        clear_list(link, mission_type, timeouts=connection.timeouts())


# --- fly --fence -----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FenceCheck:
    """The vehicle's fence parameters as read before anything is sent: ``types`` (its
    FENCE_TYPE), the other fences FENCE_ENABLE turns on with ours (``also``: each one's
    name and limit as text), and how far from home / how high above it the flight goes."""

    types_param: str
    types: int
    enable_param: str
    also: tuple[str, ...]
    farthest_m: float
    highest_m: float


@dataclass(frozen=True, slots=True)
class FenceArmed:
    """What ``fly --fence`` put on the vehicle before arming: the zones, their verified
    upload, FENCE_ENABLE before and as read back, and the check it passed."""

    zones: tuple[Zone, ...]
    report: ListReport
    enabled_before: float
    enabled: float
    check: FenceCheck


def _reach(result: PlanResult) -> tuple[float, float]:
    """The farthest the flight goes from its home (m, horizontally) and the highest above
    it (m): at the path's vertices and the mission's positional items, where straight legs
    reach their extremes."""
    import pymap3d

    home = result.mission.home
    path = result.path
    lat0, lon0, h0 = ((home.lat_deg, home.lon_deg, home.alt_amsl_m) if home is not None
                      else (float(path[0][0]), float(path[0][1]), float(path[0][2])))
    points = [(float(p[0]), float(p[1])) for p in path]
    points += [(i.lat_deg, i.lon_deg) for i in result.mission.items if i.positional
               and (i.x, i.y) != (0, 0)]
    farthest = 0.0
    for lat, lon in points:
        east, north, _ = pymap3d.geodetic2enu(lat, lon, h0, lat0, lon0, h0)
        farthest = max(farthest, float(np.hypot(east, north)))
    highest = max((float(p[2]) - h0 for p in path), default=0.0)
    return farthest, highest


def fence_check(link: VehicleLink, result: PlanResult, connection: Connection) -> FenceCheck:
    """Before anything is sent for ``fly --fence``: the request has zones, the firmware has
    fence parameters we know, FENCE_TYPE enforces uploaded fences (bit 2, value 4; never
    set by us: ArduPilot's docs leave the fence types to the operator), every other fence
    FENCE_ENABLE turns on (the circle round home, the ceiling) leaves room for the whole
    flight, and no leg passes over or under a keep-out zone (a fence has no floor or
    ceiling). InputError (exit 2, nothing sent) naming the parameter or zone otherwise."""
    from gcs_planner.link.param_ops import get_param, param_timeouts
    from gcs_planner.mission.model import Firmware
    from gcs_planner.vehicles.ardupilot import ARDUPILOT_FENCE

    zones = result.request.airspace.zones
    if not zones:
        raise InputError("fly --fence: the request has no zones to fence; nothing was sent",
                         field="zones")
    vehicle = link.require_vehicle()
    if vehicle.firmware is not Firmware.ARDUPILOT:
        raise InputError(f"fly --fence: enforcing a fence on {vehicle.firmware.name} is not "
                         "supported (ArduPilot: FENCE_ENABLE); upload it with 'fence upload' "
                         "and enable it on the vehicle; nothing was sent", field="--fence")
    facts = ARDUPILOT_FENCE
    timeouts = param_timeouts(connection.transfer_s)

    def value(name: str) -> float:
        return float(get_param(link, name, timeouts=timeouts).value)

    types = int(value(facts.types))
    named = ", ".join(name for bit, name in facts.bit_names if types & bit) or "none"
    if not types & facts.zones_bit:
        raise InputError(
            f"fly --fence: {facts.types} is {types} ({named}): without bit {facts.zones_bit} "
            f"(inclusion/exclusion circles and polygons) the vehicle ignores an uploaded "
            f"fence; set {facts.types} to {types | facts.zones_bit} on the vehicle (its "
            "other fence types are the operator's choice); nothing was sent",
            field=facts.types)
    _over_or_under(result)
    farthest, highest = _reach(result)
    margin = value(facts.margin)
    also: list[str] = []
    if types & facts.circle_bit:
        radius = value(facts.radius)
        if farthest >= radius - margin:
            raise InputError(
                f"fly --fence: {facts.types} {types} also enables the circle centred on home "
                f"({facts.radius} {radius:g} m, {facts.margin} {margin:g} m), but the flight "
                f"goes {farthest:.0f} m from home: raise {facts.radius} or clear bit "
                f"{facts.circle_bit} of {facts.types}; nothing was sent", field=facts.radius)
        also.append(f"circle centred on home ({facts.radius} {radius:g} m)")
    if types & facts.alt_max_bit:
        ceiling = value(facts.alt_max)
        if highest >= ceiling - margin:
            raise InputError(
                f"fly --fence: {facts.types} {types} also enables the ceiling "
                f"({facts.alt_max} {ceiling:g} m above home, {facts.margin} {margin:g} m), "
                f"but the flight climbs {highest:.0f} m above home: raise {facts.alt_max} or "
                f"clear bit {facts.alt_max_bit} of {facts.types}; nothing was sent",
                field=facts.alt_max)
        also.append(f"max altitude ({facts.alt_max} {ceiling:g} m above home)")
    return FenceCheck(facts.types, types, facts.enable, tuple(also), farthest, highest)


def _over_or_under(result: PlanResult) -> None:
    """A leg that clears a keep-out zone only vertically would breach the vehicle's fence."""
    for d in result.zones:
        if d.keep is Keep.OUT and d.horizontal_m <= 0.0:
            raise InputError(
                f"fly --fence: leg {d.leg} passes over or under zone {d.zone!r}, which the "
                "vehicle's fence takes as a breach (a fence has no floor or ceiling); fly "
                "without --fence or replan around it; nothing was sent", field="zones")


def arm_fence(link: VehicleLink, result: PlanResult, check: FenceCheck, connection: Connection,
              *, progress: ProgressFn | None = None) -> FenceArmed:
    """Upload the request's zones as the vehicle's fence (verified by read-back,
    transactional: a failure raises TransferError and leaves the old fence), then set
    FENCE_ENABLE to 1 and read it back; no other parameter is changed."""
    from gcs_planner.link.fence_ops import upload_fence
    from gcs_planner.link.param_ops import param_timeouts, set_param

    zones = result.request.airspace.zones
    report = upload_fence(link, zones, verify=True, timeouts=connection.timeouts(),
                          progress=progress)
    done = set_param(link, check.enable_param, 1,
                     timeouts=param_timeouts(connection.transfer_s))
    return FenceArmed(zones, report, float(done.old.value), float(done.new.value), check)
