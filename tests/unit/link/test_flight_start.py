"""The start of a flight on a fake clock, through the seeded lossy shim, against the simulated
vehicle of each firmware: the commands in the order its firmware needs, waiting while it
refuses, the item to fly from, and a vehicle already in the air."""

from __future__ import annotations

import itertools

import pytest

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link import FaultConfig, Peer, UploadMachine
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.start import StartMachine, check_start_item
from gcs_planner.link.flight.steps import TelemetryRequest, UntilAccepted
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import Codec, Message, mavlink
from gcs_planner.link.sim import ARDUPILOT, GENERIC, PX4, SimConfig, SimVehicle
from gcs_planner.link.sim.profiles import VehicleProfile
from gcs_planner.link.transfer import Transfer
from gcs_planner.mission import Firmware, Home, Mission, to_vehicle_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent
from gcs_planner.testing import BOOTED
from gcs_planner.vehicles import PROFILES, CopterMode, Px4Auto, Px4Main, px4_custom_mode

ME = Peer(1, 1)
LOSSY = FaultConfig(loss=0.2, duplicate=0.1, reorder=0.2, delay_s=0.01,
                    max_consecutive_losses=2)
HOME = Home.from_deg(46.125, -29.875, 0.0)
AUTOPILOTS = {Firmware.ARDUPILOT: mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
              Firmware.PX4: mavlink.MAV_AUTOPILOT_PX4,
              Firmware.GENERIC: mavlink.MAV_AUTOPILOT_GENERIC}
ARM, MODE, START = (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE,
                    mavlink.MAV_CMD_MISSION_START)
INTERVAL, CURRENT = mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT
PX4_MISSION = px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION)


def mission(firmware: Firmware) -> Mission:
    """Takeoff to 30 m, three waypoints 150 m apart northward at 30 m, a LAND at the last."""
    items = [MissionItem(seq=0, frame=3, command=22, z=30.0)]
    for k in range(1, 4):
        items.append(MissionItem(seq=k, frame=3, command=16, x=HOME.lat_e7 + 13_500 * k,
                                 y=HOME.lon_e7, z=30.0))
    items.append(MissionItem(seq=4, frame=3, command=21, x=items[-1].x, y=HOME.lon_e7, z=0.0))
    return Mission(tuple(items), HOME, firmware)


class Recorded:
    """A machine on the loopback, with everything it sent kept in ``sent``."""

    def __init__(self, machine: Transfer) -> None:
        self.machine, self.sent = machine, []

    @property
    def done(self) -> bool:
        return self.machine.done

    def start(self, now: float) -> list[Message]:
        return self._keep(self.machine.start(now))

    def on_message(self, msg: Message, now: float) -> list[Message]:
        return self._keep(self.machine.on_message(msg, now))

    def on_tick(self, now: float) -> list[Message]:
        return self._keep(self.machine.on_tick(now))

    def _keep(self, out: list[Message]) -> list[Message]:
        self.sent += out
        return out

    def commands(self) -> list[tuple[int, ...]]:
        """COMMAND_LONGs sent, as (command, param1[, param2]), re-sends counted once."""
        said = [(m.command, round(m.param1), round(m.param2)) if m.command == MODE
                else (m.command, round(m.param1)) for m in self.sent
                if m.get_type() == "COMMAND_LONG"]
        return [c for c, _ in itertools.groupby(said)]


def booted(profile: VehicleProfile, *, seed: int = 1, **config: object
           ) -> tuple[SimVehicle, Loopback, Vehicle, tuple[MissionItem, ...]]:
    """A booted simulated vehicle holding ``mission``, on a lossy fake-clock link."""
    sim = SimVehicle(SimConfig(profile=profile, home=HOME, **{**BOOTED, **config}))  # type: ignore[arg-type]
    lb = Loopback(sim, faults=LOSSY, seed=seed)
    items = to_vehicle_items(mission(profile.firmware))
    lb.run(UploadMachine(items, ME, mixed_on_failure=profile is ARDUPILOT)).result()
    vehicle = Vehicle(ME, AUTOPILOTS[profile.firmware], mavlink.MAV_TYPE_QUADROTOR)
    return sim, lb, vehicle, items


def run_start(lb: Loopback, vehicle: Vehicle, items: tuple[MissionItem, ...], **kw: object
              ) -> tuple[Recorded, StartMachine]:
    start = StartMachine(vehicle, items, **{"ready_s": 10.0, **kw})  # type: ignore[arg-type]
    recorded = Recorded(start)
    lb.run(recorded)
    return recorded, start


def test_ardupilot_copter_is_switched_to_guided_armed_then_auto_and_started():
    sim, lb, vehicle, items = booted(ARDUPILOT)
    recorded, start = run_start(lb, vehicle, items)
    assert start.result().airborne is False
    assert recorded.commands() == [
        (INTERVAL, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT),
        (INTERVAL, mavlink.MAVLINK_MSG_ID_MISSION_CURRENT),
        (INTERVAL, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE),
        (MODE, 1, CopterMode.GUIDED), (ARM, 1), (MODE, 1, CopterMode.AUTO), (START, 0)]
    lb.advance(2.0)
    assert sim.armed and sim.mode == CopterMode.AUTO and sim.flying


def test_px4_enters_its_mission_mode_then_arms_and_takes_off_by_itself():
    sim, lb, vehicle, items = booted(PX4)
    recorded, _ = run_start(lb, vehicle, items)
    main, sub = Px4Main.AUTO, Px4Auto.MISSION
    assert recorded.commands()[3:] == [(MODE, 1, main), (ARM, 1)]  # no MISSION_START
    assert [m.param3 for m in recorded.sent if m.get_type() == "COMMAND_LONG"
            and m.command == MODE][0] == sub
    lb.advance(2.0)
    assert sim.armed and sim.mode == PX4_MISSION and sim.flying


