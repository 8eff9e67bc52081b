"""Mission files by name: the reader or writer picked by suffix or content."""

from __future__ import annotations

import pytest
from mission_samples import assert_missions_equal, sample_mission

from gcs_planner.errors import InputError
from gcs_planner.mission import Firmware, load_mission, save_mission


@pytest.mark.parametrize("suffix", [".waypoints", ".txt", ".plan"])
def test_save_then_load_by_suffix(tmp_path, suffix):
    mission = sample_mission(Firmware.PX4)
    path = tmp_path / f"m{suffix}"
    save_mission(mission, path)
    back = load_mission(path, firmware=Firmware.PX4)
    assert_missions_equal(mission, back, nan_as_zero=suffix != ".plan",
                          header=suffix == ".plan")


def test_unknown_suffix_is_sniffed_on_read_and_refused_on_write(tmp_path):
    plan = tmp_path / "m.plan"
    save_mission(sample_mission(), plan)
    odd = tmp_path / "mission.json"
    odd.write_bytes(plan.read_bytes())
    assert load_mission(odd).firmware is Firmware.ARDUPILOT
    with pytest.raises(InputError, match="unknown mission format '.kml'"):
        save_mission(sample_mission(), tmp_path / "m.kml")
    with pytest.raises(InputError, match="cannot read"):
        load_mission(tmp_path / "missing.waypoints")


def test_firmware_option_overrides_a_plan(tmp_path):
    path = tmp_path / "m.plan"
    save_mission(sample_mission(Firmware.ARDUPILOT), path)
    assert load_mission(path, firmware=Firmware.PX4).firmware is Firmware.PX4


def test_geojson_is_export_only_by_suffix_and_by_content(tmp_path):
    geojson = tmp_path / "m.geojson"
    save_mission(sample_mission(), geojson)
    with pytest.raises(InputError) as info:
        load_mission(geojson)
    assert str(info.value) == (f"{geojson}: GeoJSON is export-only: convert from .waypoints "
                               "or .plan")
    renamed = tmp_path / "m.json"  # sniffed as JSON, recognised as GeoJSON, not a bad .plan
    renamed.write_bytes(geojson.read_bytes())
    with pytest.raises(InputError, match="GeoJSON is export-only") as info:
        load_mission(renamed)
    assert info.value.path == str(renamed) and "fileType" not in str(info.value)


@pytest.mark.parametrize("suffix", [".waypoints", ".plan", ".geojson"])
def test_saving_below_a_file_names_the_output(tmp_path, suffix):
    (tmp_path / "README.md").write_text("a file, not a folder")
    target = tmp_path / "README.md" / f"x{suffix}"
    with pytest.raises(InputError) as info:
        save_mission(sample_mission(), target)
    assert str(info.value) == f"{target}: cannot write here: Not a directory"
