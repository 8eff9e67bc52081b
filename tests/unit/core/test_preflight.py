"""The pre-flight judge on plain vehicle states: each rule refuses with the measured value."""

from __future__ import annotations

import dataclasses
import math

import pytest

from gcs_planner.errors import InputError
from gcs_planner.preflight import (
    Action,
    PreflightLimits,
    VehicleState,
    Verdict,
    judge,
)

READY = VehicleState(
    system=1, component=1, autopilot="ARDUPILOTMEGA", mav_type=2, mav_type_name="QUADROTOR",
    armed=False, mode="STABILIZE", system_status="STANDBY", in_air=False,
    landed_state="ON_GROUND", gps_fix=3, satellites=10, lat_deg=46.06, lon_deg=-29.94,
    alt_amsl_m=1417.0, relative_alt_m=0.0, home=(46.06, -29.94, 1417.0), battery_pct=100.0,
    voltage_v=12.6, ekf_ok=True, ekf_note="healthy", mission_current=0)


def verdicts(state: VehicleState, action: Action, **kw) -> dict[str, Verdict]:
    return {c.name: c.verdict for c in judge(state, action, **kw).checks}


def refusal(state: VehicleState, action: Action, **kw) -> str:
    err = judge(state, action, **kw).refusal()
    assert isinstance(err, InputError)
    return str(err)


def test_a_ready_vehicle_passes_every_check_for_a_flight():
    pre = judge(READY, Action.FLY, airframe="copter", ground_at_home_m=1416.0)
    assert pre.failures == () and pre.refusal() is None
    assert {c.name for c in pre.checks} >= {"armed", "airframe", "home", "gps", "ekf",
                                            "battery", "gcs id"}


@pytest.mark.parametrize("action", [Action.UPLOAD, Action.CLEAR, Action.FLY, Action.ARM,
                                    Action.PARAM_SET, Action.SET_CURRENT])
def test_an_armed_vehicle_refuses_mission_changes_naming_its_mode_and_item(action):
    flying = dataclasses.replace(READY, armed=True, mode="AUTO", in_air=True,
                                 mission_current=7)
    line = refusal(flying, action)
    assert "'armed'" in line and "ARMED in AUTO" in line and "item 7" in line
    assert "--takeover 7" in line and "\n" not in line


def test_in_the_air_but_disarmed_still_counts_as_flying():
    falling = dataclasses.replace(READY, armed=False, in_air=True)
    assert verdicts(falling, Action.UPLOAD)["armed"] is Verdict.FAIL


def test_takeover_only_of_the_item_the_vehicle_flies():
    flying = dataclasses.replace(READY, armed=True, mode="AUTO", in_air=True,
                                 mission_current=7)
    assert verdicts(flying, Action.UPLOAD, takeover_item=7)["armed"] is Verdict.WARN
    line = refusal(flying, Action.UPLOAD, takeover_item=6)
    assert "names item 6, but the vehicle flies item 7" in line


@pytest.mark.parametrize("action", [Action.MODE, Action.DISARM, Action.STATUS])
def test_mode_and_disarm_are_allowed_on_a_flying_vehicle(action):
    flying = dataclasses.replace(READY, armed=True, in_air=True)
    assert judge(flying, action).refusal() is None


def test_an_airframe_mismatch_is_refused_naming_the_mav_type():
    plane = dataclasses.replace(READY, mav_type=1, mav_type_name="FIXED_WING")
    line = refusal(plane, Action.FLY, airframe="copter")
    assert "'airframe'" in line and "FIXED_WING (MAV_TYPE 1, plane)" in line
    assert "plans for a copter" in line
    assert verdicts(plane, Action.FLY)["airframe"] is Verdict.SKIP  # no request: no rule


def test_a_home_1364_m_below_the_dem_is_refused_naming_both_altitudes():
    low = dataclasses.replace(READY, home=(46.06, -29.94, 53.0))
    line = refusal(low, Action.FLY, ground_at_home_m=1417.0)
    assert "'home'" in line and "53.0 m AMSL" in line and "1417.0 m" in line
    assert "-1364.0 m" in line


