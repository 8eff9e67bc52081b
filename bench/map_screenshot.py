"""The README's picture of the map page: ``gcs-planner demo``'s request (missions/demo.toml)
planned, its page (``plan --html``) drawn in headless Chromium with the network off, saved
as docs/images/map-demo.png; ``--fleet`` also draws missions/fleet.toml's page with its
slider at the closest pair's moment (docs/images/map-fleet.png).

    python bench/map_screenshot.py [--out docs/images/map-demo.png] [--fleet]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from map_render import headless_chrome, open_drawn

from gcs_planner.app import FleetService, PlannerService, load_request
from gcs_planner.app.map import fleet_view, page_html, plan_view
from gcs_planner.app.plan import demo_request_path
from gcs_planner.fleet.request import load_fleet

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
SIZE = (1280, 860)


def demo_page() -> str:
    """The demo's plan page, as ``gcs-planner demo`` plans it."""
    result = PlannerService().plan(load_request(demo_request_path()))
    if not result.feasible:
        raise SystemExit(f"the demo's plan is unsafe: {result.reason}")
    return page_html(plan_view(result))


def fleet_page() -> tuple[str, float]:
    """missions/fleet.toml's page and the closest pair's moment (s)."""
    plan = FleetService().plan(load_fleet(ROOT / "missions" / "fleet.toml"))
    view = fleet_view(plan)
    closest = min(view.pairs, key=lambda p: p.horizontal_m)
    return page_html(view), closest.at_s


def shoot(html: str, out: Path, *, at_s: float | None = None) -> None:
    with tempfile.TemporaryDirectory() as folder, headless_chrome(*SIZE) as browser:
        page = Path(folder) / "page.html"
        page.write_text(html, encoding="utf-8")
        open_drawn(browser, page)
        if at_s is not None:
            browser.execute_script("gcsMap.setTime(arguments[0]);", at_s)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(browser.get_screenshot_as_png())
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=IMAGES / "map-demo.png")
    parser.add_argument("--fleet", action="store_true",
                        help="also the fleet's page (docs/images/map-fleet.png)")
    args = parser.parse_args()
    shoot(demo_page(), args.out)
    if args.fleet:
        html, at_s = fleet_page()
        shoot(html, args.out.parent / "map-fleet.png", at_s=at_s)


if __name__ == "__main__":
    main()
