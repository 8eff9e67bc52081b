"""Talk to a ``SimVehicle`` directly, as its server would: messages through the wire codec
(so they carry our GCS ids), answers collected, on the test's own clock."""

from __future__ import annotations

from collections.abc import Callable

from gcs_planner.link.mav import GCS, Codec, Message, mavlink
from gcs_planner.link.sim import SimVehicle

__all__ = ["send_to", "of_type", "command_ack", "run_ticks"]


def send_to(vehicle: SimVehicle, msg: Message, now: float) -> list[Message]:
    """Everything the vehicle answers to ``msg`` at ``now``."""
    codec = Codec(GCS)
    return [out for m in codec.parse(codec.pack(msg)) for out in vehicle.on_message(m, now)]


def of_type(msgs: list[Message], kind: str) -> list[Message]:
    return [m for m in msgs if m.get_type() == kind]


def command_ack(vehicle: SimVehicle, now: float, command: int, *params: float
                ) -> tuple[int, list[Message]]:
    """COMMAND_LONG ``command``: the result of its one COMMAND_ACK, and everything sent."""
    p = [*params, *[0.0] * (7 - len(params))]
    out = send_to(vehicle, mavlink.MAVLink_command_long_message(1, 1, command, 0, *p), now)
    acks = [m.result for m in out if m.get_type() == "COMMAND_ACK" and m.command == command]
    assert len(acks) == 1, out
    return acks[0], out


def run_ticks(vehicle: SimVehicle, start: float, end: float, step: float = 0.02, *,
              until: Callable[[SimVehicle], bool] | None = None) -> tuple[list[Message], float]:
    """Tick from ``start`` to ``end`` (or until ``until(vehicle)``); (all sent, last time)."""
    out: list[Message] = []
    now = start
    while now < end:
        out += vehicle.on_tick(now)
        if until is not None and until(vehicle):
            break
        now = round(now + step, 9)
    return out, now
