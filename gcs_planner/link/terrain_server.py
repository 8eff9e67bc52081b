"""Serve our DEM to the vehicle over the MAVLink terrain protocol, in the background of a link.

ArduPilot fills its terrain database from the ground station: it sends TERRAIN_REQUEST (a grid
block's SW corner, its spacing, a 56-bit mask of the 4x4 blocks still missing) every 2 s
while anything is missing and expects one TERRAIN_DATA per bit. ArduPilot SITL also makes its
simulated ground follow that database (``SIM_Aircraft::ground_height_difference``), so what we
serve is the ground it flies over. ``TerrainServer`` is the protocol as a state machine (no
socket, no clock); ``serve_terrain`` runs one on a ``VehicleLink`` in a thread.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.mav import Message, Peer, is_from, mavlink
from gcs_planner.terrain.ardupilot_grid import Block, block_heights, request_blocks
from gcs_planner.terrain.dem import HeightSource

__all__ = ["TerrainStats", "TerrainServer", "TerrainServing", "serve_terrain",
           "BLOCKS_PER_S", "unavailable_warning"]

BLOCKS_PER_S = 40.0
"""TERRAIN_DATA per second: 40 x 55 bytes is about 40 % of a 57600-baud telemetry radio, and
a whole 56-block grid (2.8 x 3.2 km at 100 m) in 1.4 s, inside the vehicle's 2 s re-ask."""
_BURST = 8  # at most this many blocks in one tick after a pause
_ASK_EVERY_S = 5.0  # re-ask for the terrain stream until the vehicle's first terrain message
_ASK_TRIES = 6
_TICK_S = 0.02

_GridKey = tuple[int, int, int]  # lat_e7, lon_e7, spacing_m of a grid block


@dataclass(frozen=True, slots=True)
class TerrainStats:
    """What a server did: TERRAIN_REQUESTs heard, TERRAIN_DATA sent (re-sends included),
    distinct blocks sent, distinct blocks not sent (a post void or off our DEM), blocks
    queued to send, and the vehicle's last TERRAIN_REPORT pending/loaded counts (None: no
    report heard)."""

    requests: int = 0
    sent: int = 0
    blocks: int = 0
    unavailable: int = 0
    queued: int = 0
    pending: int | None = None
    loaded: int | None = None


def unavailable_warning(count: int) -> str:
    """The one line the operator gets about blocks we cannot serve."""
    return (f"terrain: {count} block(s) of 4x4 posts the vehicle asked for touch a void or "
            "lie outside our DEM and were not sent; the vehicle has no terrain there")


