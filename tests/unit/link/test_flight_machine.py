"""A whole flight as one machine (start, then watch) on a fake clock, through the seeded lossy
shim, against the simulated vehicle of each firmware: to the landing with progress, and the
end conditions a real vehicle gives it (a mode change, a silent link, the deadline)."""

from __future__ import annotations

import pytest
from test_flight_start import HOME, booted

from gcs_planner.errors import OperationError
from gcs_planner.link import FaultConfig, Peer
from gcs_planner.link.flight import FlightMachine, WatchOptions
from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import ARDUPILOT, GENERIC, PX4
from gcs_planner.progress import ProgressEvent
from gcs_planner.vehicles import CopterMode

OTHER_GCS = Peer(254, 190)


def _flight(profile, *, seed: int = 1, **options: object):
    sim, lb, vehicle, items = booted(profile, seed=seed, speedup=20.0)
    events: list[ProgressEvent] = []
    machine = FlightMachine(vehicle, items,
                            WatchOptions(**{"timeout_s": 60.0, **options}),  # type: ignore[arg-type]
                            ready_s=10.0, progress=events.append)
    return sim, lb, machine, events


@pytest.mark.parametrize("profile", [ARDUPILOT, PX4, GENERIC], ids=["ardupilot", "px4", "generic"])
def test_each_firmware_flies_the_mission_to_its_landing_reporting_progress(profile):
    sim, lb, machine, events = _flight(profile)
    lb.run(machine, limit_s=120.0)
    log = machine.result()
    first = 1 if profile is ARDUPILOT else 0
    assert log.landed and not sim.armed and log.started_from == first
    # in order, none twice, from the takeoff on (a lossy link loses some reports)
    assert log.reached == tuple(sorted(set(log.reached))) and log.reached[0] >= first
    assert len(log.reached) >= 2
    assert len(log.positions) > 10
    if profile is ARDUPILOT:
        assert "Arming motors" in log.texts  # what it said while starting is kept
    flying = [e for e in events if e.stage == "fly"]
    assert flying[-1].seq == log.reached[-1] and flying[-1].total == len(machine.watch.items)
    assert any(e.info and " m to item " in e.info for e in flying)


def test_a_mode_change_by_someone_else_ends_the_flight_telling_to_take_control():
    sim, lb, machine, _ = _flight(ARDUPILOT)
    lb.send(machine.start(lb.now))
    while not machine.watch.started or sim.flight.alt < HOME.alt_amsl_m + 10.0:
        lb.advance(0.05, machine)
    lb.send([mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1.0,
                                                  CopterMode.LOITER, 0, 0, 0, 0, 0)],
            sender=OTHER_GCS)
    lb.advance(10.0, machine)
    with pytest.raises(OperationError, match="the vehicle left its mission mode; last heard "
                       "armed in LOITER; .*: take control") as caught:
        machine.result()
    assert caught.value.result == "MODE" and sim.armed and sim.mode == CopterMode.LOITER


def test_a_link_gone_silent_in_flight_is_lost_after_link_loss_s():
    sim, lb, machine, _ = _flight(ARDUPILOT, link_loss_s=3.0)
    lb.send(machine.start(lb.now))
    while not machine.watch.started:
        lb.advance(0.05, machine)
    lb.down.config = FaultConfig(loss=0.99, max_consecutive_losses=10**9)
    cut = lb.now
    lb.advance(10.0, machine)
    with pytest.raises(OperationError, match="lost the link: no HEARTBEAT for 3 s") as caught:
        machine.result()
    assert caught.value.result == "LINK_LOST" and lb.now - cut < 3.5  # from its last HEARTBEAT
    assert sim.armed  # it flies on without us


def test_a_mission_not_ended_within_the_timeout_times_out():
    sim, lb, machine, _ = _flight(ARDUPILOT, timeout_s=2.0)
    lb.run(machine, limit_s=30.0)
    with pytest.raises(OperationError, match="item 5 not reached within 2 s") as caught:
        machine.result()
    assert caught.value.result == "TIMEOUT"


def test_a_refused_start_ends_the_flight_before_the_watch():
    sim, lb, vehicle, items = booted(ARDUPILOT, gps_fix="2d")
    machine = FlightMachine(vehicle, items, WatchOptions(60.0), ready_s=2.0)
    lb.run(machine, limit_s=60.0)
    with pytest.raises(OperationError, match="vehicle refused to arm for 2 s"):
        machine.result()
    assert machine.started is None and not machine.watch.started and not sim.armed
