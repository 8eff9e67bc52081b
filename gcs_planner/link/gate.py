"""The pre-flight gate: read the vehicle's state, judge it, wait for what settles, refuse.

Every command that acts on a vehicle passes here first (``app.vehicle``, ``app.fly``), so no
action reaches a vehicle whose state was not read and judged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.telemetry import read_state, state_messages
from gcs_planner.preflight import Action, Check, Preflight, PreflightLimits, VehicleState, judge
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.dem import HeightSource

__all__ = ["GateOptions", "preflight_gate", "judge_state"]

# Actions read with every state message; the others with only what says it is flying.
_FULL = frozenset({Action.FLY, Action.ARM, Action.STATUS})
ExtraChecks = Callable[[VehicleState], tuple[Check, ...]]


@dataclass(frozen=True, slots=True)
class GateOptions:
    """What the gate judges against: the limits, the airframe the request plans for (None:
    any), the DEM the home is compared with (None: none), the item a takeover names, and
    how long to wait for a settling vehicle's GPS, EKF and home (``ready_s``)."""

    limits: PreflightLimits = PreflightLimits()
    airframe: str | None = None
    terrain: HeightSource | None = None
    takeover_item: int | None = None
    ready_s: float = 0.0


def _ground(state: VehicleState, terrain: HeightSource | None) -> float | None:
    if terrain is None:
        return None
    if state.home is None:
        return math.nan
    return float(terrain.height_at(state.home[0], state.home[1]))


def judge_state(state: VehicleState, action: Action, options: GateOptions) -> Preflight:
    return judge(state, action, limits=options.limits, airframe=options.airframe,
                 ground_at_home_m=_ground(state, options.terrain),
                 takeover_item=options.takeover_item)


def preflight_gate(link: VehicleLink, action: Action, options: GateOptions = GateOptions(), *,
                   extra: ExtraChecks | None = None, progress: ProgressFn | None = None,
                   on_result: Callable[[Preflight], None] | None = None) -> Preflight:
    """Read and judge the vehicle's state for ``action``; return the result, or raise its
    refusal (InputError naming the check and the measured value) after ``on_result`` has
    seen it.

    When only checks a booting vehicle passes by itself fail (GPS fix, EKF, home,
    position: ``Preflight.waiting``), the state is read again each second for up to
    ``options.ready_s``, the reason going to ``progress``. ``extra`` adds checks computed
    from the final state (the transit to the mission's start).
    """
    full = action in _FULL
    wanted = state_messages(link, full=full)
    result = judge_state(read_state(link, wanted=wanted, timeout_s=4.0 if full else 1.5,
                               progress=progress), action, options)
    end = link.clock() + options.ready_s
    while result.waiting and link.clock() < end:
        why = "; ".join(f"{c.name}: {c.measured}" for c in result.failures)
        report(progress, ProgressEvent("preflight", 0, 1, info=f"waiting for {why}"))
        result = judge_state(read_state(link, wanted=wanted, listen_s=0.0, timeout_s=1.5), action,
                        options)
    if extra is not None and not result.failures:
        for check in extra(result.state):
            result = result.with_check(check)
    if on_result is not None:
        on_result(result)
    refusal = result.refusal()
    if refusal is not None:
        raise refusal
    return result