class TerrainServer:
    """The ground station's side of the terrain protocol for one vehicle.

    ``on_message`` queues the bits a TERRAIN_REQUEST asks for (merged per grid block: a
    repeated request re-queues what was lost, never duplicates what is queued) and records
    TERRAIN_REPORT; ``on_tick`` sends queued blocks, the latest-asked grid first (the vehicle
    asks for the one it is over first), at most ``blocks_per_s`` on average. ``start`` asks
    for the terrain stream (EXTRA3, which carries TERRAIN_REQUEST/REPORT on ArduPilot; it
    sends none on a link that has not asked) and re-asks until the vehicle's first terrain
    message. Blocks we cannot serve are remembered, never re-computed, and ``warn`` hears
    of them once.
    """

    def __init__(self, terrain: HeightSource, vehicle: Peer, *,
                 blocks_per_s: float = BLOCKS_PER_S,
                 warn: Callable[[str], None] | None = None) -> None:
        if not blocks_per_s > 0:
            raise ValueError(f"blocks_per_s must be > 0, got {blocks_per_s}")
        self.terrain, self.vehicle = terrain, vehicle
        self.blocks_per_s, self.warn = blocks_per_s, warn
        self._queue: dict[_GridKey, int] = {}  # insertion order = ask order, latest last
        self._heights: dict[Block, np.ndarray | None] = {}
        self._sent: set[Block] = set()
        self._allowance = float(_BURST)
        self._last_tick: float | None = None
        self._heard = False
        self._asks, self._ask_at = 0, 0.0
        self._stats = TerrainStats()
        self._warned = False

    @property
    def stats(self) -> TerrainStats:
        queued = sum(bin(mask).count("1") for mask in self._queue.values())
        return dataclasses.replace(self._stats, queued=queued)

    def start(self, now: float) -> list[Message]:
        self._asks, self._ask_at = 1, now + _ASK_EVERY_S
        return [self._stream_request()]

    def _stream_request(self) -> Message:
        return mavlink.MAVLink_request_data_stream_message(
            self.vehicle.system, self.vehicle.component, mavlink.MAV_DATA_STREAM_EXTRA3, 1, 1)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind not in ("TERRAIN_REQUEST", "TERRAIN_REPORT") or not is_from(msg, self.vehicle):
            return []
        self._heard = True
        if kind == "TERRAIN_REPORT":
            self._count(pending=int(msg.pending), loaded=int(msg.loaded))
            return []
        self._count(requests=self._stats.requests + 1)
        key = (int(msg.lat), int(msg.lon), int(msg.grid_spacing))
        if not 0 < key[2] <= 65535:
            return []
        wanted = self._queue.pop(key, 0)
        for block in request_blocks(*key, int(msg.mask)):
            if self._block_heights(block) is not None:
                wanted |= 1 << block.bit
        if wanted:
            self._queue[key] = wanted  # re-inserted last: served first
        return []

    def on_tick(self, now: float) -> list[Message]:
        out: list[Message] = []
        if not self._heard and self._asks and self._asks < _ASK_TRIES and now >= self._ask_at:
            self._asks, self._ask_at = self._asks + 1, now + _ASK_EVERY_S
            out.append(self._stream_request())
        if self._last_tick is not None:
            self._allowance = min(float(_BURST), self._allowance
                                  + (now - self._last_tick) * self.blocks_per_s)
        self._last_tick = now
        while self._allowance >= 1.0 and self._queue:
            out.append(self._next_block())
            self._allowance -= 1.0
        return out

    def _next_block(self) -> Message:
        key = next(reversed(self._queue))
        mask = self._queue[key]
        bit = (mask & -mask).bit_length() - 1
        if mask & ~(1 << bit):
            self._queue[key] = mask & ~(1 << bit)
        else:
            del self._queue[key]
        block = Block(*key, bit)
        heights = self._heights[block]
        assert heights is not None  # only servable bits are queued
        self._sent.add(block)
        self._count(sent=self._stats.sent + 1, blocks=len(self._sent))
        return mavlink.MAVLink_terrain_data_message(block.lat_e7, block.lon_e7, block.spacing_m,
                                                    block.bit, [int(h) for h in heights])

    def _block_heights(self, block: Block) -> np.ndarray | None:
        """Heights of ``block``, computed once; the first unavailable block is reported."""
        if block in self._heights:
            return self._heights[block]
        heights = block_heights(self.terrain, block)
        self._heights[block] = heights
        if heights is None:
            self._count(unavailable=self._stats.unavailable + 1)
            if not self._warned and self.warn is not None:
                self._warned = True
                self.warn(unavailable_warning(self._stats.unavailable))
        return heights

    def _count(self, **changes: int) -> None:
        self._stats = dataclasses.replace(self._stats, **changes)


class TerrainServing:
    """A ``TerrainServer`` running in a thread on a link; ``stats()`` may be read any time."""

    def __init__(self, link: VehicleLink, server: TerrainServer,
                 inbox: queue.Queue[Message]) -> None:
        self.link, self.server, self._inbox = link, server, inbox
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="terrain-server", daemon=True)

    def stats(self) -> TerrainStats:
        with self._lock:
            return self.server.stats

    def _run(self) -> None:
        with self._lock:
            out = self.server.start(self.link.clock())
        while True:
            for msg in out:
                self.link.send(msg)
            if self._stop.is_set():
                return
            try:
                msg = self._inbox.get(timeout=_TICK_S)
            except queue.Empty:
                msg = None
            with self._lock:
                now = self.link.clock()
                out = [] if msg is None else self.server.on_message(msg, now)
                out += self.server.on_tick(now)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


@contextmanager
def serve_terrain(link: VehicleLink, terrain: HeightSource, *,
                  blocks_per_s: float = BLOCKS_PER_S,
                  warn: Callable[[str], None] | None = None) -> Iterator[TerrainServing]:
    """Serve ``terrain`` to the link's vehicle (``wait_vehicle`` first) until the block ends.

    Runs beside whatever else uses the link (uploads, a flight): it only reads its own
    subscription and only sends REQUEST_DATA_STREAM and TERRAIN_DATA. ``warn`` hears once,
    from the server's thread, that blocks could not be served.
    """
    vehicle = link.require_vehicle()
    server = TerrainServer(terrain, vehicle.peer, blocks_per_s=blocks_per_s, warn=warn)
    with link.subscribe("TERRAIN_REQUEST", "TERRAIN_REPORT") as inbox:
        serving = TerrainServing(link, server, inbox)
        serving.start()
        try:
            yield serving
        finally:
            serving.stop()
