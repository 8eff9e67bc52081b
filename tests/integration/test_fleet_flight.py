"""A fleet end to end: planned, separated, written, uploaded and flown on three simulated
vehicles on free loopback ports; one vehicle that cannot be reached keeps all on the ground
and is named, beside the others' state."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs_planner.app.fleet import FleetPlan, FleetService
from gcs_planner.cli import main
from gcs_planner.fleet.request import load_fleet
from gcs_planner.link import free_udp_port
from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, vehicle_profile

FLEET = Path(__file__).resolve().parents[2] / "missions" / "fleet.toml"
SPEEDUP = 100.0
QUICK = {"planner.agents": 16, "planner.iterations": 60}


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> FleetPlan:
    folder = tmp_path_factory.mktemp("fleet")
    source = folder / "fleet.toml"
    source.write_text(FLEET.read_text())
    return FleetService().plan(load_fleet(source, QUICK))


@contextlib.contextmanager
def vehicles(plan: FleetPlan) -> Iterator[dict[str, str]]:
    """One simulated ArduCopter per vehicle, at its mission's home, on its own port."""
    with contextlib.ExitStack() as stack:
        urls = {}
        for name, result in zip(plan.names, plan.results, strict=True):
            port = free_udp_port()
            config = SimConfig(profile=vehicle_profile("ardupilot"), home=result.mission.home,
                               speedup=SPEEDUP, terrain=result.terrain)
            stack.enter_context(SimServer(SimVehicle(config), f"udpin:127.0.0.1:{port}"))
            urls[name] = f"udpout:127.0.0.1:{port}"
        yield urls


@pytest.mark.slow
def test_the_shipped_fleet_is_planned_safe_and_separated(planned):
    assert planned.feasible, planned.reason
    assert all(r.feasible for r in planned.results)
    sep = planned.request.separation
    assert len(planned.schedule.pairs) == 3
    for pair in planned.schedule.pairs:
        assert pair.separated(sep)
        assert pair.horizontal_m >= sep.horizontal_m or pair.vertical_within_m >= sep.vertical_m
    # the direct routes cross: some pair comes within 1 km (so separation is not free)
    assert min(p.horizontal_m for p in planned.schedule.pairs) < 1000


@pytest.mark.slow
def test_three_simulated_vehicles_fly_the_fleet_to_the_end(planned, tmp_path, capsys):
    with vehicles(planned) as urls:
        args = ["--quiet", "fly", str(planned.request.source), "--time-scale", str(SPEEDUP),
                "--workers", "1", "--json", "--agents", "16", "--iterations", "60"]
        for name, url in urls.items():
            args += ["--connect", f"{name}={url}"]
        code = main(args)
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["feasible"] and len(out["vehicles"]) == 3
    for vehicle in out["vehicles"]:
        result = vehicle["result"]
        assert vehicle["error"] is None
        assert result["upload"]["verified"]
        assert result["flight"]["landed"]
        assert result["flight"]["min_agl_m"] >= 25.0
    observed = out["observed"]
    assert len(observed) == 3
    assert not any(pair["conflict"] for pair in observed)
    report = Path(planned.request.source).parent / "out" / "fleet-separation.json"
    assert json.loads(report.read_text())["pairs"] == out["pairs"]
    from gcs_planner.link.backup import backup_folder, list_backups

    backups = list_backups()  # each vehicle's, in the state folder, named by system and name
    assert sorted(b.vehicle for b in backups) == ["alpha", "bravo", "charlie"]
    assert all(b.system == 1 and b.path.parent == backup_folder() for b in backups)
    assert {r["result"]["upload"]["backup"] for r in out["vehicles"]} == {
        str(b.path) for b in backups}


@pytest.mark.slow
def test_an_unreachable_vehicle_keeps_the_fleet_on_the_ground_and_is_named(planned, capsys):
    with vehicles(planned) as urls:
        urls["bravo"] = f"udpout:127.0.0.1:{free_udp_port()}"  # nobody there
        flown = FleetService().fly(planned, {n: _connection(u) for n, u in urls.items()},
                                   time_scale=SPEEDUP)
    assert set(flown.errors) == {"alpha", "bravo", "charlie"}
    assert "heartbeat" in flown.errors["bravo"].lower()
    for name in ("alpha", "charlie"):
        result = flown.result(name)
        assert result.upload is not None and result.upload.verified
        assert result.flight is None
        assert "not started: bravo failed" in flown.errors[name]


def _connection(url: str):
    from gcs_planner.app.vehicle import Connection

    return Connection(url, heartbeat_s=2.0, transfer_s=5.0)


@pytest.mark.slow
def test_ready_to_fly_waits_for_the_position_estimate_arming_needs(sim_udp, gcs):
    """ArduPilot's EKF_STATUS_REPORT (asked for) says when it has an absolute position; the
    fleet's departure clock starts only then, and the ARM that follows is accepted at once."""
    import time

    from gcs_planner.link.flight import arm_when_ready, wait_ready_to_fly
    from gcs_planner.mission import Firmware
    from gcs_planner.testing import FAST_PROFILES as FAST

    vehicle, _, url = sim_udp(FAST[Firmware.ARDUPILOT], prearm_s=2.0, boot_s=0.2,
                              position_s=0.1)
    link = gcs(url)  # the simulator boots on the first message it gets from us
    started = time.monotonic()
    wait_ready_to_fly(link, ekf_wait_s=0.5, timeout_s=10.0)
    assert time.monotonic() - started >= 1.5  # not on the position alone (sent from boot)
    with link.subscribe("STATUSTEXT") as texts:
        before = time.monotonic()
        arm_when_ready(link, texts, timeout_s=5.0)
        assert time.monotonic() - before < 0.5
    assert vehicle.armed
