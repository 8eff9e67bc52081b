"""Mission files for the CLI and library users: look at one (``show``), check it against a DEM
(``check``), convert it (``convert``), and the track and verdict a plot draws (``plot_track``).

Each returns a frozen result to render; an unsafe ``check`` is a verdict on the result, turned
into the one ``OperationError`` by ``CheckResult.raise_if_unsafe`` once it is shown. The
exact clearance check (compiled) loads only when a DEM is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError, OperationError
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.profiles import PROFILES, mission_warnings
from gcs_planner.mission.track import (
    TrackLeg,
    flight_track,
    item_alt_amsl,
    mission_clearance,
    terrain_frame_note,
    track_array,
)
from gcs_planner.mission_lint import jump_warnings
from gcs_planner.terrain.dem import Terrain, datum_warning

if TYPE_CHECKING:
    from gcs_planner.terrain.clearance import PathClearance

__all__ = ["ItemView", "MissionView", "CheckResult", "Converted", "show", "check", "convert",
           "PlotTrack", "plot_track", "required_text", "load_terrain"]


@dataclass(frozen=True, slots=True)
class ItemView:
    """One item as the vehicle numbers it (``wire_seq``), with its heights: AMSL and AGL
    (NaN where unknown or not positional) and the lowest clearance of the leg that ends at
    it (None: no leg does, or no DEM)."""

    item: MissionItem
    wire_seq: int
    alt_amsl_m: float
    agl_m: float
    leg_min_clearance_m: float | None


@dataclass(frozen=True, slots=True)
class MissionView:
    """A mission file's items with their heights; ``terrain`` None without a DEM."""

    path: Path
    mission: Mission
    items: tuple[ItemView, ...]
    terrain: Terrain | None
    warnings: tuple[str, ...]

    @property
    def seq_offset(self) -> int:
        """1 where the firmware numbers a home row 0 (ArduPilot)."""
        return PROFILES[self.mission.firmware].seq_offset


@dataclass(frozen=True, slots=True)
class CheckResult:
    """Every leg the mission flies, its exact clearance on the DEM, and the verdict.

    ``clearance`` is None when there are fewer than two flight positions (``"no legs"``).
    Required clearance is ``clearance_m`` plus the DEM's ``vertical_error_m``; the takeoff
    and landing legs must only stay above ground, and a leg without DEM data is unsafe.
    """

    path: Path
    mission: Mission
    legs: tuple[TrackLeg, ...]
    clearance: PathClearance | None
    clearance_m: float
    vertical_error_m: float
    warnings: tuple[str, ...]
    terrain: Terrain | None = field(default=None, repr=False, compare=False)  # the DEM read

    @property
    def required_m(self) -> float:
        return self.clearance_m + self.vertical_error_m

    @property
    def offending(self) -> tuple[int, ...]:
        """Indices of the legs below the required clearance or without data."""
        if self.clearance is None:
            return ()
        return tuple(int(i) for i in self.clearance.violations(self.required_m).nonzero()[0])

    @property
    def verdict(self) -> Literal["safe", "unsafe", "no legs"]:
        if self.clearance is None:
            return "no legs"
        return "unsafe" if self.offending else "safe"

    def raise_if_unsafe(self) -> None:
        """OperationError naming every offending leg (seqs, DO_JUMP, clearance) when unsafe."""
        from gcs_planner.planning.report import clearance_text

        bad = self.offending
        if not bad or self.clearance is None:
            return
        low = self.clearance.min_clearance_m
        named = ", ".join(f"{i} (seq {self.legs[i].start.wire_seq}->{self.legs[i].end.wire_seq}"
                          f"{', DO_JUMP' if self.legs[i].jump else ''}, "
                          f"{clearance_text(float(low[i]))} m)" for i in bad)
        raise OperationError(
            f"{self.path}: unsafe: {len(bad)} of {self.clearance.n_legs} legs below "
            f"{required_text(self.clearance_m, self.vertical_error_m)} clearance (takeoff and "
            f"landing verticals: below ground) or without DEM data: legs {named}")


@dataclass(frozen=True, slots=True)
class Converted:
    """What ``convert`` wrote."""

    mission: Mission
    output: Path
    warnings: tuple[str, ...]


def required_text(clearance_m: float, vertical_error_m: float) -> str:
    """"30 m" or "46 m (30 m + 16 m DEM error)"."""
    if not vertical_error_m:
        return f"{clearance_m:g} m"
    total = clearance_m + vertical_error_m
    return f"{total:g} m ({clearance_m:g} m + {vertical_error_m:g} m DEM error)"


