"""Run a ``SimVehicle`` on one or more real MAVLink connections (ports, like SITL's SERIAL0..2),
behind the fault shim, in one thread.

Every message the vehicle sends goes out on every port; what comes in on one port is routed
as ArduPilot routes it (``routing.Router``): a ground station's HEARTBEAT, broadcasts and
messages for other systems are forwarded, unchanged, to the other ports. With a signing key
(``SimConfig.signing_key``, or one a SETUP_SIGNING gives) the ``signing_gate`` drops what is
not signed with it, except on the ports marked ``usb``, and signs what the vehicle sends.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Collection, Sequence
from typing import Any

import numpy as np

from gcs_planner.errors import OperationError
from gcs_planner.link.faults import FaultConfig, FaultShim
from gcs_planner.link.mav import Message
from gcs_planner.link.ports import open_connection
from gcs_planner.link.sim.routing import Router
from gcs_planner.link.sim.signing_gate import SigningGate
from gcs_planner.link.sim.vehicle import SimVehicle

__all__ = ["SimServer"]

logger = logging.getLogger(__name__)


class SimServer:
    """Serve ``vehicle`` on ``connection`` (e.g. ``udpin:127.0.0.1:14550``), or on each of
    several connections (a sequence: one port per ground station).

    Faults apply to both directions, each with its own generator spawned from ``seed``.
    ``usb``: the indexes of the ports that count as USB for signing (ArduPilot's channel 0,
    SITL's SERIAL0; None: the vehicle's ``usb_ports``, the first port by default);
    ``signing`` (the ``SigningGate``) holds the counts.
    Use as a context manager; ``stop()`` joins the thread and closes the sockets.
    """

    def __init__(self, vehicle: SimVehicle, connection: str | Sequence[str], *,
                 faults: FaultConfig | None = None, seed: int = 0, tick_s: float = 0.002,
                 clock: Callable[[], float] = time.monotonic,
                 usb: Collection[int] | None = None) -> None:
        self.vehicle = vehicle
        self.connections = (connection,) if isinstance(connection, str) else tuple(connection)
        if not self.connections:
            raise ValueError("SimServer needs at least one connection")
        self.connection = self.connections[0]
        c = vehicle.config
        usb = c.usb_ports if usb is None else usb
        if any(not 0 <= p < len(self.connections) for p in usb):
            raise ValueError(f"usb ports must be indexes of the {len(self.connections)} "
                             f"connections, got {sorted(usb)}")
        self.signing = SigningGate(c.signing_key, usb=usb,
                                   gps_time=time.time if c.gps_fix == "3d" else None)
        config = faults if faults is not None else FaultConfig()
        up, down = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        # in: (port, message); out: (port, forwarded message) or (None, the vehicle's own)
        self.ingress: FaultShim[tuple[int, Message]] = FaultShim(config, rng=up)
        self.egress: FaultShim[tuple[int | None, Message]] = FaultShim(config, rng=down)
        self.router = Router(vehicle.me)
        self.tick_s, self.clock = tick_s, clock
        self.lock = threading.Lock()  # held while the vehicle runs; take it to inspect
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._conns: list[Any] = []
        self._failure: Exception | None = None

    def start(self) -> SimServer:
        """Open every connection and start serving; raises InputError if one cannot open
        (those already open are closed again)."""
        c = self.vehicle.config
        try:
            for connection in self.connections:
                self._conns.append(open_connection(connection, field="listen",
                                                   source_system=c.system,
                                                   source_component=c.component))
        except BaseException:
            self._close()
            raise
        self._thread = threading.Thread(target=self._run, name="sim-vehicle", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Join the thread and close the sockets; OperationError if the thread had died."""
        self._shutdown()
        self.check_alive()

    def _shutdown(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        self._close()

    def _close(self) -> None:
        for conn in self._conns:
            conn.close()
        self._conns = []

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
        conns = self._conns
        while not self._stop.is_set():
            now = self.clock()
            busy = False
            for port, conn in enumerate(conns):
                busy = self._receive(conn, port, now) or busy
            with self.lock:
                out: list[tuple[int | None, Message]] = []
                for source, msg in self.ingress.pop_due(now):
                    if not self.signing.accept(msg, source):
                        continue
                    local, forward = self.router.route(msg, source)
                    out += [(p, msg) for p in forward]
                    if local:
                        out += [(None, m) for m in self._local(msg, source, now)]
                out += [(None, m) for m in self.vehicle.on_tick(now)]
            for packet in out:
                self.egress.push(packet, now)
            for target, reply in self.egress.pop_due(now):
                self._send(conns, target, reply)
            if busy:
                continue
            if len(conns) == 1:
                conns[0].select(self.tick_s)
            else:  # pymavlink waits on one socket only
                time.sleep(self.tick_s)

    def _local(self, msg: Message, port: int, now: float) -> list[Message]:
        if msg.get_type() == "SETUP_SIGNING":
            return self.signing.setup(msg, port, armed=self.vehicle.armed)
        return self.vehicle.on_message(msg, now)

    def _send(self, conns: list[Any], port: int | None, msg: Message) -> None:
        """The vehicle's own messages to every port (signed while signing is on); a
        forwarded one, unchanged (its sender's ids, sequence and signature), to ``port``."""
        for conn in conns if port is None else [conns[port]]:
            try:
                if port is None:
                    self.signing.send(conn, msg)
                else:
                    conn.write(msg.get_msgbuf())
            except OSError as err:
                logger.debug("send failed: %s", err)

    def _receive(self, conn: Any, port: int, now: float) -> bool:
        got = False
        for _ in range(64):
            try:
                msg = conn.recv_msg()
            except OSError as err:
                logger.debug("receive failed: %s", err)
                return got
            if msg is None:
                return got
            if msg.get_type() != "BAD_DATA":
                self.ingress.push((port, msg), now)
                got = True
        return got
