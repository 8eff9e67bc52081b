"""The flight watch on a fake clock: scripted vehicle messages in, alarms and commands out."""

from __future__ import annotations

import math

import pytest

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight import FlightWatch, WatchOptions, WatchState
from gcs_planner.link.flight.state import hold_s
from gcs_planner.link.mav import Codec, Message, Peer, mavlink
from gcs_planner.mission.items import MissionItem as Item
from gcs_planner.mission.model import Firmware
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.vehicles import CopterMode, Px4Auto, Px4Main, profile_for, px4_custom_mode

VEHICLE = Peer(1, 1)
ARDUCOPTER = Vehicle(VEHICLE, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
PX4 = Vehicle(VEHICLE, mavlink.MAV_AUTOPILOT_PX4, mavlink.MAV_TYPE_QUADROTOR)
DEM = default_dem()
AUTO, LOITER, RTL, GUIDED = CopterMode.AUTO, CopterMode.LOITER, CopterMode.RTL, CopterMode.GUIDED
# wire list as uploaded to ArduPilot: home, takeoff, three waypoints 1 km apart, LAND
LAT0, LON0 = 46.10, -29.95
WPS = [(LAT0 + 0.009 * k, LON0) for k in range(1, 4)]


def _item(seq: int, command: int, lat: float = 0.0, lon: float = 0.0, z: float = 0.0,
          frame: int = 0, param1: float = 0.0) -> Item:
    return Item(seq=seq, frame=frame, command=command, x=round(lat * 1e7), y=round(lon * 1e7),
                z=z, param1=param1)


def _mission(*, hold_s: float = 0.0) -> tuple[Item, ...]:
    return (_item(0, 16, LAT0, LON0, 1585.0), _item(1, 22, z=60.0, frame=3),
            *[_item(2 + k, 16, lat, lon, 1700.0, param1=hold_s if k == 1 else 0.0)
              for k, (lat, lon) in enumerate(WPS)],
            _item(5, 21, *WPS[-1]))


class Script:
    """The vehicle's side: its messages packed with its header and fed to the watch at
    times ``t``; what the watch sends back is kept in ``sent``."""

    def __init__(self, vehicle: Vehicle = ARDUCOPTER, items: tuple[Item, ...] | None = None,
                 **options: object) -> None:
        start_item = options.pop("start_item", None)
        opts = WatchOptions(**{"timeout_s": 600.0, **options})  # type: ignore[arg-type]
        self.items = _mission() if items is None else items
        self.watch = FlightWatch(vehicle, self.items, opts, terrain=DEM,
                                 start_item=start_item)  # type: ignore[arg-type]
        self.codec = Codec(VEHICLE)
        self.sent: list[Message] = []
        self.t = self.beat_at = 0.0
        self.mode = AUTO
        self.watch.start(0.0)

    def say(self, msg: Message, dt: float = 0.1) -> list[Message]:
        self.t += dt
        out = self.watch.on_message(self.codec.parse(self.codec.pack(msg))[0], self.t)
        out += self.watch.on_tick(self.t)
        self.sent += out
        return out

    def tick(self, dt: float) -> list[Message]:
        self.t += dt
        out = self.watch.on_tick(self.t)
        self.sent += out
        return out

    def heartbeat(self, *, armed: bool = True, mode: int | None = None) -> list[Message]:
        base = 89 | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        return self.say(mavlink.MAVLink_heartbeat_message(
            2, 3, base, self.mode if mode is None else mode, 4, 3))

    def at(self, lat: float, lon: float, agl_m: float, dt: float = 0.2) -> list[Message]:
        """A position ``agl_m`` above our DEM; a HEARTBEAT first once a second, as ever."""
        if self.t - self.beat_at >= 1.0 and not self.watch.done:
            self.beat_at = self.t
            self.heartbeat()
        alt = DEM.height_at(lat, lon) + agl_m
        return self.say(mavlink.MAVLink_global_position_int_message(
            round(self.t * 1000), round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 0,
            0, 0, 0, 0), dt)

    def reached(self, seq: int) -> list[Message]:
        self.say(mavlink.MAVLink_mission_item_reached_message(seq))
        return self.say(mavlink.MAVLink_mission_current_message(seq + 1, 0, 0, 0))

    def text(self, text: str) -> list[Message]:
        return self.say(mavlink.MAVLink_statustext_message(2, text.encode()))

    def landed_state(self, state: int) -> list[Message]:
        return self.say(mavlink.MAVLink_extended_sys_state_message(0, state))

    def airborne_at_first_waypoint(self) -> None:
        """Started in AUTO, took off at home, flew to waypoint 2 and reached it."""
        self.heartbeat()
        self.at(LAT0, LON0, 0.0)
        for agl in (10.0, 30.0, 60.0):
            self.at(LAT0, LON0, agl)
        self.reached(1)
        self.at(*WPS[0], 120.0)
        self.reached(2)

    def error(self) -> OperationError:
        assert self.watch.done and self.watch.error is not None, self.watch.state
        return self.watch.error


def _modes(sent: list[Message]) -> list[tuple[int, int]]:
    return [(round(m.param2), round(m.param3)) for m in sent
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE]


def test_ground_contact_en_route_commands_loiter_and_says_what_where_and_when():
    s = Script()
    s.airborne_at_first_waypoint()
    s.at(LAT0 + 0.012, LON0, 40.0)
    sent = s.at(LAT0 + 0.013, LON0, 0.4)  # into the slope
    assert _modes(sent) == [(LOITER, 0)] and s.watch.state is WatchState.COMMANDING
    s.mode = LOITER
    s.say(mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 0, 255, 190))
    s.heartbeat()
    err = s.error()
    line = str(err)
    assert err.result == "GROUND_CONTACT" and err.seq == 3 and "\n" not in line
    assert "ground contact: 0.4 m above our DEM en route (below 2 m)" in line
    assert f"at {LAT0 + 0.013:.6f}, {LON0:.6f}, " in line and "m AMSL, 0.4 m above our DEM" in line
    assert "s after the mission start, on item 3 NAV_WAYPOINT, last reached 2" in line
    assert line.endswith("commanded LOITER: the vehicle took it (the vehicle is armed in LOITER)")


