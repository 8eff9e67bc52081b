"""Mission files for the CLI and library users: look at one (``show``), check it against a DEM
(``check``), convert it (``convert``), and plot it over the DEM (``plot_mission``; the track
alone: ``plot_track``) or plot a Table 1 run (``plot_table1``).

Each returns a frozen result to render; ``check`` and ``plot mission`` judge the mission's legs
by the one verdict (``mission.legs.judge``), and an unsafe ``check`` is turned into the one
``OperationError`` by ``CheckResult.raise_if_unsafe`` once it is shown. The exact clearance
check (compiled) loads only when a DEM is given.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.airspace.distance import ZoneDistance, airspace_fault
from gcs_planner.airspace.model import Airspace
from gcs_planner.airspace.parse import DEFAULT_MARGIN_M
from gcs_planner.app.terrain import load_terrain
from gcs_planner.errors import InputError, OperationError
from gcs_planner.mission.commands import FRAME_RELATIVE, command_name, frame_name
from gcs_planner.mission.complex_items import ComplexItem, pattern_json
from gcs_planner.mission.files import load_mission, read_mission, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import (
    ClearanceLimit,
    LegReport,
    Verdict,
    VerdictStatus,
    clearance_text,
    judge,
)
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.mission.track import (
    flight_track,
    item_alt_amsl,
    mission_legs,
    terrain_frame_note,
    track_array,
)
from gcs_planner.mission.unchecked import (
    UncheckedItem,
    checked_legs,
    needs_home,
    unchecked_items,
)
from gcs_planner.mission.wire import mission_warnings, to_vehicle_items
from gcs_planner.mission.zones import mission_zone_distances
from gcs_planner.mission_lint import coverage_error, jump_warnings
from gcs_planner.terrain.dem import Terrain, datum_warning
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["ItemView", "MissionView", "CheckResult", "Converted", "show", "check", "convert",
           "PlotTrack", "plot_track", "plot_mission", "plot_table1", "required_text",
           "clearance_text", "coverage_error", "command_name", "frame_name",
           "mission_warnings", "UncheckedItem", "HomeArg", "vehicle_home", "needs_home",
           "pattern_json"]

HomeArg = tuple[float, float, float | None]  # --home LAT,LON[,ALT]: ALT None: ground there


@dataclass(frozen=True, slots=True)
class ItemView:
    """One item as the vehicle numbers it (``wire_seq``), with its heights: AMSL and AGL
    (NaN where unknown or not positional) and the lowest clearance of the leg that ends at
    it (None: no leg does, or no DEM). ``item`` holds what is sent: a DO_JUMP's target as
    a wire seq and a command's frame as the firmware gets it (``seq`` stays neutral)."""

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
    zones: tuple[ZoneDistance, ...] = ()  # with a DEM: every leg against every zone
    unchecked: tuple[UncheckedItem, ...] = ()  # items no leg's clearance judges
    complex_items: tuple[ComplexItem, ...] = ()  # a .plan's survey/corridor patterns
    notes: tuple[str, ...] = ()  # what the reader forgave (also first in ``warnings``)

    @property
    def seq_offset(self) -> int:
        """1 where the firmware numbers a home row 0 (ArduPilot)."""
        return profile_for(self.mission.firmware, self.mission.vehicle_type).seq_offset


