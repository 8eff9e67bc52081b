"""QGroundControl's complex items (survey, corridor scan, structure scan) in a ``.plan``.

QGC writes a survey or corridor scan with the mission items it uploads already expanded: a
``TransectStyleComplexItem`` object whose ``Items`` list holds them as SimpleItems
(``TransectStyleComplexItem::save``). We fly exactly those items, and keep the rest of the
object (polygon or polyline, camera, spacing: the pattern) so that a ``.plan`` we read and
write back still holds the ComplexItem, with its ``Items`` rewritten from ours. A structure
scan is saved without its items (``StructureScanComplexItem::save``: QGC computes them from
the structure polygon and its camera on load), so it cannot be flown from the file alone.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

from gcs_planner.errors import InputError

__all__ = ["ComplexItem", "TRANSECT_KINDS", "expand_complex", "pattern_json", "with_items"]

TRANSECT_KEY = "TransectStyleComplexItem"
ITEMS_KEY = "Items"
# complexItemType values (SurveyComplexItem.h, CorridorScanComplexItem.h); "StructureScan"
# (StructureScanComplexItem.h) has no Items list.
TRANSECT_KINDS = ("survey", "CorridorScan")
STRUCTURE_SCAN = "StructureScan"


@dataclass(frozen=True, slots=True)
class ComplexItem:
    """One ComplexItem of a .plan: its ``kind`` (complexItemType), the neutral index of its
    first item (``first``) and how many items it expands to (``count``), and the object as
    the file holds it (``raw``, its ``Items`` included)."""

    kind: str
    first: int
    count: int
    raw: dict[str, Any] = field(repr=False, compare=False)

    @property
    def pattern(self) -> dict[str, Any]:
        """The object without its expanded ``Items`` (what QGC edits: polygon, camera, ...)."""
        out = copy.deepcopy(self.raw)
        transect = out.get(TRANSECT_KEY)
        if isinstance(transect, dict):
            transect.pop(ITEMS_KEY, None)
        return out


def expand_complex(raw: dict[str, Any], jpath: str, where: str) -> list[tuple[Any, str]]:
    """The SimpleItem objects a ComplexItem uploads, each with its JSON path; InputError in
    one line naming ``jpath`` for a kind without an item list in the file."""
    kind = raw.get("complexItemType")
    if kind == STRUCTURE_SCAN:
        raise InputError("a structure scan is saved without its mission items (QGC computes "
                         "them from the structure polygon and camera when it loads the file); "
                         "open the plan in QGC and upload it there, or save it as a .waypoints "
                         "file from QGC", path=where, field=f"{jpath}.complexItemType")
    transect = raw.get(TRANSECT_KEY)
    items = transect.get(ITEMS_KEY) if isinstance(transect, dict) else None
    if not isinstance(items, list):
        name = kind if isinstance(kind, str) else repr(kind)
        raise InputError(f"complex item {name[:40]!r} has no {TRANSECT_KEY}.{ITEMS_KEY} list "
                         f"(survey and CorridorScan have one)", path=where,
                         field=f"{jpath}.{TRANSECT_KEY}.{ITEMS_KEY}")
    return [(item, f"{jpath}.{TRANSECT_KEY}.{ITEMS_KEY}[{k}]") for k, item in enumerate(items)]


def with_items(item: ComplexItem, simple: list[dict[str, Any]]) -> dict[str, Any]:
    """The ComplexItem object to write, its ``Items`` replaced by ``simple`` (the items as
    we upload them), the rest of the pattern as read."""
    out = copy.deepcopy(item.raw)
    out[TRANSECT_KEY][ITEMS_KEY] = simple
    return out


def pattern_json(items: tuple[ComplexItem, ...], seq_offset: int) -> list[dict[str, Any]]:
    """The complex items for ``--json``: kind, the wire seqs they expand to, and the
    pattern (the object without its ``Items``)."""
    return [{"complex_item_type": item.kind, "first_seq": item.first + seq_offset,
             "last_seq": item.first + item.count - 1 + seq_offset, "count": item.count,
             "pattern": item.pattern} for item in items]
