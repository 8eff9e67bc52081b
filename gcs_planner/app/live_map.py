"""``fly --map`` and ``status --map``: the map page served on 127.0.0.1 with the vehicle's
position, heading, altitude (AMSL and above our DEM), mode, armed and the mission item in
flight (``mapview.live``), and the telemetry tap both it and ``fly --track`` read.

The tap (``FlightTap``) subscribes to the link's one receive loop: that loop only puts each
message into a queue; a thread of the tap's own records it (``FlightRecord``, as the flight
watch does, AGL over our DEM) and publishes the newest state into a ``LatestState``, so
neither the page nor the recording can slow or block the flight.
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import threading
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

from gcs_planner.errors import InputError
from gcs_planner.mapview.live import LatestState

if TYPE_CHECKING:
    from gcs_planner.app.result import PlanResult
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.link import Vehicle, VehicleLink
    from gcs_planner.link.flight.record import FlightRecord
    from gcs_planner.link.mav import Message
    from gcs_planner.mapview.live import LiveServer
    from gcs_planner.mission.items import MissionItem
    from gcs_planner.terrain.dem import Terrain

__all__ = ["FlightTap", "LatestState", "check_map_options", "fly_page", "status_page",
           "live_server", "serve_status_map", "TAP_MESSAGES"]

TAP_MESSAGES = ("HEARTBEAT", "GLOBAL_POSITION_INT", "MISSION_CURRENT", "MISSION_ITEM_REACHED",
                "STATUSTEXT", "EXTENDED_SYS_STATE")
logger = logging.getLogger(__name__)
_LOOPBACKS = ("127.0.0.1", "localhost", "::1")
_UNKNOWN_HEADING = 65535  # GLOBAL_POSITION_INT.hdg when the vehicle does not say


def check_map_options(host: str | None, port: int | None,
                      warn: Callable[[str], None] | None = None) -> tuple[str, int]:
    """The address to listen on: 127.0.0.1 unless ``host`` names another (then ``warn``
    says who can see the page), a free port unless ``port``; InputError for a bad port."""
    from gcs_planner.mapview.live import LOOPBACK

    if port is not None and not 0 <= port <= 65535:
        raise InputError(f"a port is 0..65535, got {port}", field="--map-port")
    host = host or LOOPBACK
    if host not in _LOOPBACKS and warn is not None:
        warn(f"--map-host {host}: the live map is served beyond this computer; anyone who "
             "reaches it sees where the vehicle is")
    return host, port or 0


def _heading(msg: Message) -> float | None:
    """Degrees from north: the vehicle's own, else the direction it moves (None: still)."""
    if msg.hdg != _UNKNOWN_HEADING:
        return msg.hdg / 100.0
    vn, ve = msg.vx / 100.0, msg.vy / 100.0
    if math.hypot(vn, ve) < 0.5:
        return None
    return math.degrees(math.atan2(ve, vn)) % 360.0


def _num(value: float, digits: int) -> float | None:
    return round(value, digits) if math.isfinite(value) else None


