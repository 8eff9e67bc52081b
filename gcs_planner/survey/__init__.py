"""Surveys over terrain: lines at a camera's spacing over an area or along a corridor, held
at a height above our DEM on every leg (proven by the exact clearance walk), the photos they
take and the proof, with shapely, that those photos cover the area (docs/surveys.md)."""

from gcs_planner.survey.camera import Camera, Overlaps
from gcs_planner.survey.plan import SurveyPlan, plan_survey
from gcs_planner.survey.spec import SurveySpec, parse_survey

__all__ = ["Camera", "Overlaps", "SurveySpec", "SurveyPlan", "parse_survey", "plan_survey"]
