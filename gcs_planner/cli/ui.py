"""The CLI's one pair of consoles, progress bars and small argparse validators."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from gcs_planner.app.choices import MAX_AGENTS
from gcs_planner.app.serialize import to_text
from gcs_planner.cli.args import (
    METRES,
    PROBABILITY,
    SECONDS,
    SPEEDUP,
    add_executor_options,
    float_in,
    int_at_least,
)
from gcs_planner.progress import ProgressEvent, ProgressFn

if TYPE_CHECKING:  # rich loads with the first console: the parser is built without it
    from rich.console import Console

    from gcs_planner.app import Mission

__all__ = ["Ui", "int_at_least", "float_in", "SECONDS", "SPEEDUP", "PROBABILITY", "METRES",
           "MAX_AGENTS", "stage_progress", "STAGE_LABELS", "items_text",
           "mission_count_text", "add_executor_options", "progress_columns", "event_info",
           "PlainProgress", "PLAIN_INTERVAL_S"]


class Ui:
    """Results go to stdout (``out``); progress, warnings and errors to stderr (``err``).

    Progress is drawn as rich bars on a terminal; when stderr is not one (a log file, a
    service manager's journal, a CI job) it is written as plain lines (``PlainProgress``),
    as a bar's redraws would fill the log with escape codes.
    """

    def __init__(self, *, quiet: bool = False, out: Console | None = None,
                 err: Console | None = None, clock: Callable[[], float] = time.monotonic
                 ) -> None:
        from rich.console import Console

        self.quiet = quiet
        self.out = out if out is not None else Console(highlight=False)
        self.err = err if err is not None else Console(stderr=True, highlight=False)
        self.clock = clock

    @property
    def plain(self) -> bool:
        """Progress as plain lines: nobody watches stderr as a terminal."""
        return not self.err.is_terminal

    def error(self, message: str) -> None:
        from rich.markup import escape

        self.err.print(f"[bold red]error:[/] {escape(message)}", markup=True, highlight=False,
                       soft_wrap=True)

    def print_json(self, data: Any) -> None:
        """One JSON document on stdout for scripts; NaN and infinities (no ground data, an
        unbounded value) become null, as JSON has no such numbers."""
        self.out.print_json(to_text(data))

    def warn(self, message: str) -> None:
        """Warnings are shown even with ``--quiet`` (it silences progress, not safety)."""
        from rich.markup import escape

        self.err.print(f"[yellow]warning:[/] {escape(message)}", soft_wrap=True)

    @contextmanager
    def progress(self, description: str, total: int) -> Iterator[ProgressFn]:
        """A rich progress bar on stderr, handed to the library as a progress callback."""
        if self.quiet:
            yield lambda event: None
            return
        if self.plain:
            lines = PlainProgress(self, labels={})
            try:
                yield lambda event: lines.update(ProgressEvent(
                    description, event.done, event.total, best_cost=event.best_cost))
            finally:
                lines.close()
            return
        from rich.progress import Progress, TimeRemainingColumn

        with Progress(*progress_columns("{task.description}"), TimeRemainingColumn(),
                      console=self.err, transient=True) as bar:
            task = bar.add_task(description, total=total, info="")

            def update(event: ProgressEvent) -> None:
                info = "" if event.best_cost is None else f"best {event.best_cost:.2f}"
                bar.update(task, completed=event.done, total=event.total, info=info)

            yield update


def progress_columns(description: str) -> tuple[Any, ...]:
    """The columns every progress bar shows: what, bar, done/total, best cost or item, time."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    return (TextColumn(description), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[info]}"), TimeElapsedColumn())


STAGE_LABELS = {"optimize": "Planning", "refine": "Polishing", "report": "Checking terrain",
                "backup": "Backing up", "upload": "Uploading", "verify": "Verifying",
                "restore": "Restoring", "restore check": "Checking restore",
                "download": "Downloading", "fly": "Flying", "arm": "Arming",
                "ready": "Locating", "gate": "Ready", "hold": "Holding"}


@contextmanager
def stage_progress(ui: Ui) -> Iterator[ProgressFn]:
    """One progress bar per stage of a pipeline, each added when its first event arrives."""
    if ui.quiet:
        yield lambda event: None
        return
    if ui.plain:
        lines = PlainProgress(ui)
        try:
            yield lines.update
        finally:
            lines.close()
        return
    from rich.progress import Progress

    with Progress(*progress_columns("{task.description:<17}"), console=ui.err) as bar:
        tasks: dict[str, Any] = {}

        def update(event: ProgressEvent) -> None:
            if event.stage not in tasks:
                label = STAGE_LABELS.get(event.stage, event.stage)
                tasks[event.stage] = bar.add_task(label, total=event.total or None, info="")
            bar.update(tasks[event.stage], completed=event.done, total=event.total or None,
                       info=event_info(event))

        yield update


PLAIN_INTERVAL_S = 5.0  # a plain progress line per stage at most this often (plus the last)


class PlainProgress:
    """Progress for a log: a line per stage when it starts, then at most one every
    ``interval_s`` seconds, and its last state (when it completes, or at ``close``):
    ``Planning: 1200/3000 best 812.4``. Stages are labelled as the bars are."""

    def __init__(self, ui: Ui, *, interval_s: float = PLAIN_INTERVAL_S,
                 labels: dict[str, str] | None = None) -> None:
        self.ui = ui
        self.interval_s = interval_s
        self.labels = STAGE_LABELS if labels is None else labels
        self._said_at: dict[str, float] = {}
        self._pending: dict[str, ProgressEvent] = {}  # the latest event not yet written
        self._last: dict[str, ProgressEvent] = {}  # the last one written

    def update(self, event: ProgressEvent) -> None:
        if self._last.get(event.stage) == event:  # nothing new to say
            self._pending.pop(event.stage, None)
            return
        now = self.ui.clock()
        said = self._said_at.get(event.stage)
        done = bool(event.total) and event.done >= event.total
        if said is None or done or now - said >= self.interval_s:
            self._write(event, now)
        else:
            self._pending[event.stage] = event

    def close(self) -> None:
        """Write each stage's last state if it was held back."""
        for event in list(self._pending.values()):
            self._write(event, self.ui.clock())

    def _write(self, event: ProgressEvent, now: float) -> None:
        self._pending.pop(event.stage, None)
        self._said_at[event.stage] = now
        self._last[event.stage] = event
        label = self.labels.get(event.stage, event.stage)
        count = f"{event.done}/{event.total}" if event.total else str(event.done)
        info = event_info(event)
        self.ui.err.print(f"{label}: {count}" + (f" {info}" if info else ""), markup=False,
                          highlight=False, soft_wrap=True)


def event_info(event: ProgressEvent) -> str:
    """What a progress row says beside its bar: the best cost or the item, then the note."""
    info = ""
    if event.best_cost is not None:
        info = f"best {event.best_cost:.1f}"
    elif event.seq is not None:
        info = f"item {event.seq}"
    if event.info:
        info = f"{info}, {event.info}" if info else event.info
    return info


def items_text(count: int, home_row: bool) -> str:
    """``"26 mission items (+ home row)"``: counts never include ArduPilot's home row."""
    noun = "mission item" if count == 1 else "mission items"
    return f"{count} {noun}" + (" (+ home row)" if home_row else "")


def mission_count_text(mission: Mission) -> str:
    """``items_text`` of a mission as its firmware stores it."""
    from gcs_planner.app.vehicle import home_row

    return items_text(len(mission.items), home_row(mission))
