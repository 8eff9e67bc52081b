"""Exact height above ground along the straight legs of a geodetic path over a DEM.

A leg runs linearly in (lat, lon, alt) with its fraction t. Cut at every post row and column
it crosses (and at tile edges and seams), each piece lies inside one DEM cell, where the
bilinear ground is a quadratic of t; the clearance ``alt - ground`` then has its extremes at
a piece's ends or its vertex, in closed form. So the lowest clearance of a leg is exact, not
sampled: no crest can hide between samples. A leg flown above the vehicle's own terrain
(frame 10, ``terrain.terrain_follow``) is cut at the post lines of the vehicle's grid too,
where its altitude is piecewise quadratic as well, and is as exact. ``sample_legs`` remains
for drawing and for independent (brute-force) checks; no sampler decides safety.

The package, one job per module: ``results`` (the records returned), ``geometry`` (checks,
takeoff and landing legs, samples for drawing), ``cuts`` (where legs are cut: tile
hand-overs, degree lines), ``follow`` (the vehicle's own grid under a frame-10 leg),
``walk`` (the compiled exact cell walk), ``stretches`` (running it tile by tile),
``projected`` (legs and swaths mapped onto a projected grid's own posts, ``ProjectedDem``) and
``exact`` (``leg_clearance``, ``segment_clearance``).
"""

from gcs_planner.terrain.clearance.exact import leg_clearance, segment_clearance
from gcs_planner.terrain.clearance.geometry import VERTICAL_LEG_M, sample_legs, terminal_legs
from gcs_planner.terrain.clearance.results import LegClearance, LegSamples, PathClearance
from gcs_planner.terrain.clearance.swath import SwathClearance, swath_clearance

__all__ = ["LegClearance", "LegSamples", "PathClearance", "VERTICAL_LEG_M", "leg_clearance",
           "segment_clearance", "terminal_legs", "sample_legs",
           "SwathClearance", "swath_clearance"]
