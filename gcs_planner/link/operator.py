"""Operator commands: change the flight mode, arm, disarm, each verified by a HEARTBEAT.

Each runs the flight's one switch machine (``flight.switch.SwitchMachine``, as the alarms
do) through the link's receive loop and says what its HEARTBEATs showed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.flight.modes import armed, mode_name, mode_table
from gcs_planner.link.flight.switch import (
    FORCE_DISARM_MAGIC,
    Switch,
    SwitchMachine,
    Verdict,
    arm_switch,
    mode_switch,
)
from gcs_planner.link.mav import Message, result_name
from gcs_planner.link.transfer import Timeouts

__all__ = ["set_mode", "arm", "disarm", "Switched", "FORCE_DISARM_MAGIC"]

_VERIFY_S = 3.0  # ArduPilot and PX4 send HEARTBEAT at 1 Hz: three chances
_COMMAND = Timeouts(ack_s=1.5, retries=3)
_REASON_S = 0.5  # after a refusal, the wait for the STATUSTEXT that says why


@dataclass(frozen=True, slots=True)
class Switched:
    """What a command changed, as the HEARTBEATs before and after showed it."""

    before: str
    after: str


def _run(link: VehicleLink, machine: SwitchMachine, what: str, verifying: str,
         describe: Callable[[Message], str]) -> Switch:
    """Run ``machine``; raise its failure as the operator's line (stage ``command``)."""
    t = machine.command.timeouts
    switch = link.run(machine, wait_s=2 * _VERIFY_S + t.ack_s * (t.retries + 1)).result()
    if switch.verdict is Verdict.SHOWN:
        return switch
    if switch.verdict is Verdict.REFUSED:
        assert switch.ack is not None
        name = result_name(switch.ack, "MAV_RESULT")
        why = f": the vehicle says {switch.said!r}" if switch.said else ""
        raise OperationError(f"the vehicle refused to {what} ({name}){why}", stage="command",
                             result=name)
    if switch.verdict is Verdict.NOT_SHOWN and switch.ack is None:
        raise OperationError(f"no COMMAND_ACK for command {machine.command.command}",
                             stage="command", result="TIMEOUT")
    if switch.verdict is Verdict.NOT_SHOWN and switch.heard_after:
        assert switch.before is not None
        raise OperationError(f"the vehicle accepted the command to {what} but its HEARTBEAT "
                             f"still shows {describe(switch.before)}", stage="command",
                             result="NOT_VERIFIED")
    said = verifying if switch.verdict is Verdict.SILENT else what
    raise OperationError(f"no HEARTBEAT within {_VERIFY_S:g} s to verify {said}",
                         stage="command", result="TIMEOUT")


def set_mode(link: VehicleLink, name: str) -> Switched:
    """Switch to the mode ``name`` (case-insensitive, from ``mode_table``) with
    DO_SET_MODE and verify it in a later HEARTBEAT.

    Raises InputError (nothing sent) for a name the vehicle does not have, naming those it
    has; OperationError when it refuses (with its STATUSTEXT) or does not switch.
    """
    vehicle = link.require_vehicle()
    table = mode_table(vehicle)
    wanted = name.strip().upper()
    if wanted not in table:
        modes = ", ".join(table) or "none: it has no flight modes"
        raise InputError(f"the vehicle has no mode {name!r}; its modes: {modes}", field="mode")
    machine = mode_switch(vehicle, table[wanted], verify_s=_VERIFY_S, reason_s=_REASON_S,
                          timeouts=_COMMAND, me=link.me)

    def shown(hb: Message) -> str:
        return mode_name(vehicle, hb)

    switch = _run(link, machine, f"switch to {wanted}", f"mode {wanted}", shown)
    assert switch.before is not None and switch.last is not None
    return Switched(shown(switch.before), shown(switch.last))


def _arm_state(hb: Message) -> str:
    return "armed" if armed(hb) else "disarmed"


def arm(link: VehicleLink) -> Switched:
    """ARM (COMPONENT_ARM_DISARM 1), verified by a HEARTBEAT with the armed flag; the
    vehicle's refusal says why (its STATUSTEXT, e.g. "PreArm: ...")."""
    return _arm_disarm(link, arm=True, force=False)


def disarm(link: VehicleLink, *, force: bool = False) -> Switched:
    """DISARM, verified; ``force`` sends the spec's magic number so the vehicle disarms even
    in the air (its motors stop: it falls). The caller refuses an in-air disarm without
    ``force``."""
    return _arm_disarm(link, arm=False, force=force)


def _arm_disarm(link: VehicleLink, *, arm: bool, force: bool) -> Switched:
    what = "arm" if arm else "disarm"
    machine = arm_switch(link.require_vehicle(), arm=arm, force=force, verify_s=_VERIFY_S,
                         reason_s=_REASON_S, timeouts=_COMMAND, me=link.me)
    switch = _run(link, machine, what, what, _arm_state)
    assert switch.before is not None
    return Switched(_arm_state(switch.before), "armed" if arm else "disarmed")
