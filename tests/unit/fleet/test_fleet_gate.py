"""The fleet's departure gate: a failure before it opens keeps all on the ground, after it
the others fly on; the operator's stop halts everyone still holding, whatever the names."""

from __future__ import annotations

import threading

import pytest

from gcs_planner.app.fleet_gate import Gate as _Gate
from gcs_planner.app.fleet_gate import NotStarted as _NotStarted


def _depart_in_thread(gate: _Gate, name: str, hold_s: float) -> dict[str, object]:
    outcome: dict[str, object] = {}

    def run() -> None:
        try:
            gate.depart(name, hold_s)
            outcome["departed"] = True
        except _NotStarted as err:
            outcome["error"] = str(err)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    outcome["thread"] = thread
    return outcome


@pytest.mark.parametrize("name", ["interrupted", "stopped", "a"])
def test_a_failure_after_the_gate_opened_does_not_ground_the_others_whatever_its_name(name):
    gate = _Gate((name, "b"), lambda _name: None)
    first = _depart_in_thread(gate, name, 0.0)
    holding = _depart_in_thread(gate, "b", 0.4)
    first["thread"].join(5)  # type: ignore[attr-defined]
    assert first.get("departed") is True and gate.opened_at is not None
    gate.fail(name)  # it departed, then failed in the air
    holding["thread"].join(5)  # type: ignore[attr-defined]
    assert holding.get("departed") is True, holding.get("error")
    assert gate.failed == []


def test_a_failure_before_the_gate_opened_keeps_everyone_on_the_ground():
    gate = _Gate(("interrupted", "b"), lambda _name: None)
    waiting = _depart_in_thread(gate, "b", 0.0)
    gate.fail("interrupted")
    waiting["thread"].join(5)  # type: ignore[attr-defined]
    assert "interrupted failed, so no vehicle departs" in str(waiting.get("error"))


def test_the_operators_stop_halts_a_vehicle_in_its_hold():
    gate = _Gate(("a", "b"), lambda _name: None)
    first = _depart_in_thread(gate, "a", 0.0)
    holding = _depart_in_thread(gate, "b", 30.0)
    first["thread"].join(5)  # type: ignore[attr-defined]
    holding["thread"].join(0.2)  # type: ignore[attr-defined]
    gate.stop()
    holding["thread"].join(5)  # type: ignore[attr-defined]
    assert "stopped during its hold" in str(holding.get("error"))
    assert "b" not in gate.departed