def test_the_takeoff_and_the_final_landing_touch_the_ground_without_an_alarm():
    s = Script()
    s.heartbeat()
    s.landed_state(mavlink.MAV_LANDED_STATE_ON_GROUND)
    s.at(LAT0, LON0, 0.1)  # on the ground before its takeoff
    s.text("SIM Hit ground at 0.1 m/s")
    s.airborne_at_first_waypoint()
    for seq, (lat, lon) in zip((3, 4), WPS[1:], strict=True):
        s.at(lat, lon, 120.0)
        s.reached(seq)
    for agl in (80.0, 40.0, 10.0, 0.3):
        s.at(*WPS[-1], agl)  # the LAND descends onto the ground
    s.text("SIM Hit ground at 0.5 m/s")
    s.landed_state(mavlink.MAV_LANDED_STATE_ON_GROUND)
    assert not s.sent and not s.watch.done
    s.heartbeat(armed=False)
    log = s.watch.result()
    assert log.landed and log.reached == (1, 2, 3, 4) and log.started_from == 1
    assert log.min_agl_m == pytest.approx(120.0, abs=0.01)


@pytest.mark.parametrize("text", ["SIM Hit ground at 12.300000 m/s",
                                  "Crash: Disarming: AngErr=150>30, Accel=0.4<3.0",
                                  "Crash detected"])
def test_a_crash_statustext_en_route_is_ground_contact(text):
    s = Script(on_alarm="none")
    s.airborne_at_first_waypoint()
    s.text(text)
    assert not s.watch.done  # it waits for the position that shows where it touched
    assert s.at(LAT0 + 0.013, LON0, 0.0) == []  # on_alarm none: nothing is sent
    err = s.error()
    assert "at 46.113000, -29.950000, " in str(err)
    assert err.result == "GROUND_CONTACT" and f"the vehicle says {text!r}" in str(err)
    assert "nothing commanded (on_alarm none): the vehicle is armed in AUTO" in str(err)


