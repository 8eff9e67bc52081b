"""Surveys over terrain: lines at a camera's spacing over an area or along a corridor, held
at a height above our DEM on every leg (proven by the exact clearance walk), the photos they
take and the proof, with shapely, that those photos cover the area (docs/surveys.md).

The names below load their module on first use: a request (``request.py``) parses its
``[survey]`` table with ``survey.spec`` alone, without the planner's imports.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gcs_planner.survey.camera import Camera, Overlaps
    from gcs_planner.survey.plan import SurveyPlan, plan_survey
    from gcs_planner.survey.spec import SurveySpec, parse_survey

_HOMES = {"Camera": "camera", "Overlaps": "camera", "SurveyPlan": "plan",
          "plan_survey": "plan", "SurveySpec": "spec", "parse_survey": "spec"}

__all__ = ["Camera", "Overlaps", "SurveySpec", "SurveyPlan", "parse_survey", "plan_survey"]


def __getattr__(name: str) -> Any:
    """Load the module of ``name`` when it is first asked for."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'gcs_planner.survey' has no attribute {name!r}")
    return getattr(importlib.import_module(f"gcs_planner.survey.{home}"), name)
