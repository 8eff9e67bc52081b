"""The text every ``--json`` document is written as: NaN and infinities (no ground data, an
unbounded value) as null, files written atomically; and ``JsonObject``, the builders' type."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

__all__ = ["JsonObject", "to_text", "write_json", "finite"]

JsonObject = dict[str, Any]


def to_text(data: Any, *, indent: int | None = None) -> str:
    """``data`` as JSON text, NaN and infinities as null (JSON has no such numbers)."""
    return json.dumps(finite(data), indent=indent, allow_nan=False)


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON via a temporary file and rename, so a crash never
    leaves half a file (a non-finite number is refused: ValueError)."""
    from gcs_planner.fileio import write_text_atomic

    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def finite(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None, lists for tuples."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: finite(value) for key, value in data.items()}
    if isinstance(data, list | tuple):
        return [finite(value) for value in data]
    return data