def test_on_the_ground_before_the_final_landing_is_ground_contact():
    s = Script(on_alarm="rtl")
    s.airborne_at_first_waypoint()
    s.landed_state(mavlink.MAV_LANDED_STATE_IN_AIR)
    assert not s.watch.done
    assert _modes(s.landed_state(mavlink.MAV_LANDED_STATE_ON_GROUND)) == [(RTL, 0)]
    s.mode = RTL
    s.heartbeat()
    assert "EXTENDED_SYS_STATE says on the ground before the final landing" in str(s.error())
    assert str(s.error()).endswith("commanded RTL: the vehicle took it (the vehicle is "
                                   "armed in RTL)")


def test_a_wreck_sitting_still_is_a_stall_after_stall_s():
    s = Script(stall_s=20.0, on_alarm="none")
    s.airborne_at_first_waypoint()
    for _ in range(90):  # 18 s at the same place: not yet
        s.at(LAT0 + 0.012, LON0, 35.0)
    assert not s.watch.done
    for _ in range(20):
        s.at(LAT0 + 0.012, LON0, 35.0)
    err = s.error()
    assert err.result == "STALLED" and "no progress for 20 s (allowed 20 s)" in str(err)
    assert "m from item 3 and no closer, altitude steady within 2 m" in str(err)


def test_a_slow_takeoff_climb_and_a_waypoint_hold_are_progress():
    s = Script(items=_mission(hold_s=25.0), stall_s=10.0)
    s.heartbeat()
    for k in range(60):  # 3 m every 9 s over 54 s: slow, but climbing
        s.at(LAT0, LON0, 3.0 * (k // 3), dt=3.0)
        if k % 3 == 0:
            s.heartbeat()
    assert not s.watch.done
    s.reached(1)
    s.at(*WPS[0], 120.0)
    s.reached(2)
    for _ in range(30):  # 30 s holding at item 3 (param1 25 s): within 10 + 25 s
        s.at(*WPS[1], 120.0, dt=1.0)
        s.heartbeat()
    assert not s.watch.done
    assert hold_s(_mission(hold_s=25.0)[3]) == 25.0 and math.isinf(hold_s(_item(7, 17)))


def test_below_the_clearance_minus_the_margin_between_waypoints_alarms():
    s = Script(required_clearance_m=60.0, alarm_margin_m=10.0, on_alarm="none")
    s.heartbeat()
    for agl in (0.0, 20.0, 45.0, 60.0):  # the takeoff climb is below it: no alarm
        s.at(LAT0, LON0, agl)
    s.reached(1)
    s.at(*WPS[0], 55.0)  # on the way to the first waypoint: not yet watched
    s.reached(2)
    s.at(LAT0 + 0.012, LON0, 51.0)
    assert not s.watch.done
    s.at(LAT0 + 0.013, LON0, 49.5)
    err = s.error()
    assert err.result == "LOW_CLEARANCE"
    assert ("below the required clearance: 49.5 m above our DEM, less than 60 m clearance "
            "- 10 m margin") in str(err)


def test_without_a_required_clearance_a_low_pass_is_no_alarm():
    s = Script()
    s.airborne_at_first_waypoint()
    s.at(LAT0 + 0.013, LON0, 8.0)
    assert not s.watch.done and not s.sent


def test_a_refused_mode_command_is_said():
    s = Script()
    s.airborne_at_first_waypoint()
    assert _modes(s.at(LAT0 + 0.013, LON0, -0.5))
    s.say(mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MODE,
                                              mavlink.MAV_RESULT_FAILED, 0, 0, 255, 190))
    assert "commanded LOITER: the vehicle refused it (FAILED)" in str(s.error())


def test_a_mode_not_shown_by_a_heartbeat_in_time_is_said_and_the_command_re_sent():
    s = Script(verify_s=3.0, command_retry_s=1.0)
    s.airborne_at_first_waypoint()
    s.at(LAT0 + 0.013, LON0, 0.0)
    for _ in range(4):
        s.tick(0.9)
        s.heartbeat()  # still AUTO, no ACK: the command goes again
    assert len(_modes(s.sent)) >= 3
    assert ("commanded LOITER: no HEARTBEAT in LOITER within 3 s, no COMMAND_ACK (the "
            "vehicle is armed in AUTO)") in str(s.error())


def test_px4_is_commanded_its_hold_mode_and_verified_by_its_heartbeat():
    hold = px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER)
    assert PX4.profile.alarm_mode("loiter") == hold
    assert profile_for(Firmware.GENERIC).alarm_mode("rtl") is None
    items = tuple(Item(seq=i.seq - 1, frame=i.frame, command=i.command, x=i.x, y=i.y, z=i.z)
                  for i in _mission()[1:])
    s = Script(PX4, items)
    s.mode = px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION)
    s.heartbeat()
    s.at(LAT0, LON0, 50.0)
    s.reached(0)
    s.reached(1)
    s.text("SIM Hit ground at 3.0 m/s")
    assert _modes(s.tick(1.2)) == [(Px4Main.AUTO, Px4Auto.LOITER)]  # no position came
    s.mode = hold
    s.heartbeat()
    assert "commanded AUTO.LOITER: the vehicle took it" in str(s.error())