class FlightTap:
    """Follows one vehicle's telemetry beside whatever runs on its link: ``record`` (a
    ``FlightRecord`` over ``terrain`` of ``items``, the wire list; None: the mission
    uploaded to the vehicle is not known) and, with ``state``, the newest state published
    for the live map. ``attach(link)`` starts it, ``close()`` stops it (idempotent)."""

    def __init__(self, *, mission_items: Callable[[Vehicle], tuple[MissionItem, ...]] | None
                 = None, terrain: Terrain | None = None, state: LatestState | None = None
                 ) -> None:
        self._items, self.terrain, self.state = mission_items, terrain, state
        self.record: FlightRecord | None = None
        self._stack = contextlib.ExitStack()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._heard_at: float | None = None  # the link's clock at the last HEARTBEAT
        self._attached_at = 0.0
        self._live: dict[str, Any] = {"lat": None, "lon": None, "alt_amsl": None, "agl": None,
                                      "heading": None, "t": None, "mode": None, "armed": False,
                                      "item": None, "reached": None, "n": 0}

    @property
    def attached(self) -> bool:
        return self.record is not None

    def silent_s(self, now: float) -> float:
        """Seconds without a HEARTBEAT from the vehicle (since ``attach`` before the
        first)."""
        heard = self._heard_at
        return now - (self._attached_at if heard is None else heard)

    def attach(self, link: VehicleLink) -> None:
        """Subscribe to ``link`` and follow its vehicle until ``close``."""
        from gcs_planner.link.flight.record import FlightRecord

        if self.record is not None:
            return
        vehicle = link.require_vehicle()
        items = self._items(vehicle) if self._items is not None else ()
        self.record = FlightRecord(vehicle, items, terrain=self.terrain)
        self._attached_at = link.clock()
        inbox = self._stack.enter_context(link.subscribe(*TAP_MESSAGES))
        last = link.heartbeats.get(vehicle.peer)
        if last is not None:
            inbox.put(last)
        self._thread = threading.Thread(target=self._follow, args=(link, vehicle, inbox),
                                        name="flight-tap", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop following; the record is complete and the live state closed."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._stack.close()
        if self.state is not None:
            self.state.close()

    def __enter__(self) -> FlightTap:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _follow(self, link: VehicleLink, vehicle: Vehicle, inbox: queue.Queue[Message]
                ) -> None:
        from gcs_planner.link.mav import is_from

        while not self._stop.is_set():
            try:
                msg = inbox.get(timeout=0.1)
            except queue.Empty:
                continue
            if not is_from(msg, vehicle.peer):
                continue
            try:
                self._note(link, vehicle, msg)
            except Exception:  # noqa: BLE001 - the tap's top-level guard
                # one odd message must not stop the tap: its queue would grow for the
                # rest of the flight and the track would end there
                logger.debug("telemetry tap: %s not followed", msg.get_type(), exc_info=True)

    def _note(self, link: VehicleLink, vehicle: Vehicle, msg: Message) -> None:
        assert self.record is not None
        now = link.clock()
        self.record.note(msg, now)
        if msg.get_type() == "HEARTBEAT":
            self._heard_at = now
        if self.state is not None and self._update(vehicle, msg):
            self.state.publish(dict(self._live))

    def _update(self, vehicle: Vehicle, msg: Message) -> bool:
        """The live state after ``msg``; False when it changed nothing shown."""
        from gcs_planner.link.flight.modes import armed, mode_name

        live, kind = self._live, msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            assert self.record is not None
            p = self.record.positions[-1]
            live.update(lat=round(p.lat_deg, 7), lon=round(p.lon_deg, 7),
                        alt_amsl=_num(p.alt_amsl_m, 2), agl=_num(p.agl_m, 2),
                        heading=_heading(msg), t=round(p.t_s, 2))
        elif kind == "HEARTBEAT":
            live.update(mode=mode_name(vehicle, msg), armed=armed(msg))
        elif kind == "MISSION_CURRENT":
            live["item"] = int(msg.seq)
        elif kind == "MISSION_ITEM_REACHED":
            live["reached"] = int(msg.seq)
        else:
            return False
        live["n"] += 1
        return True


def _page(view: Any) -> str:
    from gcs_planner.mapview import page_html
    from gcs_planner.mapview.live import live_extra

    return page_html(view, extras=(live_extra(),))


def fly_page(result: PlanResult) -> str:
    """The plan's page with the live layer: what ``fly --map`` serves."""
    from gcs_planner.app.map import plan_view

    return _page(plan_view(result))


def status_page(title: str, terrain: Terrain | None = None, dem_name: str = "") -> str:
    """A page with no mission, only the live vehicle (``status --map``), over ``terrain``'s
    hillshade when the vehicle is on it."""
    from gcs_planner.mapview import MapView
    from gcs_planner.mission.legs import ClearanceLimit, judge
    from gcs_planner.mission.model import Mission

    view = MapView(title, Mission(()), judge((), ClearanceLimit(0.0)), terrain, dem_name)
    return _page(view)


@contextlib.contextmanager
def live_server(page: str, state: LatestState, *, host: str | None = None,
                port: int | None = None, warn: Callable[[str], None] | None = None,
                on_url: Callable[[str], None] | None = None) -> Iterator[LiveServer]:
    """Serve ``page`` and ``state`` (``check_map_options``) until the block ends; ``on_url``
    hears the address once it listens."""
    from gcs_planner.mapview.live import LiveServer

    host, port = check_map_options(host, port, warn)
    with LiveServer(page, state, host=host, port=port) as server:
        if on_url is not None:
            on_url(server.url)
        yield server


def serve_status_map(connection: Connection, *, terrain: Terrain | None = None,
                     dem_name: str = "", host: str | None = None, port: int | None = None,
                     warn: Callable[[str], None] | None = None,
                     on_url: Callable[[str], None] | None = None,
                     on_vehicle: Callable[[Vehicle], None] | None = None,
                     until: Callable[[], bool] | None = None, hz: float = 4.0) -> None:
    """``status --map``: the vehicle live on a page until Ctrl-C (or ``until()`` says so);
    its position, altitude, mode and item streamed at ``hz``. The port is taken before
    the link opens, so a taken one costs nothing. Raises OperationError when the vehicle
    has been silent for 5 s."""
    from gcs_planner.app.vehicle import open_vehicle
    from gcs_planner.errors import OperationError
    from gcs_planner.link.telemetry import request_streams

    state = LatestState()
    page = status_page(f"live vehicle ({connection.url})", terrain, dem_name)
    with live_server(page, state, host=host, port=port, warn=warn, on_url=on_url), \
            open_vehicle(connection, on_vehicle=on_vehicle) as link, \
            FlightTap(terrain=terrain, state=state) as tap:
        tap.attach(link)
        request_streams(link, hz=hz)
        with contextlib.suppress(KeyboardInterrupt):
            while until is None or not until():
                time.sleep(0.2)
                link.check_alive()
                if tap.silent_s(link.clock()) > 5.0:
                    raise OperationError("no HEARTBEAT from the vehicle for 5 s",
                                         stage="status", result="LINK_LOST")
