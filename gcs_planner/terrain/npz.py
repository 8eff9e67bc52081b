"""DEMs as numpy ``.npz`` archives (our own lossless format): one reader and one writer."""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_bytes_atomic
from gcs_planner.terrain.dem import Dem

__all__ = ["NPZ_KEYS", "read_npz", "write_npz"]

NPZ_KEYS = ("heights", "lat0", "lon0", "dlat", "dlon")
"""Required arrays: (rows, cols) heights in metres (NaN voids, rows north to south), then the
centre of the north-west post and the post spacing, degrees, as 0-d arrays."""

_LABELS = ("source", "resolution", "vertical_datum")


def read_npz(path: str | os.PathLike[str]) -> Dem:
    """Load a DEM written by :func:`write_npz` (labels optional; ``source`` defaults to path).

    Raises
    ------
    InputError
        If the file is not an ``.npz``, lacks a required key, or holds invalid values.
    """
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as data:
            missing = [k for k in NPZ_KEYS if k not in data.files]
            if missing:
                raise InputError("missing array in .npz DEM", path=p, field=missing[0])
            arrays = {k: data[k] for k in NPZ_KEYS}
            labels = {k: str(data[k]) for k in _LABELS if k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise InputError(f"not a readable .npz file: {err}", path=p) from None
    labels.setdefault("source", str(p))
    try:
        lat0, lon0, dlat, dlon = (float(arrays[k]) for k in NPZ_KEYS[1:])
        return Dem(arrays["heights"].astype(np.float64), lat0, lon0, dlat, dlon, **labels)
    except (TypeError, ValueError) as err:
        raise InputError(f"invalid .npz DEM: {err}", path=p) from None


def write_npz(dem: Dem, path: str | os.PathLike[str]) -> Path:
    """Write ``dem`` (float64 heights, georeference, labels) atomically as compressed ``.npz``."""
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        heights=dem.heights,
        lat0=np.float64(dem.lat0),
        lon0=np.float64(dem.lon0),
        dlat=np.float64(dem.dlat),
        dlon=np.float64(dem.dlon),
        source=np.str_(dem.source),
        resolution=np.str_(dem.resolution),
        vertical_datum=np.str_(dem.vertical_datum),
    )
    target = Path(path)
    write_bytes_atomic(target, buffer.getvalue())
    return target
