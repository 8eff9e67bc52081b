"""One MAVLink connection per vehicle: one receive loop that dispatches, GCS heartbeat at 1 Hz."""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

from gcs_planner.errors import OperationError
from gcs_planner.link.control import CommandMachine
from gcs_planner.link.mav import GCS, Message, Peer, carries_signature, mavlink
from gcs_planner.link.ports import open_connection
from gcs_planner.link.signing import (
    LinkSigning,
    SigningStats,
    enable_signing,
    next_link_id,
    signing_diagnosis,
    signing_stats,
)
from gcs_planner.link.signing_keys import initial_timestamp, save_timestamp
from gcs_planner.link.transfer import Timeouts, Transfer
from gcs_planner.mission.model import Firmware
from gcs_planner.vehicles import FirmwareProfile, profile_for

__all__ = ["Vehicle", "VehicleLink", "NOT_VEHICLES", "PROBE_S", "PROBE_COMPONENT"]

logger = logging.getLogger(__name__)

# Heartbeats from these MAV_TYPEs are not vehicles (NOTES 4.3: first heartbeat may be a GCS).
NOT_VEHICLES = frozenset({mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                           mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB})
T = TypeVar("T", bound=Transfer)
# Until its first transfer (at least PROBE_S after opening) everything we send comes from
# another component of our system: ArduPilot's MAVLink routing forwards no HEARTBEAT to a
# link where it has seen the same system and component, and never forgets a route, so a
# second ground station with our ids would stay unheard there; a probe component keeps it
# audible while the pre-flight check listens (``read_state``, which ends no earlier), and a
# command the check refuses has sent nothing as us.
PROBE_S = 2.2
PROBE_COMPONENT = mavlink.MAV_COMP_ID_USER1


@dataclass(frozen=True, slots=True)
class Vehicle:
    """A vehicle found from its HEARTBEAT; ``firmware`` picks the mission profile.

    ArduPilot and PX4 get their own profiles, any other autopilot the spec's generic one;
    ``override`` (the operator's ``--firmware``) wins over what the HEARTBEAT says.
    """

    peer: Peer
    autopilot: int
    mav_type: int
    override: Firmware | None = None

    @property
    def firmware(self) -> Firmware:
        return self.override if self.override is not None else Firmware.of_autopilot(
            self.autopilot)

    @property
    def profile(self) -> FirmwareProfile:
        """Every fact of this vehicle's firmware on its airframe (``vehicles.profile_for``:
        ArduPlane for a fixed wing on ArduPilot, its modes and start sequence included)."""
        return profile_for(self.firmware, self.mav_type)

    @property
    def autopilot_name(self) -> str:
        entry = mavlink.enums["MAV_AUTOPILOT"].get(self.autopilot)
        return entry.name.removeprefix("MAV_AUTOPILOT_") if entry else str(self.autopilot)

    @property
    def note(self) -> str | None:
        """One line for the operator when the profile is not the HEARTBEAT's own autopilot."""
        heard = Firmware.of_autopilot(self.autopilot)
        if self.override is not None and self.override is not heard:
            return (f"vehicle {self.peer} says autopilot {self.autopilot} "
                    f"({self.autopilot_name}); using the {self.override.name.lower()} "
                    "profile as asked")
        if heard is Firmware.GENERIC and self.autopilot != Firmware.GENERIC:
            return (f"vehicle {self.peer} runs autopilot {self.autopilot} "
                    f"({self.autopilot_name}); using the generic MAVLink mission profile")
        return None


