"""The one mode/arming switch on a fake clock through the seeded lossy shim: shown by a
HEARTBEAT, refused with the vehicle's words, not shown in time; as the operator commands
and the alarms both run it."""

from __future__ import annotations

from gcs_planner.link import FaultConfig, Peer
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.alarm import switch_text
from gcs_planner.link.flight.modes import mode_name
from gcs_planner.link.flight.switch import Verdict, arm_switch, mode_switch
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import Codec, mavlink
from gcs_planner.link.sim import PX4, SimConfig, SimVehicle
from gcs_planner.testing import BOOTED
from gcs_planner.vehicles import CopterMode, Px4Auto, Px4Main, px4_custom_mode

ME = Peer(1, 1)
COPTER = Vehicle(ME, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
PX4_VEHICLE = Vehicle(ME, mavlink.MAV_AUTOPILOT_PX4, mavlink.MAV_TYPE_QUADROTOR)
LOSSY = FaultConfig(loss=0.2, duplicate=0.1, reorder=0.2, delay_s=0.01,
                    max_consecutive_losses=2)


def _link(**config: object) -> tuple[SimVehicle, Loopback]:
    sim = SimVehicle(SimConfig(**{**BOOTED, **config}))  # type: ignore[arg-type]
    return sim, Loopback(sim, faults=LOSSY, seed=5)


def test_a_mode_switch_waits_for_a_heartbeat_first_then_is_shown_by_one():
    sim, lb = _link()
    machine = mode_switch(COPTER, CopterMode.LOITER)
    switch = lb.run(machine).result()  # type: ignore[attr-defined]
    assert switch.verdict is Verdict.SHOWN and sim.mode == CopterMode.LOITER
    assert switch.before is not None and mode_name(COPTER, switch.before) == "STABILIZE"
    assert mode_name(COPTER, switch.last) == "LOITER" and switch.ack in (None, 0)
    assert switch_text(switch, "LOITER", 3.0) == "the vehicle took it"


def test_px4_takes_its_main_and_sub_mode():
    sim, lb = _link(profile=PX4)
    hold = px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER)
    assert lb.run(mode_switch(PX4_VEHICLE, hold)).result().verdict is Verdict.SHOWN  # type: ignore[attr-defined]
    assert sim.mode == hold


def test_a_refused_mode_is_said_with_the_vehicles_reason():
    sim, lb = _link()
    switch = lb.run(mode_switch(COPTER, 7, reason_s=0.5)).result()  # type: ignore[attr-defined]
    assert switch.verdict is Verdict.REFUSED and switch.ack == mavlink.MAV_RESULT_FAILED
    assert switch.said == "No such mode 7" and sim.mode == CopterMode.STABILIZE
    assert switch_text(switch, "mode 7", 3.0) == "the vehicle refused it (FAILED)"


def test_arming_and_disarming_are_shown_by_the_armed_flag():
    sim, lb = _link()
    assert lb.run(arm_switch(COPTER, arm=True)).result().verdict is Verdict.SHOWN  # type: ignore[attr-defined]
    assert sim.armed
    assert lb.run(arm_switch(COPTER, arm=False)).result().verdict is Verdict.SHOWN  # type: ignore[attr-defined]
    assert not sim.armed


def test_a_silent_vehicle_is_silent_and_nothing_is_sent():
    machine = mode_switch(COPTER, CopterMode.RTL, verify_s=3.0)
    assert machine.start(0.0) == [] and machine.on_tick(2.9) == []
    machine.on_tick(3.0)
    assert machine.result().verdict is Verdict.SILENT


def test_an_accepted_switch_not_shown_in_time_counts_from_the_ack():
    codec = Codec(ME)

    def fed(msg):
        return codec.parse(codec.pack(msg))[0]

    stabilize = fed(mavlink.MAVLink_heartbeat_message(2, 3, 81, CopterMode.STABILIZE, 3, 3))
    machine = mode_switch(COPTER, CopterMode.RTL, before=stabilize, verify_s=3.0)
    assert [m.command for m in machine.start(0.0)] == [mavlink.MAV_CMD_DO_SET_MODE]
    machine.on_message(fed(mavlink.MAVLink_command_ack_message(
        mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 0, 255, 190)), 1.0)
    machine.on_message(stabilize, 2.0)
    machine.on_tick(3.5)
    assert not machine.done  # 3 s from the ACK at 1 s
    machine.on_tick(4.0)
    switch = machine.result()
    assert switch.verdict is Verdict.NOT_SHOWN and switch.ack == 0 and switch.heard_after
    assert switch_text(switch, "RTL", 3.0) == "no HEARTBEAT in RTL within 3 s"
