"""The flown track layer: its distance from the plan, its colour bands, its summary (the
outcome's lowest AGL and where), and the page ``fly --track`` writes, checked before any
flight."""

from __future__ import annotations

import json
import math
import re

import pytest

from gcs_planner.app.track_map import check_track_output
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.link.flight.state import Position
from gcs_planner.mapview.track import (
    BAND_COLOURS,
    agl_bands,
    max_deviation,
    summarize,
    track_extra,
)

M_PER_DEG = math.pi / 180.0 * 6371008.8


def test_the_deviation_is_the_farthest_position_from_the_planned_segments():
    path = [(46.0, -30.0), (46.0, -29.99)]  # a leg due east
    north_100 = 100.0 / M_PER_DEG
    positions = [Position(0, 46.0, -30.0, 500), Position(1, 46.0 + north_100, -29.995, 500),
                 Position(2, 46.0 - north_100 / 2, -29.992, 500)]
    far, at = max_deviation(positions, path)
    assert far == pytest.approx(100.0, abs=0.01) and at == (46.0 + north_100, -29.995)
    # beyond the end of the path: the distance to its last vertex
    east_past = 0.01 + 30.0 / (M_PER_DEG * math.cos(math.radians(46.0)))
    far, _ = max_deviation([Position(0, 46.0, -30.0 + east_past, 500)], path)
    assert far == pytest.approx(30.0, abs=0.01)
    assert math.isnan(max_deviation([], path)[0]) and max_deviation(positions, [])[1] is None


def test_the_bands_run_from_the_ground_to_twice_the_required_clearance():
    bands = agl_bands(40.0)
    assert len(bands) == len(BAND_COLOURS)
    assert bands[0]["from"] is None and bands[-1]["to"] is None
    assert [b["to"] for b in bands[:-1]] == [10.0 * (i + 1) for i in range(len(bands) - 1)]
    starts = [b["from"] for b in bands]
    assert 40.0 in starts and bands[starts.index(40.0)]["colour"] == BAND_COLOURS[4]


def test_the_summary_carries_the_outcomes_lowest_agl_and_where_it_was_flown():
    positions = [Position(10.0, 46.0, -30.0, 500, 0.2), Position(11.5, 46.001, -30.0, 520, 50.0),
                 Position(13.0, 46.002, -30.0, 530, 33.25), Position(20.5, 46.003, -30.0, 540,
                                                                      70.0),
                 Position(21.0, 46.004, -30.0, 100, math.nan)]
    summary = summarize(positions, outcome="flown to the end", ended_well=True,
                        reached=(1, 2, 3), items=4, lowest_agl_m=33.25,
                        path=[(46.0, -30.0), (46.004, -30.0)])
    assert summary.lowest_at == (46.002, -30.0) and summary.duration_s == 11.0
    assert summary.max_deviation_m == pytest.approx(0.0, abs=1e-6)
    extra = track_extra(positions, summary, required_m=30.0)
    doc = json.loads(json.dumps(extra.data))
    assert extra.name == "track" and "extra-track" in extra.script
    assert doc["summary"]["lowest_agl_m"] == 33.25
    assert doc["summary"]["track_lowest_agl_m"] == 0.2  # the takeoff, not en route
    assert doc["band"] == [0, 6, 4, 7, -1]  # 7.5 m bands; the last is off our DEM
    assert doc["agl"][-1] is None and doc["lat"] == [p.lat_deg for p in positions]


def test_the_track_path_is_checked_before_anything_is_planned_or_sent(tmp_path, capsys):
    with pytest.raises(InputError, match="--track"):
        check_track_output(tmp_path / "track.png")
    with pytest.raises(InputError, match="--track"):
        check_track_output(tmp_path / "missing" / "track.html")
    check_track_output(tmp_path / "track.html")
    request = tmp_path / "req.toml"
    request.write_text("[route]\nstart = { lat = 46.06, lon = -29.94, alt_m = 40 }\n"
                       "goal = { lat = 46.10, lon = -29.90, alt_m = 40 }\n")
    code = main(["fly", str(request), "--connect", "udpout:127.0.0.1:9", "--track",
                 str(tmp_path / "nowhere" / "t.html")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--track" in err[0]
    assert re.search(r"nowhere", err[0]) and list(tmp_path.iterdir()) == [request]


def test_a_fleet_flight_refuses_track_and_map_before_anything_is_sent(tmp_path, capsys):
    from gcs_planner.app.plan import demo_request_path

    fleet = demo_request_path().parent / "fleet.toml"
    for flags, named in ((["--track", str(tmp_path / "t.html")], "--track"),
                         (["--map"], "--map")):
        code = main(["fly", str(fleet), *flags])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and named in err[0] and "single" in err[0]
    assert list(tmp_path.iterdir()) == []