def test_the_home_tolerance_is_the_stated_one():
    off = dataclasses.replace(READY, home=(46.06, -29.94, 1437.0))
    assert verdicts(off, Action.FLY, ground_at_home_m=1417.0)["home"] is Verdict.OK
    strict = PreflightLimits(home_tolerance_m=19.9)
    assert verdicts(off, Action.FLY, ground_at_home_m=1417.0,
                    limits=strict)["home"] is Verdict.FAIL
    # off the DEM or no home at all: not proven, refused before a flight
    assert verdicts(off, Action.FLY, ground_at_home_m=math.nan)["home"] is Verdict.FAIL
    homeless = dataclasses.replace(READY, home=None)
    assert verdicts(homeless, Action.FLY, ground_at_home_m=math.nan)["home"] is Verdict.FAIL
    # an upload only warns: its mission does not fly yet
    assert verdicts(off, Action.UPLOAD, ground_at_home_m=1417.0,
                    limits=strict)["home"] is Verdict.WARN


@pytest.mark.parametrize("fix, verdict", [(None, Verdict.FAIL), (0, Verdict.FAIL),
                                          (1, Verdict.FAIL), (2, Verdict.FAIL),
                                          (3, Verdict.OK), (6, Verdict.OK)])
def test_a_flight_needs_a_3d_fix(fix, verdict):
    assert verdicts(dataclasses.replace(READY, gps_fix=fix), Action.FLY)["gps"] is verdict


def test_no_fix_is_named_with_its_fix_type():
    line = refusal(dataclasses.replace(READY, gps_fix=1, satellites=3), Action.ARM)
    assert "'gps'" in line and "fix_type 1" in line and "3 satellites" in line


def test_an_unhealthy_ekf_is_refused_with_its_reason():
    bad = dataclasses.replace(READY, ekf_ok=False, ekf_note="no horizontal position (flags 0xa7)")
    assert "no horizontal position" in refusal(bad, Action.FLY)
    assert judge(bad, Action.UPLOAD).refusal() is None


def test_a_low_battery_is_refused_against_the_stated_floor():
    low = dataclasses.replace(READY, battery_pct=22.0, voltage_v=10.9)
    line = refusal(low, Action.FLY)
    assert "'battery'" in line and "22 %" in line and "at least 30 %" in line
    assert judge(low, Action.FLY, limits=PreflightLimits(battery_min_pct=20)).refusal() is None
    unknown = dataclasses.replace(READY, battery_pct=None)
    assert verdicts(unknown, Action.FLY)["battery"] is Verdict.WARN


def test_our_gcs_id_already_on_the_link_is_refused_and_a_free_one_named():
    shared = dataclasses.replace(READY, other_gcs=(255,))
    line = refusal(shared, Action.UPLOAD)
    assert "system id 255" in line and "--gcs-sysid 254" in line
    assert verdicts(shared, Action.STATUS)["gcs id"] is Verdict.WARN


def test_waiting_is_worth_it_only_for_checks_a_booting_vehicle_passes():
    booting = dataclasses.replace(READY, gps_fix=1, ekf_ok=False, home=None)
    assert judge(booting, Action.FLY, ground_at_home_m=math.nan).waiting
    armed_too = dataclasses.replace(booting, armed=True)
    assert not judge(armed_too, Action.FLY, ground_at_home_m=math.nan).waiting


def test_limits_are_checked_at_the_door_naming_the_request_key():
    with pytest.raises(InputError, match="constraints.battery_min_pct"):
        PreflightLimits(battery_min_pct=120)
    with pytest.raises(InputError, match="constraints.home_tolerance_m"):
        PreflightLimits(home_tolerance_m=math.inf)


def test_json_lists_every_check():
    pre = judge(READY, Action.FLY)
    data = pre.to_json()
    assert [d["check"] for d in data] == [c.name for c in pre.checks]
    assert all(set(d) == {"check", "verdict", "measured", "required"} for d in data)
    state = READY.to_json()
    assert state["armed"] is False and state["home"]["alt_amsl_m"] == 1417.0


def test_a_wrong_home_is_not_waited_for_but_a_missing_one_is():
    wrong = dataclasses.replace(READY, home=(46.06, -29.94, 53.0))
    assert not judge(wrong, Action.FLY, ground_at_home_m=1417.0).waiting
    missing = dataclasses.replace(READY, home=None)
    assert judge(missing, Action.FLY, ground_at_home_m=math.nan).waiting
