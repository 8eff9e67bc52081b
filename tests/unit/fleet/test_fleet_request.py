"""Fleet requests: the shipped fleet, each vehicle as a whole request, refusals by name."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs_planner.errors import InputError
from gcs_planner.fleet.request import FleetRequest, load_any, load_fleet, parse_fleet
from gcs_planner.mission import Firmware
from gcs_planner.request import MissionRequest

FLEET = Path(__file__).resolve().parents[3] / "missions" / "fleet.toml"


def _fleet(**extra) -> dict:
    data = {
        "fleet": {"separation_m": 80, "vertical_separation_m": 25},
        "vehicles": [
            {"name": "a", "start": {"lat": 46.06, "lon": -29.94},
             "goal": {"lat": 46.10, "lon": -29.90}},
            {"name": "b", "start": {"lat": 46.10, "lon": -29.94},
             "goal": {"lat": 46.06, "lon": -29.90}, "speed_m_s": 12, "firmware": "px4",
             "seed": 7, "connection": "udpout:127.0.0.1:14999"},
        ],
        "planner": {"seed": 3, "agents": 10},
        "mission": {"speed_m_s": 9},
    }
    data.update(extra)
    return data


def test_shipped_fleet_has_three_named_vehicles_with_connections():
    fleet = load_fleet(FLEET)
    assert [v.name for v in fleet.vehicles] == ["alpha", "bravo", "charlie"]
    assert [v.request.name for v in fleet.vehicles] == ["fleet-alpha", "fleet-bravo",
                                                        "fleet-charlie"]
    assert all(v.connection for v in fleet.vehicles)
    assert fleet.vehicle("charlie").request.mission.cruise_speed_m_s == 8
    assert fleet.vehicle("alpha").request.mission.cruise_speed_m_s == 10
    assert fleet.separation.horizontal_m == 100 and fleet.separation.vertical_m == 60


def test_load_any_tells_a_fleet_from_a_single_request():
    assert isinstance(load_any(FLEET), FleetRequest)
    assert isinstance(load_any(FLEET.parent / "demo.toml"), MissionRequest)


def test_vehicle_keys_replace_the_shared_ones_and_overrides_win(tmp_path):
    fleet = parse_fleet(_fleet(), source=tmp_path / "f.toml",
                        overrides={"planner.agents": 12})
    a, b = (v.request for v in fleet.vehicles)
    assert (a.planner.seed, b.planner.seed) == (3, 7)
    assert (a.mission.cruise_speed_m_s, b.mission.cruise_speed_m_s) == (9, 12)
    assert (a.mission.firmware, b.mission.firmware) == (Firmware.ARDUPILOT, Firmware.PX4)
    assert a.planner.agents == b.planner.agents == 12
    assert fleet.vehicles[1].connection == "udpout:127.0.0.1:14999"
    assert fleet.separation.horizontal_m == 80 and fleet.separation.vertical_m == 25
    assert (fleet.separation.time_margin_s, fleet.separation.time_margin_pct) == (10, 1)


@pytest.mark.parametrize(("change", "field", "words"), [
    (lambda d: d["vehicles"][1].update(colour="red"), "vehicles[1].colour", "unknown key"),
    (lambda d: d["vehicles"][0]["start"].update(lat=123), "vehicles[0].start.lat", ""),
    (lambda d: d["vehicles"][1].update(name="a"), "vehicles[1].name", "used twice"),
    (lambda d: d["vehicles"][0].pop("name"), "vehicles[0].name", "needs a name"),
    (lambda d: d["vehicles"][0].update(name="a b"), "vehicles[0].name", "letters"),
    (lambda d: d["vehicles"][1].update(speed_m_s=0), "vehicles[1].speed_m_s", ""),
    (lambda d: d["vehicles"][1].update(firmware="betaflight"), "vehicles[1].firmware", ""),
    (lambda d: d["vehicles"][0].pop("goal"), "vehicles[0]", "both start and goal"),
    (lambda d: d["fleet"].update(separation_m=0), "fleet.separation_m", "> 0"),
    (lambda d: d["fleet"].update(vertical_separation_m=-5), "fleet.vertical_separation_m",
     "> 0"),
    (lambda d: d["fleet"].update(time_margin_s=1e6), "fleet.time_margin_s", "<= 600"),
    (lambda d: d["fleet"].update(spacing=3), "fleet.spacing", "unknown key"),
    (lambda d: d.update(route={"start": {"lat": 46, "lon": -29}}), "route", "unknown key"),
    (lambda d: d.update(vehicles=[]), "vehicles", "one or more"),
    (lambda d: d["mission"].update(speed_m_s=-1), "mission.speed_m_s", ""),
])
def test_bad_fleets_are_refused_by_name(tmp_path, change, field, words):
    data = _fleet()
    change(data)
    with pytest.raises(InputError) as err:
        parse_fleet(data, source=tmp_path / "f.toml")
    assert err.value.field == field
    assert words in err.value.message
    assert str(tmp_path / "f.toml") in str(err.value)


def test_a_single_request_is_not_a_fleet(tmp_path):
    with pytest.raises(InputError, match="no \\[\\[vehicles\\]\\]"):
        load_fleet(FLEET.parent / "demo.toml")
