"""Upload a planned mission to a vehicle and fly it: the pre-flight gate, the transit check,
the verified upload (with the vehicle's mission saved first), the start and the watch.

Every step goes through the one connection path (``app.vehicle``); pymavlink is imported
only when a link opens.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict, Unpack

from gcs_planner.app.result import PlanResult, require_safe, with_warnings
from gcs_planner.app.vehicle import (
    Connection,
    gated,
    open_vehicle,
    upload_with_backup,
)
from gcs_planner.mission.model import Home
from gcs_planner.preflight import Action
from gcs_planner.progress import ProgressFn

if TYPE_CHECKING:
    from gcs_planner.app.fence import FenceArmed, FenceCheck
    from gcs_planner.link import Vehicle, VehicleLink
    from gcs_planner.link.flight import OnAlarm
    from gcs_planner.link.gate import ExtraChecks
    from gcs_planner.preflight import Check, Preflight, VehicleState

__all__ = ["VehicleOptions", "upload_plan", "fly_plan"]


class VehicleOptions(TypedDict):
    """How a service treats every vehicle: progress, where backups go, the pre-flight view."""

    progress: ProgressFn | None
    backup_path: Path | None
    backup_vehicle: str | None
    on_preflight: Callable[[Preflight], None] | None


def upload_plan(result: PlanResult, connection: Connection, *,
                takeover_item: int | None = None, **options: Unpack[VehicleOptions]
                ) -> PlanResult:
    """Upload and verify the mission; raises OperationError unless verified.

    A vehicle that is armed or flying is refused (InputError, nothing sent) unless
    ``takeover_item`` names the item it flies; so is one of another airframe. ``options``
    are the ``VehicleOptions``.
    """
    notes: list[str] = []
    with _uploaded(result, connection, Action.UPLOAD, notes=notes,
                   takeover_item=takeover_item, **options) as (_, _, result):
        pass
    return with_warnings(result, *notes)


def fly_plan(result: PlanResult, connection: Connection, *,
             flight_timeout_s: float | None = None, force: bool = False,
             before_flight: Callable[[VehicleLink, PlanResult], None] | None = None,
             takeover_item: int | None = None, ready_s: float = 60.0,
             start_item: int | None = None, on_alarm: OnAlarm = "loiter",
             alarm_margin_m: float = 10.0, stall_s: float = 30.0, fence: bool = False,
             on_fence: Callable[[FenceArmed], None] | None = None,
             **options: Unpack[VehicleOptions]) -> PlanResult:
    """Upload, verify, start the mission as the vehicle's firmware needs and follow it
    until the last item is reached (and, for a LAND, the vehicle has disarmed).

    Before anything is sent the vehicle's state is judged (``preflight``: not armed or
    flying unless ``takeover_item`` names its item, the request's airframe, its home
    within ``home_tolerance_m`` of our DEM, a 3D fix, a healthy EKF, battery; GPS, EKF
    and home are waited for up to ``ready_s``), and so is the transit from where it is
    to the mission's first item (``mission.transit``), exactly like every other leg: an
    unsafe one is refused (InputError naming its lowest clearance and where) unless
    ``force``, which flies it after that warning. ``before_flight`` gets the open link
    and the result with the verified upload, and may hold the start (a fleet waits for
    every vehicle's upload, then for its departure time) or refuse it (raise).

    The flight is watched (``link.flight.fly_mission``): ground contact, a disarm in the
    air, no progress for ``stall_s`` or a height below the required clearance less
    ``alarm_margin_m`` end it with one line and ``on_alarm`` commanded; ``start_item``
    flies from that wire item on (``fly --from-item``).

    ``fence`` (``fly --fence``): the request's zones become the vehicle's fence before it
    arms. Its fence parameters are judged before anything is sent (``app.fence.fence_check``:
    InputError naming the parameter or zone), then, after the mission, the fence is uploaded
    and read back identical and FENCE_ENABLE set to 1 and read back (``arm_fence``;
    ``on_fence`` gets what was done); a failure there stops the flight before arming.
    """
    from gcs_planner.link import for_vehicle
    from gcs_planner.link.flight import fly_mission

    progress = options["progress"]
    notes: list[str] = []
    checked: list[FenceCheck] = []
    with _uploaded(result, connection, Action.FLY, notes=notes, takeover_item=takeover_item,
                   ready_s=ready_s, extra=lambda state: _transit(result, state, force,
                                                                 start_item),
                   before_upload=(lambda link: checked.append(_fence_check(
                       link, result, connection))) if fence else None,
                   **options) as (link, vehicle, result):
        if checked:
            from gcs_planner.app.fence import arm_fence

            armed = arm_fence(link, result, checked[0], connection, progress=progress)
            if on_fence is not None:
                on_fence(armed)
        if before_flight is not None:
            before_flight(link, result)
        limit = flight_timeout_s or _flight_time_s(result) * 2.0 + 60.0
        log = fly_mission(link, for_vehicle(result.mission, vehicle), timeout_s=limit,
                          progress=progress, terrain=result.terrain,
                          start_item=start_item, on_alarm=on_alarm,
                          required_clearance_m=None if result.request.paper else
                          result.required_clearance_m, alarm_margin_m=alarm_margin_m,
                          stall_s=stall_s)
    return with_warnings(dataclasses.replace(result, flight=log), *notes)


def _fence_check(link: VehicleLink, result: PlanResult, connection: Connection
                 ) -> FenceCheck:
    from gcs_planner.app.fence import fence_check

    return fence_check(link, result, connection)


@contextmanager
def _uploaded(result: PlanResult, connection: Connection, action: Action, *,
              notes: list[str], takeover_item: int | None = None, ready_s: float = 0.0,
              extra: ExtraChecks | None = None,
              before_upload: Callable[[VehicleLink], None] | None = None,
              progress: ProgressFn | None = None,
              backup_path: Path | None = None, backup_vehicle: str | None = None,
              on_preflight: Callable[[Preflight], None] | None = None
              ) -> Iterator[tuple[VehicleLink, Vehicle, PlanResult]]:
    """An open link to the vehicle that now holds the verified mission (safe plans only);
    yields the link, the vehicle and the result with the upload, the backup and the
    vehicle's note. The pre-flight gate (``app.vehicle.gated``, with ``extra`` checks) may
    refuse the vehicle before anything is sent; its result, warnings included, goes to
    ``on_preflight``; ``before_upload`` may still refuse the vehicle (raise) after it.

    The plan's DEM is served to the vehicle's terrain requests while the link is open
    (the terrain the mission was checked on is then the vehicle's); what could not be
    served is appended to ``notes`` (from the server's thread, so read it after)."""
    from gcs_planner.link.gate import GateOptions
    from gcs_planner.vehicles.airframes import airframe_class

    require_safe(result, action.value)
    with open_vehicle(connection, terrain=result.terrain, warn=notes.append) as link:
        vehicle = link.require_vehicle()
        if vehicle.note:
            result = with_warnings(result, vehicle.note)
        gate = GateOptions(result.request.preflight,
                           airframe_class(result.request.mission.vehicle_type),
                           result.terrain if result.request.paper is None else None,
                           takeover_item, ready_s)
        # its warnings reach the operator through on_preflight, before anything is sent
        gated(link, action, gate, extra=extra, progress=progress, on_preflight=on_preflight)
        if _plane(result) and takeover_item is None:
            from gcs_planner.app.plane_checks import check_plane

            check_plane(link, result)  # its own parameters and heading, before anything is sent
        if before_upload is not None:
            before_upload(link)
        done = upload_with_backup(link, result.mission, connection.timeouts(), verify=True,
                                  backup_path=backup_path, progress=progress,
                                  backup_vehicle=backup_vehicle)
        yield link, vehicle, dataclasses.replace(result, upload=done.report,
                                                 backup=done.backup)


def _plane(result: PlanResult) -> bool:
    from gcs_planner.vehicles.airframes import Airframe, airframe_of

    return airframe_of(result.mission.vehicle_type) is Airframe.PLANE and (
        result.terrain is not None and result.request.paper is None)


def _transit(result: PlanResult, state: VehicleState, force: bool,
             start_item: int | None) -> tuple[Check, ...]:
    """The transit check: the way from where the vehicle is to the first item it flies,
    judged exactly (``mission.transit``); with ``force`` an unsafe one is a warning."""
    from gcs_planner.mission.transit import judge_transit
    from gcs_planner.mission.wire import to_vehicle_items
    from gcs_planner.preflight import Check, Verdict

    need = f"the way to the route keeps {result.required_clearance_m:g} m (--force: fly it)"
    if result.terrain is None or result.request.paper is not None:
        return ()
    if _plane(result) and not state.flying:
        # a plane does not climb where it stands: its climb-out from home along the heading
        # it points at is proven again with its own parameters (app.plane_checks)
        return ()
    if state.lat_deg is None or state.lon_deg is None or state.alt_amsl_m is None:
        return (Check("transit", Verdict.FAIL, "no position: cannot judge the way from the "
                      "vehicle to the route", need),)
    home = (Home.from_deg(*state.home) if state.home is not None
            else Home.from_deg(state.lat_deg, state.lon_deg, state.alt_amsl_m))
    transit = judge_transit(to_vehicle_items(result.mission),
                            (state.lat_deg, state.lon_deg, state.alt_amsl_m), home,
                            result.terrain, in_air=state.flying,
                            required_m=result.required_clearance_m, start_item=start_item)
    if transit.safe:
        return (Check("transit", Verdict.OK, transit.text(), need),)
    if force:
        return (Check("transit", Verdict.WARN, f"--force: flying an unsafe {transit.text()}",
                      need),)
    return (Check("transit", Verdict.FAIL, transit.text(), need),)


def _flight_time_s(result: PlanResult) -> float:
    """The modelled flight time (``fleet.timing``): climbs at the vertical rates take longer
    than the length over the cruise speed says."""
    from gcs_planner.fleet.timing import flight_profile, home_frame

    flat = result.length_m / result.request.mission.cruise_speed_m_s
    if result.terrain is None or result.mission.home is None:
        return flat
    profile = flight_profile(result.request.name, result.mission, result.terrain,
                             home_frame(result.mission))
    return max(flat, profile.duration_s)
