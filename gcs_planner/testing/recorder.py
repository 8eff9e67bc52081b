"""Record a flight on a second connection to the vehicle (SITL's SERIAL1, the simulator's
monitor port): an account of what it flew that is independent of the link under test."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from typing import Any, TypeVar

from gcs_planner.link.mav import mavlink, mavutil
from gcs_planner.testing.track import FlownTrack, ItemReached, TrackEvent, TrackPoint

__all__ = ["RECORDER_SYSTEM", "TrackRecorder", "recording", "wait_reached"]

RECORDER_SYSTEM = 245
"""The recorder's own MAVLink system id: a ground-station id that no test's link uses."""

_HEARTBEAT_S = 1.0
R = TypeVar("R", bound="TrackRecorder")


class TrackRecorder(threading.Thread):
    """GLOBAL_POSITION_INT and MISSION_ITEM_REACHED heard on ``connection``, in order.

    It announces itself with a GCS HEARTBEAT every second (a UDP vehicle port learns where
    to send from it) and asks the first vehicle it hears for positions at ``rate_hz``.
    Subclasses (a benchmark's) extend ``on_message`` and keep ``record`` for the track.
    """

    def __init__(self, connection: str, *, rate_hz: int = 5,
                 source_system: int = RECORDER_SYSTEM) -> None:
        super().__init__(daemon=True, name=f"track-recorder {connection}")
        self.conn: Any = mavutil.mavlink_connection(connection, source_system=source_system,
                                                    source_component=190)
        self.rate_hz = rate_hz
        self.stop = threading.Event()
        self.vehicle: tuple[int, int] | None = None
        self._events: list[TrackEvent] = []
        self._lock = threading.Lock()

    def run(self) -> None:
        beat_at = -1e9
        try:
            while not self.stop.is_set():
                now = time.monotonic()
                if now - beat_at >= _HEARTBEAT_S:
                    beat_at = now
                    self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS,
                                                 mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                 mavlink.MAV_STATE_ACTIVE)
                msg = self.conn.recv_match(blocking=True, timeout=0.2)
                if msg is not None:
                    self.on_message(msg, time.monotonic())
        finally:
            self.conn.close()

    def on_message(self, msg: Any, now: float) -> None:
        """Ask the first vehicle for positions; record its positions and items reached."""
        kind = msg.get_type()
        if (kind == "HEARTBEAT" and self.vehicle is None
                and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID):
            self.vehicle = (msg.get_srcSystem(), msg.get_srcComponent())
            self.conn.mav.request_data_stream_send(*self.vehicle,
                                                   mavlink.MAV_DATA_STREAM_POSITION,
                                                   self.rate_hz, 1)
        elif kind == "GLOBAL_POSITION_INT" and (msg.lat, msg.lon) != (0, 0):  # (0, 0): no fix
            self.record(TrackPoint(msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000, now))
        elif kind == "MISSION_ITEM_REACHED":
            self.record(ItemReached(msg.seq, now))

    def record(self, event: TrackEvent) -> None:
        with self._lock:
            self._events.append(event)

    @property
    def track(self) -> FlownTrack:
        """What has been recorded so far (a snapshot)."""
        with self._lock:
            return FlownTrack(tuple(self._events))

    def close(self) -> None:
        """Stop the thread (it closes the connection)."""
        self.stop.set()
        if self.is_alive():
            self.join(5.0)


@contextlib.contextmanager
def recording(connection: str, kind: type[R] = TrackRecorder) -> Iterator[R]:  # type: ignore[assignment]
    """A started ``kind`` (``TrackRecorder`` or a subclass) on ``connection``, stopped on
    exit."""
    recorder = kind(connection)
    recorder.start()
    try:
        yield recorder
    finally:
        recorder.close()


def wait_reached(recorder: TrackRecorder, seq: int, *, flight: threading.Thread | None = None,
                 timeout_s: float = 120.0) -> None:
    """Return once ``recorder`` has heard item ``seq`` (or a later one) reached.

    Raises
    ------
    AssertionError
        Not within ``timeout_s``, or ``flight`` (the thread flying it) ended first; the
        message says which, with what it raised when it is a ``BackgroundCall``.
    """
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and (flight is None or flight.is_alive()):
        if any(s >= seq for s in recorder.track.reached):
            return
        time.sleep(0.2)
    if any(s >= seq for s in recorder.track.reached):
        return
    why = (f"within {timeout_s:g} s" if flight is None or flight.is_alive() else
           f"before the flight ended ({getattr(flight, 'error', None)})")
    raise AssertionError(f"item {seq} not reached {why}; reached: "
                         f"{list(recorder.track.reached)}")