def load_terrain(path: Path | None) -> Terrain | None:
    """The DEM file or folder at ``path`` (None: none given)."""
    if path is None:
        return None
    from gcs_planner.terrain.io import load_dem

    return load_dem(path)


def _warnings(mission: Mission, terrain: Terrain | None = None) -> tuple[str, ...]:
    """The firmware's and the DEM's warnings; with a DEM, what a terrain-frame check assumes
    of the vehicle's terrain (a file's check never served it)."""
    datum = datum_warning(terrain)  # type: ignore[arg-type]
    note = terrain_frame_note(mission, served=False) if terrain is not None else None
    return (*mission_warnings(mission), *([datum] if datum else []), *([note] if note else []))


def _item_view(item: MissionItem, mission: Mission, terrain: Terrain | None,
               legs: dict[int, float], offset: int) -> ItemView:
    """AGL is NaN also for items "here" at 0/0, whose position the vehicle decides."""
    amsl = agl = math.nan
    if item.positional:
        amsl = item_alt_amsl(item, mission.home, terrain, seq_offset=offset)
        if terrain is not None and not math.isnan(amsl) and (item.x or item.y):
            agl = amsl - terrain.height_at(item.lat_deg, item.lon_deg)
    return ItemView(item, item.seq + offset, amsl, agl, legs.get(item.seq))


def show(path: Path, *, firmware: Firmware | None = None, dem: Path | None = None
         ) -> MissionView:
    """The mission file's items with AMSL, and given ``dem`` AGL and leg clearance; its
    warnings include a DO_JUMP loop the vehicle never leaves."""
    mission = load_mission(path, firmware=firmware)
    terrain = load_terrain(dem)
    legs: dict[int, float] = {}
    if terrain is not None:
        track, clearance = mission_clearance(mission, terrain)
        if clearance is not None:  # the lowest clearance of the leg ending at each item
            legs = {leg.end.seq: float(clearance.min_clearance_m[i])
                    for i, leg in enumerate(track) if not leg.jump}
    offset = PROFILES[mission.firmware].seq_offset
    items = tuple(_item_view(item, mission, terrain, legs, offset) for item in mission.items)
    return MissionView(path, mission, items, terrain,
                       (*_warnings(mission, terrain), *jump_warnings(mission)))


def check(path: Path, dem: Path, *, clearance_m: float, vertical_error_m: float = 0.0,
          firmware: Firmware | None = None) -> CheckResult:
    """Every leg's exact clearance above the DEM; the verdict is on the result, and its
    warnings include a DO_JUMP loop the vehicle never leaves."""
    mission = load_mission(path, firmware=firmware)
    terrain = load_terrain(dem)
    legs, clearance = mission_clearance(mission, terrain)  # type: ignore[arg-type]
    return CheckResult(path, mission, legs, clearance, clearance_m, vertical_error_m,
                       (*_warnings(mission, terrain), *jump_warnings(mission)), terrain)


def convert(source: Path, output: Path, *, firmware: Firmware | None = None,
            dem: Path | None = None) -> Converted:
    """Write ``source`` as ``output`` (format by suffix; ``dem`` adds AGL to GeoJSON)."""
    mission = load_mission(source, firmware=firmware)
    terrain = load_terrain(dem)
    if output.resolve() == source.resolve():
        raise InputError("output is the input file; choose another name", path=str(output))
    save_mission(mission, output, terrain=terrain)
    return Converted(mission, output, _warnings(mission))


@dataclass(frozen=True, slots=True)
class PlotTrack:
    """What ``plot mission`` draws: the flight track as ``points`` (N, 3) lat deg, lon deg,
    alt AMSL m, over ``terrain``."""

    mission: Mission
    terrain: Terrain
    points: NDArray[np.float64]

    def clearance(self) -> PathClearance | None:
        """Exact clearance of every leg flown (None: fewer than two flight positions)."""
        return mission_clearance(self.mission, self.terrain)[1]


def plot_track(path: Path, dem: Path) -> PlotTrack:
    """The mission's track over the DEM; InputError with fewer than two flight positions."""
    mission = load_mission(path)
    terrain: Terrain = load_terrain(dem)  # type: ignore[assignment]
    points = track_array(flight_track(mission, terrain))
    if len(points) < 2:
        raise InputError("fewer than two flight positions: nothing to plot", path=str(path))
    return PlotTrack(mission, terrain, points)
