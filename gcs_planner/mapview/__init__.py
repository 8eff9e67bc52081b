"""The operator's offline map page: a judged mission over our DEM's hillshade, its items,
lowest clearance, clearance profile, zones and rally points, in one self-contained HTML
file (vendored Leaflet inlined; docs/map.md).

On the application layer, beside ``app``: it takes what the app judged (``MapView``) and
returns the page as a string; ``app.map`` reads the files and writes it.
"""

from __future__ import annotations

from gcs_planner.mapview.data import MapView, page_data
from gcs_planner.mapview.page import PageExtra, check_tiles, page_html

__all__ = ["MapView", "PageExtra", "page_data", "page_html", "check_tiles"]
