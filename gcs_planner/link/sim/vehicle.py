"""``SimVehicle``: heartbeat, mission protocol, commands and a kinematic flight, no sockets."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_planner.link.mav import Message, Peer, addressed_to, mavlink
from gcs_planner.link.sim.flight import Flight, Phase
from gcs_planner.link.sim.mission_server import MissionServer
from gcs_planner.link.sim.profiles import ARDUPILOT, VehicleProfile
from gcs_planner.mission.builder import HeightSource
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Home

__all__ = ["SimConfig", "SimVehicle"]

CMD_ARM, CMD_SET_MODE, CMD_MISSION_START = 400, 176, 300
CMD_SET_CURRENT, CMD_REQUEST_MESSAGE, CMD_GET_HOME = 224, 512, 410
MAV_RESULT = {"ACCEPTED": 0, "DENIED": 2, "UNSUPPORTED": 3, "FAILED": 4}
_DEFAULT_HOME = Home.from_deg(46.125, -29.875, 0.0)


@dataclass(frozen=True, slots=True)
class SimConfig:
    """Options of a simulated vehicle.

    ``speedup`` scales simulated flight time against the caller's clock (protocol timers
    keep real time, as on a real radio). ``legacy_set_current`` makes the vehicle answer
    DO_SET_MISSION_CURRENT with UNSUPPORTED, to exercise the GCS fallback.
    """

    profile: VehicleProfile = ARDUPILOT
    system: int = 1
    component: int = 1
    home: Home = _DEFAULT_HOME
    capacity: int | None = None
    speedup: float = 1.0
    heartbeat_s: float = 1.0
    status_s: float = 1.0
    position_s: float = 0.2
    legacy_set_current: bool = False
    mav_type: int = 2  # quadrotor
    terrain: HeightSource | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speedup) and self.speedup > 0):
            raise ValueError(f"speedup must be > 0, got {self.speedup}")


class SimVehicle:
    """The vehicle side of MAVLink, driven by ``on_message(msg, now)``/``on_tick(now)``.

    Both return the messages the vehicle sends; ``now`` is the caller's clock in seconds,
    so the same object runs on a fake clock in tests or behind ``SimServer`` on a socket.
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = c = config if config is not None else SimConfig()
        self.me = Peer(c.system, c.component)
        self.server = MissionServer(c.profile, self.me, capacity=c.capacity)
        self.server.busy_check = lambda: self.flying
        self.flight = Flight(c.home, terrain=c.terrain)
        self.armed = False
        self.current = self._first_seq()
        self.reached: list[int] = []
        self.gcs_seen: set[Peer] = set()
        self._version = self.server.version
        self._last: dict[str, float] = {}
        self._tick_at: float | None = None

    @property
    def profile(self) -> VehicleProfile:
        return self.config.profile

    @property
    def mission(self) -> tuple[MissionItem, ...]:
        """The stored mission (wire numbering), as a download would return it."""
        return tuple(self.server.mission)

    @property
    def flying(self) -> bool:
        return self.flight.phase in (Phase.MISSION, Phase.HOLD)

    def _first_seq(self) -> int:
        return 1 if self.profile.home_item else 0

    def on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            return self._on_heartbeat(msg, now)
        if self.server.handles(msg):
            out = self.server.on_message(msg, now)
            self._mission_changed()
            return out
        if not addressed_to(msg, self.me):
            return []
        if kind == "COMMAND_LONG":
            return self._on_command(msg)
        if kind == "MISSION_SET_CURRENT":
            return self._set_current(msg.seq)[1]
        return []

    def _on_heartbeat(self, msg: Message, now: float) -> list[Message]:
        peer = Peer(msg.get_srcSystem(), msg.get_srcComponent())
        if msg.type != mavlink.MAV_TYPE_GCS or peer in self.gcs_seen:
            return []
        self.gcs_seen.add(peer)  # answer a new GCS at once instead of within 1 s
        self._last["HEARTBEAT"] = now
        return [self._heartbeat()]

    def _mission_changed(self) -> None:
        if self.server.version != self._version:
            self._version = self.server.version
            if not self.flying:
                self.current = self._first_seq()

    def _heartbeat(self) -> Message:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        custom = self.profile.auto_mode if self.flight.phase is Phase.MISSION else 0
        status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        return mavlink.MAVLink_heartbeat_message(self.config.mav_type, int(self.profile.firmware),
                                                 base, custom, status, 3)

    def _ack(self, msg: Message, result: str) -> Message:
        return mavlink.MAVLink_command_ack_message(
            msg.command, MAV_RESULT[result], 0, 0, msg.get_srcSystem(), msg.get_srcComponent())

    def _text(self, text: str, severity: int = 4) -> Message:
        return mavlink.MAVLink_statustext_message(severity, text.encode()[:50])

    def _on_command(self, msg: Message) -> list[Message]:
        cmd = msg.command
        if cmd == CMD_ARM:
            return self._arm(msg)
        if cmd in (CMD_SET_MODE, CMD_MISSION_START):
            auto = cmd == CMD_MISSION_START or int(msg.param2) == self.profile.auto_mode
            return self._auto(msg) if auto else [self._ack(msg, "UNSUPPORTED")]
        if cmd == CMD_SET_CURRENT:
            if self.config.legacy_set_current:
                return [self._ack(msg, "UNSUPPORTED")]
            ok, out = self._set_current(int(msg.param1))
            return [self._ack(msg, "ACCEPTED" if ok else "DENIED"), *out]
        if cmd == CMD_GET_HOME or (cmd == CMD_REQUEST_MESSAGE and int(msg.param1) == 242):
            return [self._ack(msg, "ACCEPTED"), self._home_position()]
        return [self._ack(msg, "UNSUPPORTED")]

    def _arm(self, msg: Message) -> list[Message]:
        if msg.param1 < 0.5:
            if self.flying:
                return [self._ack(msg, "DENIED")]
            self.armed = False
            return [self._ack(msg, "ACCEPTED")]
        self.armed = True
        if self.profile.home_item and self.server.mission:  # home is set on arming
            home = self.config.home
            self.server.mission[0] = MissionItem(
                seq=0, frame=0, command=16, x=home.lat_e7, y=home.lon_e7, z=home.alt_amsl_m)
        return [self._ack(msg, "ACCEPTED")]

    def _auto(self, msg: Message) -> list[Message]:
        items = self.mission
        if not self.armed:
            return [self._ack(msg, "FAILED"), self._text("Arm first")]
        if len(items) <= self._first_seq():
            return [self._ack(msg, "FAILED"), self._text("Auto: no mission")]
        first = items[self.current] if self.current < len(items) else items[-1]
        if self.profile.home_item and self.flight.phase is Phase.GROUND and first.command != 22:
            return [self._ack(msg, "FAILED"), self._text("Auto: Missing Takeoff Cmd")]
        self.flight.start(items, self.current)
        return [self._ack(msg, "ACCEPTED")]

    def _set_current(self, seq: int) -> tuple[bool, list[Message]]:
        if not 0 <= seq < len(self.server.mission):
            return False, [self._text("WP CURR CMD: Not in list")]
        self.current = seq
        if self.flight.phase is Phase.MISSION:
            self.flight.seq = seq
        return True, [self._mission_current()]

    def _home_position(self) -> Message:
        h = self.config.home
        return mavlink.MAVLink_home_position_message(
            h.lat_e7, h.lon_e7, round(h.alt_amsl_m * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)

    def _mission_current(self) -> Message:
        n = len(self.server.mission) - (1 if self.profile.home_item and self.server.mission
                                        else 0)
        state = 1 if n <= 0 else {Phase.GROUND: 2, Phase.MISSION: 3, Phase.HOLD: 5,
                                  Phase.LANDED: 5}[self.flight.phase]
        total = 65535 if n <= 0 and not self.profile.home_item else max(n, 0)
        mode = 1 if self.flight.phase is Phase.MISSION else 0
        return mavlink.MAVLink_mission_current_message(self.current, total, state, mode)

    def _position(self) -> Message:
        f, h = self.flight, self.config.home
        return mavlink.MAVLink_global_position_int_message(
            int(f.t_s * 1000) & 0xFFFFFFFF, round(f.lat * 1e7), round(f.lon * 1e7),
            round(f.alt * 1000), round((f.alt - h.alt_amsl_m) * 1000), 0, 0, 0, 65535)

    def _due(self, name: str, period_s: float, now: float) -> bool:
        if now - self._last.get(name, -math.inf) >= period_s:
            self._last[name] = now
            return True
        return False

    def on_tick(self, now: float) -> list[Message]:
        out = self.server.on_tick(now)
        self._mission_changed()
        out += self._fly(now)
        if self._due("HEARTBEAT", self.config.heartbeat_s, now):
            out.append(self._heartbeat())
        if self._due("MISSION_CURRENT", self.config.status_s, now):
            out.append(self._mission_current())
        if self.flying and self._due("POSITION", self.config.position_s, now):
            out.append(self._position())
        return out

    def _fly(self, now: float) -> list[Message]:
        dt = 0.0 if self._tick_at is None else max(0.0, now - self._tick_at)
        self._tick_at = now
        if self.flight.phase is not Phase.MISSION:
            return []
        out = []
        for seq in self.flight.step(dt * self.config.speedup):
            self.reached.append(seq)
            out.append(mavlink.MAVLink_mission_item_reached_message(seq))
        self.current = min(self.flight.seq, max(len(self.server.mission) - 1, 0))
        if self.flight.phase is Phase.LANDED:
            self.armed = False
        if out:
            out += [self._mission_current(), self._position()]
        return out