class VehicleLink:
    """A pymavlink connection with the only receive loop; transfers run through ``run``.

    Every received message goes to the active transfer (one at a time) and to subscribers,
    so no caller steals another's messages (NOTES 4.4). Use as a context manager.
    """

    def __init__(self, conn: Any, *, me: Peer = GCS, heartbeat_s: float = 1.0,
                 clock: Callable[[], float] = time.monotonic, probe_s: float = 0.0,
                 signing: LinkSigning | None = None) -> None:
        """``probe_s``: until a transfer starts, and at least this long after opening, send
        as ``PROBE_COMPONENT``, so a ground station already using our ids is heard; the first
        transfer waits for it to pass (``PROBE_S``). ``signing``: sign what we send and drop
        what is not signed with its key (``link.signing``), from a timestamp above the last
        run's (kept in the state folder when the link closes) and a link id of its own."""
        self.conn, self.me, self.clock = conn, me, clock
        self.signing = signing
        self.heard_signed = False  # a vehicle HEARTBEAT carried a signature
        self.answered = 0  # messages addressed to our system: the vehicle hears us
        if signing is not None:
            enable_signing(conn.mav, signing, timestamp=initial_timestamp(),
                           link_id=next_link_id())
        self.probe_s = probe_s
        self._probing = probe_s > 0
        self.heartbeat_s = heartbeat_s
        self.opened_at = clock()
        self.vehicle: Vehicle | None = None
        self.heartbeats: dict[Peer, Message] = {}
        self.legacy_set_current: set[Peer] = set()
        self._lock = threading.RLock()
        self._send_lock = threading.Lock()
        self._transfer: Transfer | None = None
        self._transfer_done = threading.Event()
        self._heard = threading.Condition(self._lock)
        self._subscribers: list[tuple[frozenset[str], queue.Queue[Message]]] = []
        self._stop = threading.Event()
        self._beat_at = -1e9
        self._failure: BaseException | None = None
        self._thread = threading.Thread(target=self._loop, name="mavlink-rx", daemon=True)
        self._thread.start()

    @classmethod
    def open(cls, connection: str, *, baud: int = 57600, me: Peer = GCS,
             heartbeat_s: float = 1.0, probe_s: float = 0.0,
             signing: LinkSigning | None = None) -> VehicleLink:
        """Open a connection string (udpin:, udpout:, udp:, tcp:, tcpin:, serial + baud),
        signed with ``signing`` when given.

        Raises InputError (one line naming ``connection``) when it cannot be opened.
        """
        conn = open_connection(connection, baud=baud, source_system=me.system,
                               source_component=me.component, retries=1)
        return cls(conn, me=me, heartbeat_s=heartbeat_s, probe_s=probe_s, signing=signing)

    def __enter__(self) -> VehicleLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the receive loop and close the connection."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)
        if self.signing is not None:
            save_timestamp(self.conn.mav.signing.timestamp)
        self.conn.close()

    def signing_stats(self) -> SigningStats:
        """What signing did to the packets received so far (verified, dropped, counted)."""
        return signing_stats(self.conn.mav)

    def signing_diagnosis(self) -> str | None:
        """One line when signing is the likely reason the vehicle answers nothing we send
        (``link.signing.signing_diagnosis``), else None: never once anything addressed
        to us arrived (the vehicle heard us then, so signing is not why it failed)."""
        with self._lock:
            if self.answered:
                return None
            heard = any(m.type not in NOT_VEHICLES for m in self.heartbeats.values())
        return signing_diagnosis(self.signing_stats(), heard_signed=self.heard_signed,
                                 heard_vehicle=heard)

    def _send_as(self, msg: Message, component: int) -> None:
        """Send ``msg`` from our system's ``component`` instead of our own component."""
        with self._send_lock:
            mav = self.conn.mav
            own, mav.srcComponent = mav.srcComponent, component
            try:
                mav.send(msg)
            except OSError as err:
                logger.debug("send failed: %s", err)
            finally:
                mav.srcComponent = own

    def send(self, msg: Message) -> None:
        if self._probing:
            self._send_as(msg, PROBE_COMPONENT)
            return
        with self._send_lock:
            try:
                self.conn.mav.send(msg)
            except OSError as err:
                logger.debug("send failed: %s", err)

    def _loop(self) -> None:
        try:
            self._receive_until_stopped()
        except Exception as err:
            # Top-level guard of the receive thread: the exception cannot propagate to any
            # caller from here, so it is recorded and every wait re-raises it (check_alive)
            # instead of timing out with a misleading message.
            logger.debug("receive loop died", exc_info=True)
            with self._lock:
                self._failure = err
                self._transfer_done.set()
                self._heard.notify_all()

    def check_alive(self) -> None:
        """Raise OperationError naming the cause if the receive loop died."""
        err = self._failure
        if err is not None:
            raise OperationError(f"the receive loop stopped: {type(err).__name__}: {err}",
                                 stage="link") from err

    def _receive_until_stopped(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.conn.recv_msg()
            except (OSError, ValueError) as err:  # a closed socket ends the loop
                logger.debug("receive failed: %s", err)
                if self._stop.wait(0.05):
                    return
                msg = None
            now = self.clock()
            if msg is not None and msg.get_type() != "BAD_DATA":
                self._dispatch(msg, now)
            self._tick(now)
            if msg is None:
                self.conn.select(0.002)

    def _dispatch(self, msg: Message, now: float) -> None:
        with self._lock:
            if msg.get_type() == "HEARTBEAT":
                self.heartbeats[Peer(msg.get_srcSystem(), msg.get_srcComponent())] = msg
                if msg.type not in NOT_VEHICLES and carries_signature(msg):
                    self.heard_signed = True
            elif getattr(msg, "target_system", None) == self.me.system:
                self.answered += 1
                self._heard.notify_all()
            out = self._transfer.on_message(msg, now) if self._transfer else []
            for types, q in self._subscribers:
                if msg.get_type() in types:
                    q.put(msg)
        self._send_all(out)

    def _tick(self, now: float) -> None:
        if now - self._beat_at >= self.heartbeat_s:
            self._beat_at = now
            beat = mavlink.MAVLink_heartbeat_message(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                mavlink.MAV_STATE_ACTIVE, 3)
            self.send(beat)
        with self._lock:
            out = self._transfer.on_tick(now) if self._transfer else []
        self._send_all(out)

    def _send_all(self, out: list[Message]) -> None:
        for msg in out:
            self.send(msg)
        with self._lock:
            if self._transfer is not None and self._transfer.done:
                self._transfer_done.set()

    def wait_vehicle(self, timeout_s: float = 5.0, *, firmware: Firmware | None = None,
                     system: int | None = None, component: int | None = None) -> Vehicle:
        """Wait for a vehicle's HEARTBEAT, and until it has booted, and target it (system and
        component explicitly); ``firmware`` overrides the profile its HEARTBEAT implies;
        ``system``/``component`` pick one vehicle on a shared link (None: the first heard).

        A vehicle still in MAV_STATE_BOOT is not ready: ArduPilot answers a mission upload
        then with NO_SPACE ("Only 0 items are supported") until its storage is up. Raises
        OperationError when no vehicle is heard, or none has booted, in time.
        """
        end = self.clock() + timeout_s
        with self._lock:
            while True:
                self.check_alive()
                found = [(p, m) for p, m in self.heartbeats.items()
                         if m.type not in NOT_VEHICLES
                         and m.autopilot != mavlink.MAV_AUTOPILOT_INVALID
                         and system in (None, p.system) and component in (None, p.component)]
                ready = [(p, m) for p, m in found if m.system_status != mavlink.MAV_STATE_BOOT]
                if ready:
                    peer, msg = ready[0]
                    self.vehicle = Vehicle(peer, msg.autopilot, msg.type, firmware)
                    return self.vehicle
                left = end - self.clock()
                if left <= 0:
                    what = ("vehicle still booting (MAV_STATE_BOOT)" if found
                            else "no vehicle heartbeat")
                    if not found and (system, component) != (None, None):
                        heard = sorted({p.system for p, m in self.heartbeats.items()
                                        if m.type not in NOT_VEHICLES})
                        what = (f"no heartbeat from vehicle system {system}, component "
                                f"{component} (vehicles heard: "
                                f"{', '.join(map(str, heard)) or 'none'})")
                    why = self.signing_diagnosis()
                    if why is not None and not found:
                        raise OperationError(f"{what} within {timeout_s:g} s; {why}",
                                             stage="connect", result="SIGNING")
                    raise OperationError(f"{what} within {timeout_s:g} s", stage="connect")
                self._heard.wait(min(left, 0.1))

    def run(self, transfer: T, *, wait_s: float) -> T:
        """Run ``transfer`` to its end (at most ``wait_s`` plus a second) and return it."""
        while (wait := self.opened_at + self.probe_s - self.clock()) > 0:
            self._stop.wait(wait)  # the listening ``read_state`` relies on is not over
        self._probing = False  # answers to a transfer come to us, not to the probe
        with self._lock:
            if self._transfer is not None:
                raise RuntimeError("one transfer at a time per vehicle")
            self.check_alive()
            self._transfer_done.clear()
            self._transfer = transfer
            out = transfer.start(self.clock())
        try:
            self._send_all(out)
            ended = self._transfer_done.wait(wait_s + 1.0)
            self.check_alive()
            if not ended:
                raise OperationError(f"transfer did not end within {wait_s:g} s",
                                     stage="link", result="TIMEOUT")
        finally:
            with self._lock:
                self._transfer = None
        return transfer

    @contextmanager
    def subscribe(self, *types: str) -> Iterator[queue.Queue[Message]]:
        """A queue receiving every message of ``types`` the loop sees, while inside."""
        entry: tuple[frozenset[str], queue.Queue[Message]] = (frozenset(types), queue.Queue())
        with self._lock:
            self._subscribers.append(entry)
        try:
            yield entry[1]
        finally:
            with self._lock:
                self._subscribers.remove(entry)

    def next_message(self, inbox: queue.Queue[Message], timeout_s: float) -> Message | None:
        """The next message of a ``subscribe`` queue within ``timeout_s``, else None; raises
        OperationError if the receive loop died meanwhile (``check_alive``)."""
        try:
            return inbox.get(timeout=timeout_s)
        except queue.Empty:
            self.check_alive()
            return None

    def command(self, command: int, *params: float, timeout_s: float = 1.5,
                retries: int = 3) -> int:
        """COMMAND_LONG to the vehicle, re-sent until its COMMAND_ACK; returns MAV_RESULT.

        A convenience for sequential callers (fly): runs a ``CommandMachine`` through
        ``run``. Raises TransferError (stage ``command``, TIMEOUT) when no ACK comes.
        """
        t = Timeouts(ack_s=timeout_s, retries=retries)
        machine = CommandMachine(self.require_vehicle().peer, command, params, timeouts=t,
                                 me=self.me)
        return self.run(machine, wait_s=t.ack_s * (t.retries + 2)).result()

    def require_vehicle(self) -> Vehicle:
        """The vehicle found by ``wait_vehicle()``; RuntimeError if it was not called."""
        if self.vehicle is None:
            raise RuntimeError("call wait_vehicle() first")
        return self.vehicle