def test_a_generic_vehicle_is_armed_and_started_without_a_mode():
    sim, lb, vehicle, items = booted(GENERIC)
    recorded, _ = run_start(lb, vehicle, items)
    assert recorded.commands()[3:] == [(ARM, 1), (START, 0)]
    lb.advance(2.0)
    assert sim.armed and sim.flying


@pytest.mark.parametrize("profile", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_the_start_waits_while_the_vehicle_has_no_position_saying_why(profile):
    sim, lb, vehicle, items = booted(profile, prearm_s=8.0)
    events: list[ProgressEvent] = []
    recorded, start = run_start(lb, vehicle, items, progress=events.append)
    start.result()
    said = {e.info for e in events if e.stage == "arm" and e.done == 0}
    why = ("Arm: Need Position Estimate" if profile is ARDUPILOT
           else "Switching to Mission is currently not available")
    assert why in said and lb.now >= 8.0
    assert events[-1] == ProgressEvent("arm", 1, 1, info="arm: accepted")
    assert sim.armed and sum(1 for c in recorded.commands() if c == (ARM, 1)) >= 1


def test_a_vehicle_that_never_gets_ready_is_refused_with_its_own_words():
    _, lb, vehicle, items = booted(ARDUPILOT, gps_fix="2d")
    _, start = run_start(lb, vehicle, items, ready_s=3.0)
    with pytest.raises(OperationError, match=r"vehicle refused to arm for 3 s \(\d+ tries\): "
                       r"the vehicle says 'PreArm: GPS 1: Bad fix'") as caught:
        start.result()
    assert caught.value.result == "FAILED" and caught.value.stage == "fly"
    assert lb.now < 30.0


def test_an_unknown_refusal_code_is_named_not_a_key_error():
    codec = Codec(ME)
    step = UntilAccepted(ME, ARM, (1.0,), "arm", timeout_s=3.0)
    step.start(0.0)
    t = 0.0
    while not step.done:
        t += 0.25
        for msg in (mavlink.MAVLink_command_ack_message(ARM, 42, 0, 0, 255, 190),
                    mavlink.MAVLink_statustext_message(2, b"PreArm: Need Position Estimate")):
            for parsed in codec.parse(codec.pack(msg)):
                step.on_message(parsed, t)
        step.on_tick(t)
    with pytest.raises(OperationError, match="refused to arm for 3 s") as caught:
        step.result()
    assert caught.value.result == "RESULT_42"
    assert "PreArm: Need Position Estimate" in str(caught.value)


def test_telemetry_falls_back_to_data_streams_when_an_interval_is_refused():
    codec = Codec(ME)
    step = TelemetryRequest(ME)
    out = step.start(0.0)
    for t, result in ((0.1, mavlink.MAV_RESULT_ACCEPTED), (0.2, mavlink.MAV_RESULT_DENIED),
                      (0.3, mavlink.MAV_RESULT_ACCEPTED)):
        assert [m.command for m in out] == [INTERVAL]
        ack = mavlink.MAVLink_command_ack_message(INTERVAL, result, 0, 0, 255, 190)
        out = step.on_message(codec.parse(codec.pack(ack))[0], t)
    assert step.result() is False
    assert [(m.get_type(), m.req_stream_id) for m in out] == [
        ("REQUEST_DATA_STREAM", mavlink.MAV_DATA_STREAM_POSITION),
        ("REQUEST_DATA_STREAM", mavlink.MAV_DATA_STREAM_EXTENDED_STATUS)]


def test_ardupilot_on_the_ground_keeps_its_takeoff_and_px4_gets_the_item_first():
    sim, lb, vehicle, items = booted(ARDUPILOT)
    recorded, start = run_start(lb, vehicle, items, start_item=4)
    assert CURRENT not in [c[0] for c in recorded.commands()]  # the watch sets it later
    assert start.result().legacy_set_current is None and sim.current == 1
    sim, lb, vehicle, items = booted(PX4)
    recorded, start = run_start(lb, vehicle, items, start_item=3)
    assert recorded.commands().index((CURRENT, 3)) < recorded.commands().index((ARM, 1))
    assert start.result().legacy_set_current is False and start.result().airborne is False


def test_a_vehicle_already_in_the_air_is_seen_so_and_gets_the_item_before_the_start():
    sim, lb, vehicle, items = booted(ARDUPILOT, speedup=20.0)
    run_start(lb, vehicle, items)[1].result()
    lb.advance(0.4)  # climbing out on its takeoff: fly on from item 4 instead
    assert not sim.flight.on_ground
    hb = [m for m in lb.inbox[lb.me] if m.get_type() == "HEARTBEAT"][-1]
    recorded, start = run_start(lb, vehicle, items, start_item=4, heartbeat=hb)
    assert start.result().airborne is True
    assert (CURRENT, 4) in recorded.commands() and sim.current == 4
    assert sim.mode == CopterMode.AUTO and sim.armed


def test_the_start_item_must_be_a_navigation_item_of_the_mission():
    items = to_vehicle_items(mission(Firmware.ARDUPILOT))
    profile = PROFILES[Firmware.ARDUPILOT]
    check_start_item(items, 3, profile)
    with pytest.raises(InputError, match=r"item 9 is not in the mission \(items 1-5\)"):
        check_start_item(items, 9, profile)
    with pytest.raises(InputError, match="item 0 is not in the mission"):
        check_start_item(items, 0, profile)
    speed = (*items, MissionItem(seq=6, frame=2, command=178, param2=5.0))
    with pytest.raises(InputError, match="item 6 is DO_CHANGE_SPEED, not a navigation item"):
        check_start_item(speed, 6, profile)
