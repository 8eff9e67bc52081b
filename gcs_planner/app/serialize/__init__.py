"""Every ``--json`` document and JSON report (one function per schema, each docstring
listing its keys), one submodule per subject, and the text they are written as (``text``).

Imports of the library are made inside the functions that need them, so the CLI can load
this package at start-up. Values stay as the domain objects hold them; ``to_text`` turns NaN
and infinities (no ground data, an unbounded value) into null.
"""

from gcs_planner.app.serialize.fence import (
    fence_armed_json,
    fence_zones_json,
    list_clear_json,
    list_download_json,
    list_upload_json,
    rally_points_json,
)
from gcs_planner.app.serialize.files import check_json, convert_json, show_json
from gcs_planner.app.serialize.keys import key_json, key_list_json, signed_json
from gcs_planner.app.serialize.plan import (
    fleet_json,
    limits_json,
    pair_json,
    plan_json,
    plane_json,
    schedule_json,
    survey_json,
    table1_json,
    zones_json,
)
from gcs_planner.app.serialize.terrain import dem_json, height_json, served_json
from gcs_planner.app.serialize.text import JsonObject, finite, to_text, write_json
from gcs_planner.app.serialize.vehicle import (
    backups_json,
    clear_json,
    command_json,
    download_json,
    param_entry,
    param_json,
    param_load_json,
    param_save_json,
    param_set_json,
    param_show_json,
    status_json,
    upload_json,
)

__all__ = ["JsonObject", "to_text", "write_json", "finite", "plan_json", "zones_json",
           "plane_json", "limits_json", "fleet_json", "schedule_json", "pair_json",
           "show_json", "check_json", "convert_json", "dem_json", "height_json",
           "served_json", "upload_json", "download_json", "clear_json", "status_json",
           "command_json", "param_json", "param_entry", "param_set_json", "param_show_json",
           "param_save_json", "param_load_json", "backups_json", "table1_json",
           "fence_zones_json", "rally_points_json", "list_upload_json", "list_download_json",
           "list_clear_json", "fence_armed_json", "key_json", "key_list_json",
           "signed_json", "survey_json"]
