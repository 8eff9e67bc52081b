"""Fake-clock link between transfer machines and a ``SimVehicle``: no sockets, no sleep."""

from __future__ import annotations

import numpy as np

from gcs_planner.link.faults import FaultConfig, FaultShim
from gcs_planner.link.mav import GCS, Codec, Message, Peer
from gcs_planner.link.sim.vehicle import SimVehicle
from gcs_planner.link.transfer import Transfer

__all__ = ["Loopback"]


class Loopback:
    """A shared radio link on a fake clock: every GCS hears every vehicle packet.

    Packets are really packed and parsed (headers, source ids) and pass the fault shim in
    each direction. ``run`` drives one machine until it is done; time jumps in ``step_s``.
    """

    def __init__(self, vehicle: SimVehicle, *, faults: FaultConfig | None = None,
                 seed: int = 0, me: Peer = GCS, step_s: float = 0.005) -> None:
        self.vehicle = vehicle
        self.now = 0.0
        self.step_s = step_s
        config = faults if faults is not None else FaultConfig()
        up, down = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        self.up: FaultShim[bytes] = FaultShim(config, rng=up)
        self.down: FaultShim[bytes] = FaultShim(config, rng=down)
        self._vehicle_codec = Codec(vehicle.me)
        self.me = me
        self._codecs: dict[Peer, Codec] = {me: Codec(me)}
        self.inbox: dict[Peer, list[Message]] = {me: []}
        self.sent_by_vehicle: list[Message] = []

    def send(self, msgs: list[Message], sender: Peer | None = None) -> None:
        """Put messages from a GCS (ours by default) on the up-link."""
        peer = self.me if sender is None else sender
        if peer not in self._codecs:
            self._codecs[peer], self.inbox[peer] = Codec(peer), []
        for msg in msgs:
            self.up.push(self._codecs[peer].pack(msg), self.now)

    def _vehicle_sends(self, msgs: list[Message]) -> None:
        for msg in msgs:
            self.down.push(self._vehicle_codec.pack(msg), self.now)

    def _deliver(self, machine: Transfer | None) -> bool:
        moved = False
        for data in self.up.pop_due(self.now):
            for msg in self._vehicle_codec.parse(data):
                self._vehicle_sends(self.vehicle.on_message(msg, self.now))
            moved = True
        for data in self.down.pop_due(self.now):
            for peer, codec in self._codecs.items():
                for msg in codec.parse(data):
                    self.inbox[peer].append(msg)
                    if peer == self.me:
                        self.sent_by_vehicle.append(msg)
                        if machine is not None:
                            self.send(machine.on_message(msg, self.now))
            moved = True
        return moved

    def advance(self, seconds: float, machine: Transfer | None = None) -> None:
        """Let ``seconds`` of fake time pass, ticking everyone."""
        end = self.now + seconds
        while self.now < end and not (machine is not None and machine.done):
            self._step(machine)

    def _step(self, machine: Transfer | None) -> None:
        while self._deliver(machine):
            pass
        self._vehicle_sends(self.vehicle.on_tick(self.now))
        if machine is not None:
            self.send(machine.on_tick(self.now))
        if not self._deliver(machine):
            self.now += self.step_s

    def run(self, machine: Transfer, *, limit_s: float = 600.0) -> Transfer:
        """Start ``machine`` and drive it to its end (or ``limit_s`` of fake time)."""
        self.send(machine.start(self.now))
        end = self.now + limit_s
        while not machine.done and self.now < end:
            self._step(machine)
        return machine
