"""The application layer the CLI calls: app.files, app.vehicle, app.simulate, app.terrain,
and terrain.interp."""

from __future__ import annotations

import numpy as np
import pytest
from mission_samples import ridge_mission, write_ridge_hgt

from gcs_planner.app import files, simulate, terrain, vehicle
from gcs_planner.errors import InputError, OperationError
from gcs_planner.mission import save_mission
from gcs_planner.terrain.interp import bilinear


@pytest.fixture(scope="module")
def ridge_hgt(tmp_path_factory):
    return write_ridge_hgt(tmp_path_factory.mktemp("dem"))


def test_unsafe_check_is_a_verdict_raised_as_one_operation_error(tmp_path, ridge_hgt):
    path = tmp_path / "ridge.plan"
    save_mission(ridge_mission(), path)
    result = files.check(path, ridge_hgt, clearance_m=30.0, vertical_error_m=5.0)
    assert result.verdict == "unsafe" and result.offending and result.required_m == 35.0
    with pytest.raises(OperationError, match=r"ridge.plan: unsafe: .* below 35 m \(30 m \+ 5 m"):
        result.raise_if_unsafe()


def test_show_without_dem_has_amsl_and_no_ground_values(tmp_path):
    path = tmp_path / "ridge.plan"
    save_mission(ridge_mission(), path)
    view = files.show(path)
    assert view.terrain is None and len(view.items) == len(view.mission.items)
    assert all(v.leg_min_clearance_m is None and np.isnan(v.agl_m) for v in view.items)
    assert [v.wire_seq for v in view.items] == [i.seq + view.seq_offset
                                               for i in view.mission.items]


def test_convert_refuses_to_overwrite_its_input(tmp_path):
    path = tmp_path / "ridge.plan"
    save_mission(ridge_mission(), path)
    with pytest.raises(InputError, match="output is the input file"):
        files.convert(path, path)


def test_download_refuses_an_unwritable_suffix_before_connecting(tmp_path):
    with pytest.raises(InputError, match="expected a .waypoints or .plan file"):
        vehicle.download(vehicle.Connection("udpout:127.0.0.1:9"), tmp_path / "x.csv")


def test_sim_config_names_the_option_of_a_bad_dem(tmp_path):
    with pytest.raises(InputError, match="field 'dem'"):
        simulate.sim_config("ardupilot", dem=tmp_path / "missing.tif")


def test_height_answer_says_outside(ridge_hgt):
    assert terrain.height(ridge_hgt, 0.0, 0.0)["status"] == "outside"


def test_bilinear_returns_posts_exactly_clamps_edges_and_keeps_nan():
    h = np.array([[1.0, 2.0, 4.0], [3.0, 5.0, np.nan]])
    assert bilinear(h, 1.0, 0.0) == 3.0 and bilinear(h, -5.0, -1.0) == 1.0
    assert bilinear(h, 0.5, 0.5) == 2.75
    assert np.isnan(bilinear(h, 0.5, 1.5)) and np.isnan(bilinear(h, np.nan, 0.0))