@dataclass(frozen=True, slots=True)
class CheckResult:
    """Every leg the mission flies, its exact clearance on the DEM, and the one verdict on
    them (``judged``: ``mission.legs.judge`` against the clearance alone; ``verdict`` its
    status).

    The verdict has no legs when there are fewer than two flight positions (``"no legs"``).
    Required clearance is the clearance plus the DEM's vertical error; the takeoff and
    landing legs must only stay above ground, and a leg without DEM data is unsafe.
    """

    path: Path
    mission: Mission
    judged: Verdict
    warnings: tuple[str, ...]
    terrain: Terrain | None = field(default=None, repr=False, compare=False)  # the DEM read
    zones: tuple[ZoneDistance, ...] = ()  # every leg against every zone checked
    unchecked: tuple[UncheckedItem, ...] = ()  # items the verdict does not judge
    complex_items: tuple[ComplexItem, ...] = ()  # a .plan's survey/corridor patterns

    @property
    def seq_offset(self) -> int:
        """1 where the firmware numbers a home row 0 (ArduPilot)."""
        return profile_for(self.mission.firmware, self.mission.vehicle_type).seq_offset

    @property
    def unproven(self) -> tuple[UncheckedItem, ...]:
        """The unchecked items the flown path depends on: while there is one, a safe verdict
        on the checked legs does not cover the whole flight."""
        return tuple(u for u in self.unchecked if u.flown)

    @property
    def zone_fault(self) -> str | None:
        """The first leg closer to a zone than the margin (None: none, or no zones)."""
        return airspace_fault(self.zones)

    @property
    def verdict(self) -> VerdictStatus:
        return self.judged.status

    @property
    def legs(self) -> tuple[LegReport, ...]:
        return self.judged.legs

    @property
    def clearance_m(self) -> float:
        return self.judged.clearance_m

    @property
    def vertical_error_m(self) -> float:
        return self.judged.vertical_error_m

    @property
    def required_m(self) -> float:
        return self.judged.required_m

    @property
    def offending(self) -> tuple[LegReport, ...]:
        """The legs below the required clearance or without data."""
        return self.judged.offending

    def raise_if_unsafe(self) -> None:
        """OperationError naming every offending leg (seqs, DO_JUMP, clearance) when unsafe,
        or the first leg closer to a zone than the margin."""
        bad = self.offending
        if not bad:
            if self.zone_fault is not None:
                raise OperationError(f"{self.path}: unsafe: {self.zone_fault}")
            return
        named = ", ".join(f"{leg.index} (seq {leg.from_seq}->{leg.to_seq}"
                          f"{', DO_JUMP' if leg.jump else ''}, "
                          f"{clearance_text(leg.min_clearance_m)} m)" for leg in bad)
        raise OperationError(
            f"{self.path}: unsafe: {len(bad)} of {len(self.legs)} legs below "
            f"{required_text(self.clearance_m, self.vertical_error_m)} clearance (takeoff and "
            f"landing verticals: below ground) or without DEM data: legs {named}")

    def raise_if_unproven(self) -> None:
        """OperationError naming the items whose flown path was not checked (exit 1: the
        check does not say the mission is safe)."""
        left = self.unproven
        if left:
            seqs = ", ".join(str(u.wire_seq) for u in left[:12])
            more = f" and {len(left) - 12} more" if len(left) > 12 else ""
            raise OperationError(f"{self.path}: not proven: {len(left)} flown items not "
                                 f"checked (seq {seqs}{more}); see the unchecked items")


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


def _warnings(mission: Mission, terrain: Terrain | None = None) -> tuple[str, ...]:
    """The firmware's and the DEM's warnings; with a DEM, what a terrain-frame check assumes
    of the vehicle's terrain (a file's check never served it)."""
    datum = datum_warning(terrain)  # type: ignore[arg-type]
    note = terrain_frame_note(mission, served=False) if terrain is not None else None
    return (*mission_warnings(mission), *([datum] if datum else []), *([note] if note else []))


def _item_view(item: MissionItem, mission: Mission, terrain: Terrain | None,
               legs: dict[int, float], offset: int) -> ItemView:
    """``legs`` holds the lowest clearance of the leg ending at each wire seq. AGL is NaN
    also for items "here" at 0/0, whose position the vehicle decides."""
    amsl = agl = math.nan
    if item.positional and not (mission.home is None and item.frame == FRAME_RELATIVE):
        amsl = item_alt_amsl(item, mission.home, terrain, seq_offset=offset)
        if terrain is not None and not math.isnan(amsl) and (item.x or item.y):
            agl = amsl - terrain.height_at(item.lat_deg, item.lon_deg)
    return ItemView(item, item.seq + offset, amsl, agl, legs.get(item.seq + offset))


def show(path: Path, *, firmware: Firmware | None = None, dem: Path | None = None,
         zones: Path | None = None, zone_margin_m: float | None = None) -> MissionView:
    """The mission file's items with AMSL, and given ``dem`` AGL, leg clearance and each
    leg's distance to the zones (``zones``, else a .plan's own geoFence; as ``check``); its
    warnings include a DO_JUMP loop the vehicle never leaves."""
    loaded = read_mission(path, firmware=firmware)
    mission = loaded.mission
    airspace = zones_to_check(mission, zones, zone_margin_m)
    if zones is not None and dem is None:
        raise InputError("--zones needs --dem: a leg's place over the ground decides its "
                         "distance to a zone's floor or ceiling", field="--zones")
    terrain = load_terrain(dem)
    legs: dict[int, float] = {}
    if terrain is not None:  # the lowest clearance of the leg ending at each item
        legs = {leg.to_seq: leg.min_clearance_m for leg in checked_legs(mission, terrain)
                if not leg.jump}
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    items = tuple(_item_view(item, mission, terrain, legs, offset)
                  for item in _as_sent(mission))
    distances = (mission_zone_distances(mission, terrain, airspace)
                 if terrain is not None and airspace.zones and not needs_home(mission) else ())
    return MissionView(path, mission, items, terrain,
                       (*loaded.notes, *_warnings(mission, terrain), *jump_warnings(mission)),
                       distances, unchecked_items(mission), loaded.complex_items, loaded.notes)


