"""The simulated vehicle's own terrain database at work (ArduPilot AP_Terrain): what it
asks for and reports, the arming check and the failsafe; a vehicle without one
(``SimConfig.has_terrain_database`` False) does none of it."""

from __future__ import annotations

from gcs_planner.link.mav import Message
from gcs_planner.link.sim.core import VehicleCore
from gcs_planner.link.sim.terrain import VehiclePosition
from gcs_planner.vehicles.protocol import TERRAIN_FRAMES

__all__ = ["TerrainHooks", "TERRAIN_UPDATE_S"]

TERRAIN_UPDATE_S = 1.0  # AP_Terrain::update runs at 1 Hz


class TerrainHooks(VehicleCore):
    """TERRAIN_REQUEST/REPORT/DATA/CHECK, terrain-frame arming and the terrain failsafe."""

    def _terrain_position(self) -> VehiclePosition | None:
        """Where the vehicle is, for the terrain database; None without a position yet
        (``send_request`` and ``update`` wait for ``ahrs.get_location``)."""
        f, home = self.flight, self._home
        if home is None:
            return None
        return VehiclePosition(round(f.lat * 1e7), round(f.lon * 1e7), f.alt, home)

    def _terrain_datum(self, lat_deg: float, lon_deg: float) -> float | None:
        assert self.terrain_db is not None
        return self.terrain_db.follow_datum(round(lat_deg * 1e7), round(lon_deg * 1e7),
                                            self.flight.home)

    def _terrain_update(self, now: float) -> None:
        if self.terrain_db is None or not self.streams.due_every(
                "TERRAIN_UPDATE", TERRAIN_UPDATE_S, now):
            return
        here = self._terrain_position()
        if here is not None:
            self.terrain_db.update(here, self.server.mission, self.server.version)

    def _terrain_message(self, name: str, now: float) -> Message | None:
        """One pass of the EXTRA3 stream's MSG_TERRAIN_REPORT / MSG_TERRAIN_REQUEST."""
        here = self._terrain_position()
        if self.terrain_db is None or here is None:
            return None
        if name == "TERRAIN_REPORT":
            return self.terrain_db.report(here.lat_e7, here.lon_e7, here, extrapolate=True)
        return self.terrain_db.request(now, here.lat_e7, here.lon_e7)

    def _on_terrain(self, msg: Message) -> list[Message]:
        """TERRAIN_DATA is stored; TERRAIN_CHECK gets a TERRAIN_REPORT for its point
        (``AP_Terrain::handle_terrain_check``, no extrapolation)."""
        if self.terrain_db is None:
            return []
        if msg.get_type() == "TERRAIN_DATA":
            self.terrain_db.on_data(msg)
            return []
        here = self._terrain_position()
        return [self.terrain_db.report(msg.lat, msg.lon, here, extrapolate=False)]

    def _terrain_refusal(self) -> str | None:
        """``AP_Arming::terrain_checks``: only a mission with terrain-frame items needs the
        database (``AP_Mission::contains_terrain_alt_items``)."""
        if not any(item.positional and item.frame in TERRAIN_FRAMES
                   for item in self.server.mission):
            return None
        if self.terrain_db is None:
            return "terrain disabled"
        return None if self.terrain_db.ready() else "waiting for terrain data"

    def _terrain_failsafe(self, now: float) -> list[Message]:
        """``Copter::failsafe_terrain_on_event``: disarm on the ground, else RTL."""
        self.flight.terrain_missing = False
        out = [self._text("Failsafe: Terrain data missing", 2)]
        rtl = self.facts.modes.rtl
        if self.flight.on_ground or rtl is None:
            return [*out, *self._disarm(now, "terrain failsafe")]
        return [*out, *self._set_mode(rtl, now)[1]]
