"""Readiness on a fake clock through the seeded lossy shim: waiting, without arming, for the
position estimate arming needs, and refusing on timeout with what the vehicle said."""

from __future__ import annotations

import pytest

from gcs_planner.errors import OperationError
from gcs_planner.link import FaultConfig, Peer
from gcs_planner.link.flight import ReadyMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import Codec, mavlink
from gcs_planner.link.sim import ARDUPILOT, PX4, SimConfig, SimVehicle
from gcs_planner.progress import ProgressEvent

ME = Peer(1, 1)
LOSSY = FaultConfig(loss=0.2, duplicate=0.1, reorder=0.2, delay_s=0.01,
                    max_consecutive_losses=2)


def _link(**config: object) -> tuple[SimVehicle, Loopback]:
    sim = SimVehicle(SimConfig(**{"boot_s": 0.2, **config}))  # type: ignore[arg-type]
    return sim, Loopback(sim, faults=LOSSY, seed=7)


def test_ardupilot_is_ready_once_its_ekf_has_an_absolute_position_not_before():
    sim, lb = _link(prearm_s=3.0)
    events: list[ProgressEvent] = []
    machine = ReadyMachine(ME, timeout_s=20.0, progress=events.append)
    lb.run(machine).result()
    assert 3.0 <= lb.now < 8.0 and not sim.armed  # 1 Hz reports, some lost; never armed
    notes = {e.info or "" for e in events}
    assert any(n.startswith("EKF flags 0x") and n.endswith(": no absolute position yet")
               for n in notes)
    assert all(e.stage == "ready" and e.done == 0 for e in events)


def test_px4_without_ekf_reports_is_ready_on_its_position_after_the_wait():
    _, lb = _link(profile=PX4, prearm_s=0.0)
    machine = ReadyMachine(ME, timeout_s=20.0, ekf_wait_s=2.0)
    lb.run(machine).result()
    assert not machine.ekf_seen and lb.now >= 2.0


def test_no_position_within_the_timeout_is_refused_naming_the_ekf_and_the_vehicle():
    _, lb = _link(profile=ARDUPILOT, gps_fix="none")
    machine = ReadyMachine(ME, timeout_s=5.0)
    lb.run(machine)
    with pytest.raises(OperationError, match=r"the vehicle had no position estimate within 5 s "
                       r"\(EKF flags 0x[0-9a-f]+: no absolute position yet\)") as caught:
        machine.result()
    assert caught.value.result == "NOT_READY" and lb.now < 10.0


def test_the_timeout_line_ends_with_the_vehicles_last_words():
    codec = Codec(ME)
    machine = ReadyMachine(ME, timeout_s=2.0)
    machine.start(0.0)
    ack = mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 0, 0,
                                              255, 190)
    said = mavlink.MAVLink_statustext_message(2, b"PreArm: GPS 1: Bad fix")
    for t, msg in ((0.1, ack), (0.5, said)):
        machine.on_message(codec.parse(codec.pack(msg))[0], t)
    machine.on_tick(1.9)
    assert not machine.done
    machine.on_tick(2.2)
    with pytest.raises(OperationError, match=r"within 2 s \(waiting for a position estimate\); "
                       r"the vehicle says 'PreArm: GPS 1: Bad fix'$"):
        machine.result()