def _as_sent(mission: Mission) -> tuple[MissionItem, ...]:
    """The items with the frame and params the upload sends (``to_vehicle_items``), their
    neutral seq kept; as read when the firmware would refuse a frame (its warning says so)."""
    try:
        wire = to_vehicle_items(mission)
    except InputError:
        return mission.items
    sent = wire[len(wire) - len(mission.items):]  # past ArduPilot's home item
    return tuple(dataclasses.replace(out, seq=item.seq)
                 for item, out in zip(mission.items, sent, strict=True))


def vehicle_home(home: HomeArg, terrain: Terrain) -> Home:
    """The home ``check --home`` gives: its altitude, or the DEM's ground there (ArduPilot
    sets home where the vehicle arms, on the ground). InputError naming ``--home``."""
    lat, lon, alt = home
    if alt is None:
        alt = float(terrain.height_at(lat, lon))
        if not math.isfinite(alt):
            raise InputError(f"the DEM has no ground height at {lat:g}, {lon:g}: give the "
                             "home altitude (LAT,LON,ALT)", field="--home")
    try:
        return Home.from_deg(lat, lon, alt)
    except ValueError as err:
        raise InputError(str(err), field="--home") from None


def check(path: Path, dem: Path, *, clearance_m: float, vertical_error_m: float = 0.0,
          firmware: Firmware | None = None, zones: Path | None = None,
          zone_margin_m: float | None = None, home: HomeArg | None = None) -> CheckResult:
    """Every leg's exact clearance above the DEM, and with zones (``zones``: a request, a
    GeoJSON or any fence file; else a .plan's own geoFence) every leg's distance to each,
    against ``zone_margin_m`` (default the request's margin, else 25 m); the verdict is on
    the result, and its warnings include a DO_JUMP loop the vehicle never leaves.

    ``home`` is the vehicle's home (``--home``; altitude None: the DEM's ground there): it
    replaces the file's planned home, so items relative to home are judged where the
    vehicle will fly them. Without a home, a file that leaves it to the vehicle has its
    home-relative items listed as unchecked (``unchecked``) and the rest judged.
    """
    loaded = read_mission(path, firmware=firmware)
    mission = loaded.mission
    airspace = zones_to_check(mission, zones, zone_margin_m)
    terrain: Terrain = load_terrain(dem)  # type: ignore[assignment]
    notes = list(loaded.notes)
    if home is not None:
        given = vehicle_home(home, terrain)
        if mission.home is not None and mission.home != given:
            notes.append(f"--home {given.lat_deg:.7f}, {given.lon_deg:.7f}, "
                         f"{given.alt_amsl_m:.2f} m replaces the file's planned home")
        elif home[2] is None:
            notes.append(f"home altitude {given.alt_amsl_m:.2f} m AMSL is the DEM's ground "
                         "at --home (the vehicle sets home where it arms)")
        mission = dataclasses.replace(mission, home=given)
    legs = checked_legs(mission, terrain)
    partial = needs_home(mission)
    if partial and airspace.zones:
        notes.append("zones not checked: home is unknown (give --home)")
    distances = (mission_zone_distances(mission, terrain, airspace)
                 if airspace.zones and not partial else ())
    return CheckResult(path, mission, judge(legs, ClearanceLimit(clearance_m, vertical_error_m)),
                       (*notes, *_warnings(mission, terrain), *jump_warnings(mission)), terrain,
                       distances, unchecked_items(mission), loaded.complex_items)


