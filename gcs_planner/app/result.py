"""``PlanResult``: what one mission request produced, step by step (plan, files, upload,
flight)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from gcs_planner.airspace.distance import ZoneDistance
    from gcs_planner.link import FlightLog, UploadReport
    from gcs_planner.mission import Mission
    from gcs_planner.mission.complex_items import ComplexItem
    from gcs_planner.mission.legs import LegReport, Verdict
    from gcs_planner.request import MissionRequest
    from gcs_planner.survey.plan import SurveyPlan
    from gcs_planner.terrain.dem import Terrain

__all__ = ["PlanResult", "FloatArray", "with_warnings", "require_safe"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class PlanResult:
    """Everything one request produced; later steps fill ``files``, ``upload``, ``flight``.

    ``path`` is (n, 3) lat deg, lon deg, alt AMSL m from start to goal, as the mission stores
    it; ``judged`` the one verdict (``mission.legs.judge``) on the mission's flown legs
    (numbered by wire seq) with their exact clearance on the DEM; ``feasible``/``reason``
    the plan's: the planned path's verdict, then the written mission's; ``cost`` F1..F4 and F;
    ``zones`` every flown leg's distance to every zone of the request (``mission.zones``);
    ``survey`` a survey request's lines, photos and coverage proof (``app.survey``), and
    ``complex_items`` the QGC ComplexItems a ``.plan`` export keeps (the survey's).
    """

    request: MissionRequest
    terrain_name: str
    path: FloatArray
    judged: Verdict
    feasible: bool
    reason: str
    cost: Mapping[str, float]
    mission: Mission
    history: FloatArray
    timing_s: Mapping[str, float]
    warnings: tuple[str, ...] = ()
    files: tuple[Path, ...] = ()
    upload: UploadReport | None = None
    backup: Path | None = None  # where the vehicle's previous mission was saved
    flight: FlightLog | None = None
    terrain: Terrain | None = field(default=None, repr=False, compare=False)
    zones: tuple[ZoneDistance, ...] = ()
    survey: SurveyPlan | None = field(default=None, repr=False, compare=False)
    complex_items: tuple[ComplexItem, ...] = field(default=(), repr=False, compare=False)

    def __getstate__(self) -> list[object]:
        """Pickled with ``cost`` and ``timing_s`` as dicts (a ``MappingProxyType`` does not
        pickle), so results come back from worker processes (``app.plan.plan_requests``)."""
        return [dict(value) if isinstance(value, MappingProxyType) else value
                for value in (getattr(self, f.name) for f in dataclasses.fields(self))]

    def __setstate__(self, state: list[object]) -> None:
        for f, value in zip(dataclasses.fields(self), state, strict=True):
            if f.name in ("cost", "timing_s") and isinstance(value, dict):
                value = MappingProxyType(value)
            object.__setattr__(self, f.name, value)

    @property
    def legs(self) -> tuple[LegReport, ...]:
        """The mission's flown legs, as judged."""
        return self.judged.legs

    @property
    def min_clearance_m(self) -> float:
        """Lowest exact clearance over the en-route legs (not takeoff and landing; NaN if
        none has ground data)."""
        return self.judged.min_clearance_m

    @property
    def lowest_leg(self) -> LegReport | None:
        """The en-route leg with the lowest known clearance, where the report says it lies."""
        return self.judged.lowest

    @property
    def required_clearance_m(self) -> float:
        """Clearance plus the DEM's vertical error: what every en-route leg had to prove."""
        return self.request.required_clearance_m

    @property
    def length_m(self) -> float:
        """Length of every flown leg, metres (the takeoff climb included)."""
        return sum(leg.length_m for leg in self.legs)


def with_warnings(result: PlanResult, *warnings: str) -> PlanResult:
    """``result`` with ``warnings`` added (the same object when there are none)."""
    if not warnings:
        return result
    return dataclasses.replace(result, warnings=(*result.warnings, *warnings))


def require_safe(result: PlanResult, action: str) -> None:
    """OperationError unless the plan is safe: nothing is written or sent for it."""
    from gcs_planner.errors import OperationError

    if not result.feasible:
        raise OperationError(f"the plan is unsafe ({result.reason}); nothing was "
                             f"{'written' if action == 'export' else 'sent'}", stage=action)
