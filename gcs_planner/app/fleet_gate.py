"""A fleet's vehicles, each in its own thread with its own link: nobody departs until every
vehicle has uploaded and verified (``Gate``), and one vehicle's failure is kept with its
name, never raised over the others' state."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping

from gcs_planner.app.plan import PlannerService
from gcs_planner.app.result import PlanResult
from gcs_planner.app.vehicle import Connection
from gcs_planner.errors import GcsPlannerError, Interrupted, OperationError
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["Gate", "NotStarted", "VehicleProgress", "Work", "run_each"]

VehicleProgress = Callable[[str], "ProgressFn | None"]


class NotStarted(OperationError):
    """A vehicle kept on the ground because another failed (or the fleet was stopped)."""


class Gate:
    """Nobody departs until every vehicle has arrived (verified); a failure keeps all on the
    ground. Then each holds for its own departure delay."""

    def __init__(self, names: tuple[str, ...], progress: VehicleProgress) -> None:
        self.waiting = set(names)
        self.failed: list[str] = []
        self.departed: set[str] = set()
        self.verified: dict[str, PlanResult] = {}  # the result of each verified upload
        self.opened_at: float | None = None
        self.stopped = False  # the operator's Ctrl-C: no vehicle departs any more
        self.progress = progress
        self._changed = threading.Condition()

    def depart(self, name: str, hold_s: float) -> None:
        """Arrive verified and ready to arm, wait for all, hold ``hold_s``; raise if the
        fleet will not fly."""
        with self._changed:
            self.waiting.discard(name)
            if not self.waiting and self.opened_at is None and not self._halted():
                self.opened_at = time.monotonic()
            self._changed.notify_all()
            while self.opened_at is None and not self._halted():
                report(self.progress(name), ProgressEvent("gate", 0, 1, info="verified; "
                                                          "waiting for the others"))
                self._changed.wait(0.5)
            self._raise_if_halted()
            assert self.opened_at is not None  # the loop above ended on it or a halt
            leave = self.opened_at + hold_s
            while (left := leave - time.monotonic()) > 0 and not self._halted():
                report(self.progress(name), ProgressEvent("hold", 0, 1,
                                                          info=f"departs in {left:.0f} s"))
                self._changed.wait(min(left, 1.0))
            if self._halted():
                raise NotStarted("not started: the fleet was stopped during its hold",
                                  stage="fleet")
            self.departed.add(name)

    def _halted(self) -> bool:
        return self.stopped or bool(self.failed)

    def _raise_if_halted(self) -> None:
        if self.failed:
            raise NotStarted(f"not started: {', '.join(self.failed)} failed, so no "
                              "vehicle departs; its verified mission stays uploaded",
                              stage="fleet")
        if self.stopped:
            raise NotStarted("not started: the fleet was stopped; its verified mission "
                              "stays uploaded", stage="fleet")

    def fail(self, name: str) -> None:
        """A vehicle failed: before the gate opened it keeps every vehicle on the ground;
        after, the others fly on (each vehicle is on its own from then)."""
        with self._changed:
            if self.opened_at is None:
                self.failed.append(name)
            self._changed.notify_all()

    def stop(self) -> None:
        """The operator stopped the fleet: nobody departs any more, not even from a hold."""
        with self._changed:
            self.stopped = True
            self._changed.notify_all()


def _interrupted_note(names: tuple[str, ...], gate: Gate, done: Mapping[str, PlanResult],
                      errors: Mapping[str, str]) -> str:
    states = []
    for name in names:
        if name in done:
            states.append(f"{name} finished")
        elif name in errors:
            states.append(f"{name} failed")
        elif name in gate.departed:
            states.append(f"{name} is flying its mission without us")
        else:
            states.append(f"{name} did not depart")
    return "interrupted while flying the fleet: " + "; ".join(states)


Work = Callable[[PlannerService, str, Connection, Gate], PlanResult]


def run_each(names: tuple[str, ...], connections: Mapping[str, Connection], work: Work,
             vehicle_progress: VehicleProgress
             ) -> tuple[dict[str, PlanResult], dict[str, str]]:
    """``work`` for every vehicle (by name) in its own thread, each with its own
    ``PlannerService`` (its progress, its backup named by the vehicle); the results and the
    errors by vehicle. A bug (not a ``GcsPlannerError``) is raised here after all threads
    end; Ctrl-C stops the gate and raises Interrupted saying what each vehicle does."""
    from gcs_planner.link.backup import backup_folder

    backup_folder(create=True)  # once, before any vehicle is touched
    gate = Gate(names, vehicle_progress)
    done: dict[str, PlanResult] = {}
    errors: dict[str, str] = {}
    bugs: list[BaseException] = []

    def run(name: str) -> None:
        # its backup: backup-sysSYSID-NAME-UTCTIME
        service = PlannerService(progress=vehicle_progress(name), backup_vehicle=name)
        try:
            done[name] = work(service, name, connections[name], gate)
        except GcsPlannerError as err:
            errors[name] = str(err)
            if not isinstance(err, NotStarted):  # kept on the ground: not a failure
                gate.fail(name)
            if name in gate.verified:  # uploaded, then kept on the ground or failed
                done[name] = gate.verified[name]
        except BaseException as err:  # a bug: raised in the caller's thread after all
            errors[name] = f"{type(err).__name__}: {err}"
            bugs.append(err)
            gate.fail(name)

    threads = [threading.Thread(target=run, args=(n,), name=f"fleet-{n}", daemon=True)
               for n in names]
    for thread in threads:
        thread.start()
    try:
        for thread in threads:
            while thread.is_alive():
                thread.join(0.2)
    except KeyboardInterrupt:
        gate.stop()
        raise Interrupted(_interrupted_note(names, gate, done, errors)) from None
    if bugs:
        raise bugs[0]
    return done, errors
