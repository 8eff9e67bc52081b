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
