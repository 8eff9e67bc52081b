"""A whole flight as one machine: the start (``StartMachine``), then the watch."""

from __future__ import annotations

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.start import Started, StartMachine
from gcs_planner.link.flight.state import FlightLog, WatchOptions
from gcs_planner.link.flight.watch import FlightWatch
from gcs_planner.link.mav import GCS, Message, Peer
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressFn
from gcs_planner.terrain.dem import Terrain

__all__ = ["FlightMachine"]


class FlightMachine:
    """Starts ``items`` (the wire list, as uploaded) on ``vehicle`` and follows them to the
    end; what was heard during the start says nothing of the flight but what the vehicle
    said (its STATUSTEXTs go to the watch's record). ``heartbeat``: the vehicle's latest,
    for the airborne check; ``ready_s``: how long arming (PX4: mission mode) is retried.
    ``result()`` is the FlightLog, or raises the one error that ended the start or flight.
    """

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], options: WatchOptions,
                 *, ready_s: float, terrain: Terrain | None = None,
                 start_item: int | None = None, heartbeat: Message | None = None,
                 legacy_set_current: bool = False, progress: ProgressFn | None = None,
                 me: Peer = GCS) -> None:
        self.starting = StartMachine(vehicle, items, ready_s=ready_s, start_item=start_item,
                                     heartbeat=heartbeat, legacy_set_current=legacy_set_current,
                                     progress=progress, me=me)
        self.watch = FlightWatch(vehicle, items, options, terrain=terrain, start_item=start_item,
                                 me=me, legacy_set_current=legacy_set_current,
                                 progress=progress)

    @property
    def error(self) -> OperationError | None:
        return self.starting.error or self.watch.error

    @property
    def done(self) -> bool:
        return self.starting.error is not None or self.watch.done

    @property
    def started(self) -> Started | None:
        """What the start found, once it is over (None before, or when it failed)."""
        s = self.starting
        return s.result() if s.done and s.error is None else None

    def result(self) -> FlightLog:
        self.starting.result()
        return self.watch.result()

    def start(self, now: float) -> list[Message]:
        return self.starting.start(now) + self._watch_from(now)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if not self.starting.done:
            return self.starting.on_message(msg, now) + self._watch_from(now)
        return self.watch.on_message(msg, now)

    def on_tick(self, now: float) -> list[Message]:
        if not self.starting.done:
            return self.starting.on_tick(now) + self._watch_from(now)
        return self.watch.on_tick(now)

    def _watch_from(self, now: float) -> list[Message]:
        """The watch begins as the start ends, knowing whether the vehicle was airborne."""
        started = self.started
        if started is None:
            return []
        self.watch.airborne = started.airborne
        self.watch.texts.extend(started.texts)
        return self.watch.start(now)