def test_from_item_on_the_ground_is_made_current_once_the_takeoff_is_complete():
    s = Script(start_item=4)
    assert s.watch.waits_for_takeoff
    s.heartbeat()
    for agl in (0.0, 30.0, 60.0):
        assert s.at(LAT0, LON0, agl) == []  # nothing before the takeoff is complete
    sent = s.say(mavlink.MAVLink_mission_item_reached_message(1))
    assert [(m.command, m.param1) for m in sent] == [
        (mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 4.0)]
    s.say(mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 0, 0,
                                              0, 255, 190))
    s.say(mavlink.MAVLink_mission_current_message(4, 5, 0, 0))
    s.at(*WPS[-1], 120.0)
    s.reached(4)
    s.at(*WPS[-1], 0.0)
    s.heartbeat(armed=False)
    log = s.watch.result()
    assert log.started_from == 4 and log.reached == (1, 4) and log.landed


def test_from_item_refused_by_the_vehicle_ends_the_flight():
    s = Script(start_item=4)
    s.heartbeat()
    s.say(mavlink.MAVLink_mission_item_reached_message(1))
    s.say(mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT,
                                              mavlink.MAV_RESULT_DENIED, 0, 0, 255, 190))
    assert "could not make item 4 current after the takeoff" in str(s.error())


def test_options_say_what_is_allowed():
    with pytest.raises(ValueError, match="on_alarm must be one of rtl, loiter, none"):
        WatchOptions(10.0, on_alarm="land")
    with pytest.raises(ValueError, match="stall_s must be a number of seconds > 0"):
        WatchOptions(10.0, stall_s=0.0)


def test_a_disarm_in_the_air_on_the_way_to_the_land_is_not_a_landing():
    # Review finding: any disarm after the last waypoint used to count as the LAND's end.
    items = (_item(1, 22, z=30.0, frame=3), _item(2, 16, 46.1, -29.9, 600.0),
             _item(3, 16, 46.101, -29.9, 600.0), _item(4, 21, 46.101, -29.9))
    s = Script(items=items)
    s.watch.terrain = None
    s.heartbeat()
    for seq in (1, 2, 3):
        s.say(mavlink.MAVLink_mission_item_reached_message(seq), dt=1.0)
    s.landed_state(mavlink.MAV_LANDED_STATE_IN_AIR)
    s.heartbeat(armed=False)
    assert not s.watch.landed and s.watch.disarmed_at == s.t  # waits for the next report...
    s.tick(2.5)
    assert "disarmed in the air" in str(s.error()) and s.error().result == "DISARMED"
    again = Script(items=items)  # ...and a report of being on the ground settles it
    again.heartbeat()
    for seq in (1, 2, 3):
        again.say(mavlink.MAVLink_mission_item_reached_message(seq), dt=1.0)
    again.landed_state(mavlink.MAV_LANDED_STATE_IN_AIR)
    again.heartbeat(armed=False)
    again.landed_state(mavlink.MAV_LANDED_STATE_ON_GROUND)
    assert again.watch.landed and again.watch.result().landed


def test_a_heartbeat_from_before_the_start_cannot_end_the_flight():
    s = Script()
    s.heartbeat(mode=GUIDED)  # late, reordered: ignored
    s.heartbeat()
    assert s.watch.started
    s.heartbeat(mode=GUIDED)
    assert "left its mission mode" in str(s.error()) and s.error().result == "MODE"