def zones_to_check(mission: Mission, zones: Path | None, margin_m: float | None) -> Airspace:
    """The airspace a file is checked against: the zones of ``zones`` (a request keeps its
    own margin unless ``margin_m`` is given), else the mission's own fence, at ``margin_m``
    or the default margin."""
    from gcs_planner.app.fence import read_zones

    if zones is None:
        found, margin = mission.fence, None
    else:
        found, margin = read_zones(zones)
        if not found:
            raise InputError("holds no zones", path=str(zones), field="zones")
    if margin_m is not None:
        margin = margin_m
    return Airspace(tuple(found), DEFAULT_MARGIN_M if margin is None else margin)


def convert(source: Path, output: Path, *, firmware: Firmware | None = None,
            dem: Path | None = None) -> Converted:
    """Write ``source`` as ``output`` (format by suffix; ``dem`` adds AGL to GeoJSON)."""
    loaded = read_mission(source, firmware=firmware)
    mission = loaded.mission
    terrain = load_terrain(dem)
    if output.resolve() == source.resolve():
        raise InputError("output is the input file; choose another name", path=str(output))
    save_mission(mission, output, terrain=terrain, complex_items=loaded.complex_items)
    kept = output.suffix.lower() == ".plan" or not loaded.complex_items
    flat = () if kept else (f"{len(loaded.complex_items)} complex items (survey/corridor) "
                            f"written as their mission items: {output.suffix} holds no "
                            "pattern",)
    return Converted(mission, output, (*loaded.notes, *_warnings(mission), *flat))


@dataclass(frozen=True, slots=True)
class PlotTrack:
    """What ``plot mission`` draws: the flight track as ``points`` (N, 3) lat deg, lon deg,
    alt AMSL m, over ``terrain``."""

    mission: Mission
    terrain: Terrain
    points: NDArray[np.float64]

    def verdict(self, clearance_m: float) -> Verdict:
        """The one verdict on every leg flown, exact, against ``clearance_m`` alone."""
        return judge(mission_legs(self.mission, self.terrain), ClearanceLimit(clearance_m))


def plot_track(path: Path, dem: Path) -> PlotTrack:
    """The mission's track over the DEM; InputError with fewer than two flight positions."""
    mission = load_mission(path)
    terrain: Terrain = load_terrain(dem)  # type: ignore[assignment]
    points = track_array(flight_track(mission, terrain))
    if len(points) < 2:
        raise InputError("fewer than two flight positions: nothing to plot", path=str(path))
    return PlotTrack(mission, terrain, points)


def plot_mission(path: Path, dem: Path, clearance_m: float, map_path: Path,
                 profile_path: Path) -> PlotTrack:
    """Draw the mission's map (hillshade, legs coloured by clearance) and vertical profile
    over the DEM into ``map_path`` and ``profile_path``: both, or neither (InputError when
    the legs cannot be drawn). The images' suffixes are checked before the DEM is read."""
    from gcs_planner.fileio import all_or_nothing, check_outputs
    from gcs_planner.plot import IMAGE_SUFFIXES, save_profile, save_route_map

    check_outputs({"--map": map_path, "--profile": profile_path},
                  suffixes={"--map": IMAGE_SUFFIXES, "--profile": IMAGE_SUFFIXES})
    track = plot_track(path, dem)
    title = f"{path.name} over {dem.name}"
    try:
        with all_or_nothing((map_path, profile_path)) as temps:
            save_route_map(track.terrain, track.points, clearance_m, temps[0], title=title)
            save_profile(track.terrain, track.points, clearance_m, temps[1], title=title)
    except ValueError as err:  # the leg check refuses the track (e.g. antimeridian)
        raise InputError(f"cannot plot the mission's legs: {err}", path=str(path)) from None
    return track


def plot_table1(table1: Path, out: Path, *, kind: Literal["convergence", "paths"]) -> None:
    """Draw a ``bench table1 --json`` file: mean best-so-far curves (``convergence``, the
    paper's Figs. 6, 8) or the best paths over the paper's maps (``paths``, Figs. 5, 7)."""
    import json

    from gcs_planner.fileio import check_outputs
    from gcs_planner.plot import IMAGE_SUFFIXES, save_convergence, save_paper_paths

    check_outputs({"--out": out}, suffixes={"--out": IMAGE_SUFFIXES})
    try:
        data = json.loads(table1.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"cannot read JSON: {err}", path=str(table1)) from None
    save = save_convergence if kind == "convergence" else save_paper_paths
    try:
        save(data, out)
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(f"not a 'bench table1 --json' file: {err}", path=str(table1)) from None
