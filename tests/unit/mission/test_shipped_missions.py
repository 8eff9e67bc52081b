"""``gcs-planner check`` passes on every mission the project writes from its shipped requests.

Each request in ``missions/`` (and the demo in other frames, finishes and firmwares) is
planned with ``gcs-planner plan`` into a .waypoints and a .plan file; ``check`` then reads
each file back and must find every leg clear by the clearance the request asked for (plus
its DEM error) on the same DEM. This is "what is written is what was checked", end to end.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs_planner.app.plan import request_terrain as load_terrain
from gcs_planner.cli import main
from gcs_planner.request import load_request
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH
from gcs_planner.terrain.npz import write_npz

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
FLEETS = (MISSIONS / "fleet.toml",)
REQUESTS = sorted(p for p in MISSIONS.glob("*.toml") if p not in FLEETS)
VARIANTS = [(path.name, ()) for path in REQUESTS] + [
    ("demo.toml", ("--frame", "relative")),
    ("demo.toml", ("--firmware", "px4", "--finish", "loiter")),
    ("demo.toml", ("--frame", "terrain", "--vertical-error", "4")),
]


def _dem_for(request_path: Path, tmp_path: Path) -> Path:
    request = load_request(request_path)
    if request.paper is not None:
        terrain, _ = load_terrain(request)
        return write_npz(terrain, tmp_path / f"paper-{request.paper}.npz")
    return request.dem or DEFAULT_TILE_PATH


def test_every_shipped_request_is_covered():
    assert {"demo.toml", "valley.toml", "paper-simple.toml", "paper-complex.toml"} <= {
        p.name for p in REQUESTS}


@pytest.mark.slow
@pytest.mark.parametrize(("name", "flags"), VARIANTS,
                         ids=[f"{n}{' '.join(f)}" for n, f in VARIANTS])
def test_check_passes_on_what_plan_wrote(name, flags, tmp_path, capsys):
    source = MISSIONS / name
    waypoints, plan = tmp_path / "m.waypoints", tmp_path / "m.plan"
    code = main(["--quiet", "plan", str(source), "--out", str(waypoints),
                 "--plan-json", str(plan), *flags])
    assert code == 0, capsys.readouterr()
    request = load_request(source)
    error = float(flags[flags.index("--vertical-error") + 1]) if "--vertical-error" in flags \
        else request.vertical_error_m
    dem = _dem_for(source, tmp_path)
    for written in (waypoints, plan):
        capsys.readouterr()
        code = main(["--quiet", "check", str(written), "--dem", str(dem), "--clearance",
                     f"{request.clearance_m!r}", "--vertical-error", f"{error!r}"])
        assert code == 0, capsys.readouterr()
        assert "OK: every en-route leg clears the terrain" in capsys.readouterr().out


@pytest.mark.slow
def test_check_passes_on_every_mission_a_fleet_wrote(tmp_path, capsys):
    source = tmp_path / "fleet.toml"
    source.write_text(FLEETS[0].read_text())
    assert main(["--quiet", "plan", str(source), "--workers", "1"]) == 0, capsys.readouterr()
    written = sorted((tmp_path / "out").glob("fleet-*.waypoints")) + sorted(
        (tmp_path / "out").glob("fleet-*.plan"))
    assert len(written) == 6
    assert (tmp_path / "out" / "fleet-separation.json").is_file()
    for path in written:
        capsys.readouterr()
        assert main(["--quiet", "check", str(path), "--dem", str(DEFAULT_TILE_PATH)]) == 0
        assert "OK: every en-route leg clears the terrain" in capsys.readouterr().out


def test_doc_sections_the_requests_point_to_exist():
    import re

    root, pointers = MISSIONS.parent, 0
    for path in (*REQUESTS, *FLEETS):
        for page, section in re.findall(r'((?:docs/)?[\w-]+\.md) "([^"]+)"', path.read_text()):
            headings = {line.lstrip("#").strip() for line in
                        (root / page).read_text().splitlines() if line.startswith("#")}
            assert section in headings, f"{path.name} points to {page} section {section!r}"
            pointers += 1
    assert pointers >= 2  # demo.toml's and fleet.toml's at least
