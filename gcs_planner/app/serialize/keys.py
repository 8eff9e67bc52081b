"""The ``--json`` schemas of MAVLink 2 signing: ``key new``/``key import``, ``key list`` and
``signing setup``/``signing remove``. A key appears by name, creation time, fingerprint and
file only: its bytes are never in a document."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.text import JsonObject

if TYPE_CHECKING:
    from gcs_planner.app.keys import Signed
    from gcs_planner.link.signing_keys import KeyInfo

__all__ = ["key_json", "key_list_json", "signed_json"]


def key_json(info: KeyInfo) -> JsonObject:
    """One key (``key new --json``, ``key import --json``, an entry of ``key list``):
    ``name``, ``created`` (ISO 8601, UTC), ``fingerprint`` (the first 8 hex digits of the
    SHA-256 of the key) and ``path`` (its file); never the key bytes."""
    return {"name": info.name, "created": info.created.isoformat(),
            "fingerprint": info.fingerprint, "path": str(info.path)}


def key_list_json(folder: Path, keys: Iterable[KeyInfo]) -> JsonObject:
    """``key list --json``: ``folder`` (where the keys are) and ``keys`` (``key_json`` each,
    by name; ``[]`` without keys)."""
    return {"folder": str(folder), "keys": [key_json(k) for k in keys]}


def signed_json(command: str, signed: Signed) -> JsonObject:
    """``signing setup``/``signing remove --json``: ``command``, ``vehicle`` (system/component),
    ``key`` (``key_json`` of the key given; null when removing), ``setup_signing_sent`` (how
    many SETUP_SIGNING went out), ``verified`` (signed traffic answered under strict checking;
    false when removing) and ``signing``: the link's counts, ``good`` (packets verified),
    ``bad_signature`` (signed with another key, replayed or too old) and ``unsigned_dropped``."""
    stats = signed.report.stats
    return {"command": command, "vehicle": str(signed.vehicle.peer),
            "key": None if signed.key is None else key_json(signed.key),
            "setup_signing_sent": signed.report.sends, "verified": signed.report.verified,
            "signing": {"good": stats.good, "bad_signature": stats.bad_signature,
                        "unsigned_dropped": stats.unsigned_dropped}}
