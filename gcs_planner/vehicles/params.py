"""Parameters as a vehicle serves them: names, MAV_PARAM_TYPE, defaults, write access, and how
values travel in PARAM_VALUE's float field."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["Param", "ParamSet", "Encoding", "UINT8", "INT8", "UINT16", "INT16", "UINT32",
           "INT32", "REAL32"]

# MAV_PARAM_TYPE numbers (common.xml; a test checks them against pymavlink)
UINT8, INT8, UINT16, INT16, UINT32, INT32, REAL32 = 1, 2, 3, 4, 5, 6, 9

Encoding = Literal["c_cast", "bytewise"]
"""How integer values travel in the float field: ArduPilot casts them to float
(``cast_to_float`` in GCS_Param.cpp; MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST), PX4
copies their bytes (``memcpy`` in mavlink_parameters.cpp), as the spec's bytewise encoding
does, which any other autopilot is taken to use."""


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter: its 16-character name, MAV_PARAM_TYPE, default and write access."""

    name: str
    type: int
    default: float
    read_only: bool = False


@dataclass(frozen=True, slots=True)
class ParamSet:
    """A firmware's parameters and the protocol facts around them.

    ``table`` the parameters the simulator serves, in index order; ``encoding`` of integer
    values; ``banner`` the STATUSTEXTs a PARAM_REQUEST_LIST starts with (ArduPilot's
    ``send_banner``); ``unknown_texts``: an unknown name or index gets a STATUSTEXT (PX4
    "[pm] unknown param: NAME") instead of no answer at all (ArduPilot).

    The names of the parameters the simulator's own settings set (None: the firmware has
    none): ``disarm_delay`` (ArduPilot DISARM_DELAY, PX4 COM_DISARM_PRFLT), ``system`` and
    ``component`` ids, ``terrain_enable`` and ``terrain_spacing``; ``arming_check`` (0 skips
    the pre-arm checks), ``runtime`` (saved every 30 s of flight time, AP_Stats).
    """

    table: tuple[Param, ...] = ()
    encoding: Encoding = "bytewise"
    banner: tuple[str, ...] = ()
    unknown_texts: bool = True
    disarm_delay: str | None = None
    system: str | None = None
    component: str | None = None
    terrain_enable: str | None = None
    terrain_spacing: str | None = None
    arming_check: str | None = None
    runtime: str | None = None

    def __post_init__(self) -> None:
        names = {p.name for p in self.table}
        for role in ("disarm_delay", "system", "component", "terrain_enable",
                     "terrain_spacing", "arming_check", "runtime"):
            name = getattr(self, role)
            if name is not None and name not in names:
                raise ValueError(f"{role} parameter {name!r} is not in the table")

    def default(self, name: str) -> float:
        """The default of ``name``; KeyError for one the table lacks."""
        for p in self.table:
            if p.name == name:
                return p.default
        raise KeyError(name)
