"""Run a ``SimVehicle`` on a real MAVLink connection, behind the fault shim, in one thread."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import numpy as np

from gcs_planner.errors import OperationError
from gcs_planner.link.faults import FaultConfig, FaultShim
from gcs_planner.link.mav import Message
from gcs_planner.link.ports import open_connection
from gcs_planner.link.sim.vehicle import SimVehicle

__all__ = ["SimServer"]

logger = logging.getLogger(__name__)


class SimServer:
    """Serve ``vehicle`` on ``connection`` (e.g. ``udpin:127.0.0.1:14550``).

    Faults apply to both directions, each with its own generator spawned from ``seed``.
    Use as a context manager; ``stop()`` joins the thread and closes the socket.
    """

    def __init__(self, vehicle: SimVehicle, connection: str, *,
                 faults: FaultConfig | None = None, seed: int = 0, tick_s: float = 0.002,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.vehicle = vehicle
        self.connection = connection
        config = faults if faults is not None else FaultConfig()
        up, down = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        self.ingress: FaultShim[Message] = FaultShim(config, rng=up)
        self.egress: FaultShim[Message] = FaultShim(config, rng=down)
        self.tick_s, self.clock = tick_s, clock
        self.lock = threading.Lock()  # held while the vehicle runs; take it to inspect
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._conn = None
        self._failure: Exception | None = None

    def start(self) -> SimServer:
        """Open the connection and start serving; raises InputError if it cannot open."""
        c = self.vehicle.config
        self._conn = open_connection(self.connection, field="listen", source_system=c.system,
                                     source_component=c.component)
        self._thread = threading.Thread(target=self._run, name="sim-vehicle", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Join the thread and close the socket; OperationError if the thread had died."""
        self._shutdown()
        self.check_alive()

    def _shutdown(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self) -> SimServer:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        self._shutdown()
        if exc_type is None:  # don't hide the error already on its way out
            self.check_alive()

    def check_alive(self) -> None:
        """Raise OperationError naming the cause if the server thread died."""
        err = self._failure
        if err is not None:
            raise OperationError(f"the simulated vehicle stopped: {type(err).__name__}: "
                                 f"{err}", stage="sim") from err

    def serve_forever(self) -> None:
        """Block until ``stop()`` from another thread or Ctrl-C.

        Raises OperationError (naming the cause) as soon as the server thread dies.
        """
        while not self._stop.wait(0.2):
            self.check_alive()
        self.check_alive()

    def _run(self) -> None:
        try:
            self._serve()
        except Exception as err:
            # Top-level guard of the server thread: nothing above it can catch this, so it is
            # recorded for serve_forever()/stop() to re-raise instead of the sim going silent.
            logger.debug("simulated vehicle died", exc_info=True)
            self._failure = err
            self._stop.set()

    def _serve(self) -> None:
        conn = self._conn
        assert conn is not None
        while not self._stop.is_set():
            now = self.clock()
            busy = self._receive(conn, now)
            with self.lock:
                out: list[Message] = []
                for msg in self.ingress.pop_due(now):
                    out += self.vehicle.on_message(msg, now)
                out += self.vehicle.on_tick(now)
            for msg in out:
                self.egress.push(msg, now)
            for msg in self.egress.pop_due(now):
                try:
                    conn.mav.send(msg)
                except OSError as err:
                    logger.debug("send failed: %s", err)
            if not busy:
                conn.select(self.tick_s)

    def _receive(self, conn: object, now: float) -> bool:
        got = False
        for _ in range(64):
            try:
                msg = conn.recv_msg()  # type: ignore[attr-defined]
            except OSError as err:
                logger.debug("receive failed: %s", err)
                return got
            if msg is None:
                return got
            if msg.get_type() != "BAD_DATA":
                self.ingress.push(msg, now)
                got = True
        return got
