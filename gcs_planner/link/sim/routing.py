"""MAVLink routing between the simulated vehicle's ports, as ArduPilot's ``MAVLink_routing``
(``check_and_forward``) does it, with no sockets.

Each port is a channel number. A message is learned as a route (its sender is reachable on
the channel it came in on), then:

- a HEARTBEAT is processed and forwarded to every other active channel except those its
  sender is known on (``handle_heartbeat``): a second ground station sees the first one;
- RADIO, RADIO_STATUS and ADSB_VEHICLE are processed, never forwarded;
- a message without a target, or for system 0, is processed and forwarded to every other
  channel that has a route;
- a message for another system goes to the channels where that system was heard, and is
  processed here only if it was forwarded nowhere and names our system;
- a message for us (system and component) is only processed.
"""

from __future__ import annotations

from gcs_planner.link.mav import Message, Peer

__all__ = ["Router"]

_NOT_FORWARDED = frozenset({"RADIO", "RADIO_STATUS", "ADSB_VEHICLE"})


class Router:
    """Learned routes of one vehicle ``me``; ``route`` says where a message goes."""

    def __init__(self, me: Peer) -> None:
        self.me = me
        self.routes: list[tuple[Peer, int]] = []  # (sender, channel), in learning order
        self.active: set[int] = set()  # channels that have received MAVLink

    def route(self, msg: Message, channel: int) -> tuple[bool, list[int]]:
        """(process locally, channels to forward ``msg`` to) for ``msg`` in on ``channel``."""
        sender = Peer(msg.get_srcSystem(), msg.get_srcComponent())
        if sender == self.me:  # our own messages looped back
            return True, []
        self.active.add(channel)
        self._learn(sender, channel)
        kind = msg.get_type()
        if kind in _NOT_FORWARDED:
            return True, []
        if kind == "HEARTBEAT":
            sources = {c for p, c in self.routes if p == sender}
            return True, sorted(self.active - sources - {channel})
        system = getattr(msg, "target_system", -1)
        component = getattr(msg, "target_component", -1)
        broadcast_system = system in (0, -1)
        broadcast_component = component in (0, -1)
        match_system = broadcast_system or system == self.me.system
        local = match_system and (broadcast_component or component == self.me.component)
        if local and not broadcast_system and not broadcast_component:
            return True, []
        out: list[int] = []
        for peer, route_channel in self.routes:
            wanted = broadcast_system or (peer.system == system and (
                broadcast_component or peer.component == component or not match_system))
            if wanted and route_channel != channel and route_channel not in out:
                out.append(route_channel)
        return local or (not out and match_system), out

    def _learn(self, sender: Peer, channel: int) -> None:
        if sender.system != 0 and (sender, channel) not in self.routes:
            self.routes.append((sender, channel))
