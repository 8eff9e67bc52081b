"""One exception family for the whole project; the CLI maps it to exit codes."""

from __future__ import annotations

import os

__all__ = ["GcsPlannerError", "InputError", "OperationError", "Interrupted"]


class GcsPlannerError(Exception):
    """Base of every error gcs-planner raises on purpose."""


class InputError(GcsPlannerError):
    """Bad input from the user: a file, a line of it, a field or an option (exit code 2).

    ``str(err)`` is one full line naming where the problem is, e.g.
    ``missions/a.waypoints:3: field 'command': not an integer: 'x'``.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | os.PathLike[str] | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        super().__init__(self._format())

    def _format(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path if self.line is None else f"{self.path}:{self.line}"
            where += ": "
        what = f"field '{self.field}': " if self.field is not None else ""
        return f"{where}{what}{self.message}"


class OperationError(GcsPlannerError):
    """An operation that failed although its input was valid (exit code 1).

    Carries the mission item ``seq``, the ``MAV_MISSION_RESULT`` name and the ``stage``
    (e.g. ``"upload"``) where they apply.
    """

    def __init__(
        self,
        message: str,
        *,
        stage: str | None = None,
        seq: int | None = None,
        result: str | None = None,
    ) -> None:
        self.message = message
        self.stage = stage
        self.seq = seq
        self.result = result
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [self.stage] if self.stage else []
        if self.seq is not None:
            parts.append(f"item {self.seq}")
        if self.result:
            parts.append(self.result)
        prefix = " ".join(parts)
        return f"{prefix}: {self.message}" if prefix else self.message


class Interrupted(GcsPlannerError):
    """Ctrl-C stopped an operation; the message says what state things were left in (exit 130).

    Raised in place of ``KeyboardInterrupt`` by code that knows the state, e.g.
    ``interrupted during upload: the vehicle keeps its previous mission (restored, verified)``.
    """
