"""``plan`` and ``demo`` as a user runs them: files, JSON, exit codes, one-line errors."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.cli import main

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
DEMO_ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
"""


def request(tmp_path, extra="", text=DEMO_ROUTE):
    path = tmp_path / "req.toml"
    path.write_text(text + extra)
    return path


def test_plan_writes_the_requested_files_and_reports_json(tmp_path, capsys):
    out, plan = tmp_path / "a.waypoints", tmp_path / "a.plan"
    code = main(["--quiet", "plan", str(request(tmp_path)), "--out", str(out),
                 "--plan-json", str(plan), "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["feasible"] and result["min_clearance_m"] >= 30.0
    assert result["files"] == [str(out), str(plan)]
    assert out.read_text().startswith("QGC WPL 110\n")
    assert json.loads(plan.read_text())["fileType"] == "Plan"


def test_flags_override_the_request(tmp_path, capsys):
    code = main(["--quiet", "plan", str(request(tmp_path)), "--json", "--clearance", "35",
                 "--firmware", "px4", "--geojson", str(tmp_path / "a.geojson")])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["required_clearance_m"] == 35.0 and result["min_clearance_m"] >= 35.0
    assert json.loads((tmp_path / "a.geojson").read_text())["type"] == "FeatureCollection"


@pytest.mark.parametrize("extra, code, needle", [
    ("[planner]\nsed = 1\n", 2, "planner.sed"),
    ("[terrain]\ndem = 'missing.hgt'\n", 2, "missing.hgt"),
    ("[constraints]\nmax_climb_deg = 1.0\n", 1, "unsafe"),
])
def test_bad_requests_and_unsafe_plans_exit_non_zero_and_write_nothing(tmp_path, capsys,
                                                                      extra, code, needle):
    text = DEMO_ROUTE.replace("[planner]\niterations = 120\n", "") + extra
    out = tmp_path / "x.waypoints"
    assert main(["--quiet", "plan", str(request(tmp_path, text=text)), "--out", str(out)]) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not out.exists() and not (tmp_path / "out").exists()


def test_start_outside_the_dem_names_the_point(tmp_path, capsys):
    text = DEMO_ROUTE.replace("lat = 46.06, lon = -29.94", "lat = 47.5, lon = -29.94")
    assert main(["--quiet", "plan", str(request(tmp_path, text=text))]) == 2
    err = capsys.readouterr().err
    assert "47.5" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_demo_plans_uploads_verifies_and_flies_to_the_end(tmp_path, capsys):
    code = main(["--quiet", "demo", "--out-dir", str(tmp_path), "--speedup", "400", "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["upload"]["verified"] is True
    assert result["flight"]["reached"] == list(range(1, result["mission_items"]))  # LAND: none
    assert result["flight"]["landed"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.geojson", "demo.plan",
                                                          "demo.waypoints"]


def test_python_m_lists_every_command_with_one_line_each():
    help_text = subprocess.run([sys.executable, "-m", "gcs_planner", "--help"], check=True,
                               capture_output=True, text=True).stdout
    for command in ("plan", "fly", "demo", "bench", "terrain", "show", "check", "convert",
                    "upload", "download", "clear", "sim", "plot"):
        assert f"    {command} " in help_text


def test_goal_below_ground_is_bad_input_naming_the_goal(tmp_path, capsys):
    text = DEMO_ROUTE.replace("goal = { lat = 46.10, lon = -29.90, alt_m = 40 }",
                              'goal = { lat = 46.10, lon = -29.90, alt_m = 100, alt_ref = "amsl" }')
    assert main(["--quiet", "plan", str(request(tmp_path, text=text))]) == 2
    err = capsys.readouterr().err.strip()
    assert "goal" in err and "below" in err and len(err.splitlines()) == 1


def _fast_sim(sim_udp, lat=46.06, lon=-29.94):
    """An ArduPilot-profile simulator standing at (lat, lon) on the default tile."""
    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    fast = ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0)
    home = Home.from_deg(lat, lon, round(default_dem().height_at(lat, lon), 2))
    # its ground is the DEM (as SITL's follows served terrain): the route descends below home
    return sim_udp(fast, speedup=400.0, position_s=0.05, home=home, terrain=default_dem())


@pytest.mark.slow
def test_fly_follows_the_flight_on_a_simulator_until_the_last_item(tmp_path, capsys, sim_udp):
    _, _, connection = _fast_sim(sim_udp)
    code = main(["--quiet", "fly", str(request(tmp_path)), "--connect", connection, "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["upload"]["verified"]
    assert result["flight"]["reached"][-1] == result["mission_items"] - 1  # then it landed
    assert result["flight"]["landed"]


@pytest.mark.slow
def test_fly_refuses_a_vehicle_whose_way_to_the_start_is_unsafe_before_sending_anything(
        tmp_path, capsys, sim_udp):
    vehicle, _, connection = _fast_sim(sim_udp, lat=46.12, lon=-29.94)  # mountains between
    code = main(["--quiet", "fly", str(request(tmp_path)), "--connect", connection])
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2 and "pre-flight check 'transit' failed" in line, line
    assert "m from the vehicle to item 3: lowest clearance -" in line and "--force" in line
    assert vehicle.mission == () and not vehicle.armed


@pytest.mark.slow
def test_fly_force_flies_an_unsafe_transit_after_naming_it(tmp_path, capsys, sim_udp):
    # 56 m north the ground is higher: the takeoff's absolute altitude tops out below 30 m
    _, _, connection = _fast_sim(sim_udp, lat=46.0605, lon=-29.94)
    code = main(["--quiet", "fly", str(request(tmp_path)), "--connect", connection, "--force",
                 "--json"])
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert code == 0 and result["flight"]["landed"], captured.err
    warned = [line for line in captured.err.splitlines() if "--force: flying an unsafe" in line]
    assert warned and re.search(r"transit of 56 m from the vehicle to item 3: lowest clearance "
                                r"\d+\.\d m at 46\.060500, -29\.940000", warned[0])
    transit = next(c for c in result["preflight"] if c["check"] == "transit")
    assert transit["verdict"] == "warn"


@pytest.mark.parametrize("text, field", [
    ("[route]\nstart = { lat = 95, lon = 0 }\ngoal = { lat = 46.1, lon = -29.9 }\n",
     "route.start.lat"),
    (DEMO_ROUTE.replace("alt_m = 40 }\ngoal", "alt_m = 10 }\ngoal"), "route.start"),
    ("[terrain]\npaper = 'simple'\n[route]\nstart = { x = -1e9, y = 0, z = 0 }\n",
     "route.start"),
    (DEMO_ROUTE + "seed = -3\n", "planner.seed"),
    (DEMO_ROUTE + "agents = 100000000\n", "planner.agents"),
    (DEMO_ROUTE + "[mission]\ntakeoff_alt_m = 1e9\n", "mission.takeoff_alt_m"),
    (DEMO_ROUTE + "[mission]\nspeed_m_s = 1e-9\n", "mission.speed_m_s"),
    (DEMO_ROUTE + "[mission]\nacceptance_radius_m = 5000\n", "mission.acceptance_radius_m"),
])
def test_bad_points_and_options_name_the_request_key(tmp_path, capsys, text, field):
    path = request(tmp_path, text=text)
    assert main(["--quiet", "plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path}: field '{field}'" in err


def test_unsafe_plan_with_json_prints_the_verdict_as_json(tmp_path, capsys):
    text = DEMO_ROUTE + "[constraints]\nmax_climb_deg = 1.0\n"
    assert main(["--quiet", "plan", str(request(tmp_path, text=text)), "--json"]) == 1
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert result["feasible"] is False and "climb" in result["reason"]
    assert result["files"] == [] and "unsafe" in captured.err


def test_global_flags_also_work_after_the_subcommand(tmp_path, capsys):
    assert main(["plan", str(request(tmp_path)), "-q", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["feasible"] is True


@pytest.mark.slow
def test_dem_vertical_error_is_planned_for_reported_and_checked(tmp_path, capsys):
    out = tmp_path / "e.waypoints"
    code = main(["--quiet", "plan", str(request(tmp_path, "[terrain]\nvertical_error_m = 8\n")),
                 "--json", "--out", str(out)])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["vertical_error_m"] == 8.0 and result["required_clearance_m"] == 38.0
    assert result["min_clearance_m"] >= 38.0
    assert main(["--quiet", "plan", str(request(tmp_path)), "--vertical-error", "8"]) == 0
    text = capsys.readouterr().out
    assert "required 38 m" in text and "(30 m + 8 m)" in text
    # 40 m AGL endpoints cannot prove 30 m + 12 m: refused by name
    capsys.readouterr()
    assert main(["--quiet", "plan", str(request(tmp_path)), "--vertical-error", "12"]) == 2
    assert "below the required clearance of 42 m" in capsys.readouterr().err
    dem = str(MISSIONS.parent / "terrain" / "default_N46W030.tif")
    assert main(["--quiet", "check", str(out), "--dem", dem, "--clearance", "30",
                 "--vertical-error", "8"]) == 0
    low = result["min_clearance_m"]
    capsys.readouterr()
    assert main(["--quiet", "check", str(out), "--dem", dem, "--clearance", "30",
                 "--vertical-error", f"{low - 30 + 0.01:.2f}", "--json"]) == 1
    checked = json.loads(capsys.readouterr().out)
    assert checked["verdict"] == "unsafe" and checked["vertical_error_m"] > 8


@pytest.mark.parametrize("argv, field", [
    (["--agents", "500", "--iterations", "100000", "--planes", "201"],
     "planner.agents x planner.iterations x planner.planes"),
])
def test_a_plan_that_would_run_for_hours_is_refused_before_it_starts(tmp_path, capsys, argv,
                                                                     field):
    code = main(["--quiet", "plan", str(request(tmp_path)), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert f"field '{field}': planning (500 agents x 100000 iterations x 201 planes) should " \
           "take about 5 h 35 min on 2 cores, more than the 2 h 00 min allowed" in err


def test_timeouts_are_bounded(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["plan", str(request(tmp_path)), "--upload", "udpout:127.0.0.1:9",
              "--timeout", "1e300"])
    assert exit_.value.code == 2
    assert "argument --timeout: must be a number of seconds in (0, 600], got 1e300" in \
        capsys.readouterr().err


def test_outputs_are_all_or_nothing(tmp_path, capsys):
    kept = tmp_path / "k.waypoints"
    kept.write_text("the operator's file\n")
    code = main(["--quiet", "plan", str(request(tmp_path)), "--out", str(kept),
                 "--plan-json", str(tmp_path / "missing" / "x.plan")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert f"{tmp_path / 'missing' / 'x.plan'}: field '--plan-json': folder " in err
    assert "does not exist" in err
    assert kept.read_text() == "the operator's file\n"
    assert not (tmp_path / "missing").exists()


def test_only_the_default_out_folder_is_created(tmp_path, capsys):
    code = main(["--quiet", "plan", str(request(tmp_path)), "--json"])
    assert code == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert {Path(f).parent for f in files} == {tmp_path / "out"}
    code = main(["--quiet", "plan", str(request(tmp_path)), "--out",
                 str(tmp_path / "a" / "b" / "x.waypoints")])
    assert code == 2 and not (tmp_path / "a").exists()
    assert "folder" in capsys.readouterr().err


@pytest.mark.parametrize("out", ["README.md/x.waypoints", "/proc/x/y.waypoints"])
def test_an_output_below_a_file_or_in_an_unwritable_place_is_one_line(tmp_path, capsys, out):
    (tmp_path / "README.md").write_text("a file, not a folder\n")
    target = out if out.startswith("/") else str(tmp_path / out)
    code = main(["--quiet", "plan", str(request(tmp_path)), "--out", target])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith(f"error: {target}: ")
    assert "is not a folder" in err or "does not exist" in err


def test_a_takeoff_above_the_ceiling_is_unsafe_and_not_written(tmp_path, capsys):
    out = tmp_path / "t.waypoints"
    extra = "[constraints]\nceiling_agl_m = 400\n[mission]\ntakeoff_alt_m = 600\n"
    code = main(["--quiet", "plan", str(request(tmp_path, extra)), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and not out.exists()
    assert "takeoff leg 0 (seq 1->3): height above ground 600.0 m exceeds 400 m" in err


def test_plan_and_check_number_the_legs_alike(tmp_path, capsys):
    out = tmp_path / "d.waypoints"
    assert main(["--quiet", "plan", str(request(tmp_path)), "--out", str(out), "--json"]) == 0
    planned = [(leg["leg"], leg["from_seq"], leg["to_seq"])
               for leg in json.loads(capsys.readouterr().out)["legs"]]
    dem = Path(__file__).resolve().parents[2] / "terrain" / "default_N46W030.tif"
    assert main(["check", str(out), "--dem", str(dem), "--json"]) == 0
    checked = [(leg["leg"], leg["from_seq"], leg["to_seq"])
               for leg in json.loads(capsys.readouterr().out)["legs"]]
    assert planned == checked and planned[0] == (0, 1, 3)
