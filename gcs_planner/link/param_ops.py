"""Parameter operations on a ``VehicleLink``: get, set (verified), fetch all, load a file's
values; built on the machines of ``params``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from gcs_planner.errors import InputError, Interrupted, OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.mav import mavlink
from gcs_planner.link.params import (
    Encoding,
    ListMachine,
    Number,
    ParamValue,
    ReadMachine,
    SetMachine,
    encoding_for,
    stored_value,
)
from gcs_planner.link.transfer import Timeouts
from gcs_planner.param_files import NOT_LOADED, FileParam, format_value
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["SetReport", "LoadPlan", "LoadReport", "param_timeouts", "get_param", "set_param",
           "fetch_params", "plan_load", "load_params"]

_MAX_LIST = 4096  # ArduCopter SITL (May 2025) has 1354; a list's watchdog covers this many
_MINDELTA = 1e-6  # MAVProxy's mavparm: a file value this close to the vehicle's is unchanged


def param_timeouts(transfer_s: float = 10.0, *, tries: int = 3) -> Timeouts:
    """Deadlines of the parameter operations: each request sent up to ``tries`` times a
    second apart (MAVProxy's ``mavset``: 1 s, 3 tries), a list allowed ``transfer_s`` plus
    50 ms a parameter (ArduPilot keeps parameters to 30 % of a radio link's bandwidth)."""
    return Timeouts(ack_s=1.0, retries=tries - 1, base_s=transfer_s, per_item_s=0.05)


def _encoding(link: VehicleLink) -> Encoding:
    return encoding_for(link.require_vehicle().firmware)


def _wait(t: Timeouts, rounds: int = 1) -> float:
    return t.ack_s * (t.retries + 2) * rounds


def get_param(link: VehicleLink, name: str, *, timeouts: Timeouts | None = None) -> ParamValue:
    """Read ``name`` from the vehicle (``ReadMachine``).

    A name the vehicle lacks is bad input (InputError, exit 2), as a ground station user
    expects of a mistyped name: it is reported only once the vehicle is seen answering other
    parameter requests (or PX4 says DOES_NOT_EXIST), so a lost link is never blamed on the
    name. Raises TransferError (stage ``param get``) when the vehicle answers nothing.
    """
    t = timeouts if timeouts is not None else param_timeouts()
    machine = ReadMachine(link.require_vehicle().peer, name, encoding=_encoding(link),
                          timeouts=t, me=link.me)
    got = link.run(machine, wait_s=_wait(t, 2)).result()
    if got is None:
        raise InputError(f"no answer for {name} after {machine.name_tries} tries while the "
                         "vehicle answers other parameter requests: the vehicle has no such "
                         "parameter")
    return got


@dataclass(frozen=True, slots=True)
class SetReport:
    """A verified set: the value before (``old``), the read-back (``new``, equal to what the
    wire stores for ``requested``)."""

    old: ParamValue
    new: ParamValue
    requested: Number

    @property
    def name(self) -> str:
        return self.new.name


def set_param(link: VehicleLink, name: str, value: Number, *,
              timeouts: Timeouts | None = None, current: ParamValue | None = None) -> SetReport:
    """Set ``name`` to ``value`` and verify the read-back (``SetMachine``).

    The current value is read first (or given as ``current``): its type decides what the
    vehicle can store, and a value it cannot hold is refused (InputError, ``stored_value``)
    before any PARAM_SET is sent. Raises TransferError (stage ``param set``): no answer
    (TIMEOUT), a read-back that differs (MISMATCH), a PARAM_ERROR; Interrupted (Ctrl-C)
    saying the vehicle may hold either value.
    """
    t = timeouts if timeouts is not None else param_timeouts()
    old = current if current is not None else get_param(link, name, timeouts=t)
    encoding = _encoding(link)
    wanted = stored_value(name, value, old.param_type, encoding)
    machine = SetMachine(link.require_vehicle().peer, name, wanted, old.param_type,
                         encoding=encoding, timeouts=t, me=link.me)
    try:
        return SetReport(old, link.run(machine, wait_s=_wait(t)).result(), value)
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted while setting {name}: the vehicle holds {old.text} or "
                          f"{format_value(wanted, 'param')}; 'param get {name}' tells"
                          ) from None


def fetch_params(link: VehicleLink, *, timeouts: Timeouts | None = None,
                 progress: ProgressFn | None = None) -> tuple[ParamValue, ...]:
    """Every parameter of the vehicle, by index (``ListMachine``); TransferError (stage
    ``param list``) when the vehicle does not answer or stops short."""
    t = timeouts if timeouts is not None else param_timeouts()
    machine = ListMachine(link.require_vehicle().peer, encoding=_encoding(link), timeouts=t,
                          me=link.me, progress=progress)
    return link.run(machine, wait_s=t.deadline_s(_MAX_LIST) + _wait(t)).result()


@dataclass(frozen=True, slots=True)
class LoadPlan:
    """What loading a file would do: ``changes`` (current value, value to store) in file
    order, names whose value is already the file's (``unchanged``), and names no ground
    station loads from a file (``skipped``, ``NOT_LOADED``)."""

    changes: tuple[tuple[ParamValue, Number], ...]
    unchanged: tuple[str, ...]
    skipped: tuple[str, ...]


def plan_load(wanted: Sequence[FileParam], on_vehicle: Mapping[str, ParamValue],
              encoding: Encoding, *, path: str | None = None) -> LoadPlan:
    """Compare a file's values with the vehicle's, before anything is set.

    Raises InputError naming ``path``: every name the vehicle lacks (all of them, at once),
    or the first value its parameter's type cannot hold (with its line). As MAVProxy does,
    a REAL32 within 1e-6 of the vehicle's value is unchanged, so a file written with 6
    decimals (``%f``) loads back as unchanged.
    """
    use = [p for p in wanted if p.name not in NOT_LOADED]
    missing = [p for p in use if p.name not in on_vehicle]
    if missing:
        names = ", ".join(p.name for p in missing)
        raise InputError(f"the vehicle has no parameter{'s' if len(missing) > 1 else ''} "
                         f"{names}; nothing was set", path=path, line=missing[0].line)
    changes: list[tuple[ParamValue, Number]] = []
    unchanged: list[str] = []
    for p in use:
        current = on_vehicle[p.name]
        try:
            value = stored_value(p.name, p.value, current.param_type, encoding)
        except InputError as err:
            raise InputError(f"{err.message}; nothing was set", path=path, line=p.line,
                             field=p.name) from None
        same = (abs(current.value - value) <= _MINDELTA
                if current.param_type == mavlink.MAV_PARAM_TYPE_REAL32
                else current.value == value)
        if same:
            unchanged.append(p.name)
        else:
            changes.append((current, value))
    return LoadPlan(tuple(changes), tuple(unchanged),
                    tuple(p.name for p in wanted if p.name in NOT_LOADED))


@dataclass(frozen=True, slots=True)
class LoadReport:
    """A loaded file: each verified change, and the counts left alone."""

    changed: tuple[SetReport, ...]
    unchanged: tuple[str, ...]
    skipped: tuple[str, ...]


def load_params(link: VehicleLink, wanted: Sequence[FileParam], *, path: str | None = None,
                timeouts: Timeouts | None = None, progress: ProgressFn | None = None
                ) -> LoadReport:
    """Set the vehicle's parameters to a file's (``plan_load`` on one list fetch), only
    those that differ, each verified; ``progress`` hears the list (``param list``) then the
    sets (``param set``: done of the changes). A failure or Ctrl-C part-way raises
    OperationError or Interrupted naming the parameters already changed."""
    t = timeouts if timeouts is not None else param_timeouts()
    held = {p.name: p for p in fetch_params(link, timeouts=t, progress=progress)}
    plan = plan_load(wanted, held, _encoding(link), path=path)
    done: list[SetReport] = []
    try:
        for current, value in plan.changes:
            report(progress, ProgressEvent("param set", len(done), len(plan.changes),
                                           info=current.name))
            done.append(set_param(link, current.name, value, timeouts=t, current=current))
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted during param load: {_changed_text(done)}") from None
    except Interrupted as err:
        raise Interrupted(f"{err}; {_changed_text(done)}") from None
    except OperationError as err:
        raise OperationError(f"{err}; {_changed_text(done)}", stage="param load") from None
    report(progress, ProgressEvent("param set", len(done), len(plan.changes)))
    return LoadReport(tuple(done), plan.unchanged, plan.skipped)


def _changed_text(done: Sequence[SetReport]) -> str:
    if not done:
        return "no parameter was changed"
    return (f"{len(done)} already changed and verified ("
            + ", ".join(f"{r.name} {r.old.text} -> {r.new.text}" for r in done) + ")")
