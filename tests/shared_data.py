"""Where the shared, non-repository test data lives, and skipping cleanly without it.

``../shared`` (real DEM tiles, example missions) sits beside the checkout on the development
machine only; a fresh clone has none of it, so tests that need it skip with the path.
"""

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
TERRAIN_SAMPLES = SHARED / "terrain-samples"
MAVLINK_EXAMPLES = SHARED / "mavlink" / "examples"


def terrain_sample(name: str) -> Path:
    """The real DEM tile ``name``, or skip the test saying where it was looked for."""
    path = TERRAIN_SAMPLES / name
    if not path.is_file():
        pytest.skip(f"real DEM sample not available: {path} (shared/terrain-samples is "
                    "outside the repository)")
    return path
