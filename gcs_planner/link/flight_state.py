"""The old home of the flight's values, kept for the callers that import them from here
(``service``, ``link.telemetry``); they live in ``link.flight``."""

from gcs_planner.link.flight import ARMED, OnAlarm, mode_name

__all__ = ["ARMED", "OnAlarm", "mode_name"]
