"""The model of how ArduPlane flies a run of waypoints' altitudes, against a brute-force
integration of its rule (a target sloped along legs changing ALT_SLOPE_MIN or more, else
the next altitude at once; the plane lagging it by ``lag_m`` of flight), and the commands
that make it fly a profile."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.vehicles.plane_altitude import (
    _response,
    commanded_altitudes,
    flown_altitudes,
)

LAG_M = 100.0


def euler(s_wp: np.ndarray, z_wp: np.ndarray, lag_m: float, y0: float, step: float = 0.01,
          slope_min_m: float = 15.0) -> tuple[np.ndarray, np.ndarray]:
    s = np.arange(s_wp[0], s_wp[-1], step)
    y, out = y0, np.empty(len(s))
    for k, x in enumerate(s):
        i = min(int(np.searchsorted(s_wp, x, side="right")) - 1, len(s_wp) - 2)
        z0, z1 = z_wp[i], z_wp[i + 1]
        frac = (x - s_wp[i]) / (s_wp[i + 1] - s_wp[i])
        target = z1 if abs(z1 - z0) < slope_min_m else z0 + frac * (z1 - z0)
        out[k] = y
        y += (target - y) * step / lag_m
    return s, out


def test_flown_altitudes_match_a_brute_force_integration() -> None:
    s_wp = np.array([0.0, 60.0, 110.0, 400.0, 450.0, 900.0, 950.0])
    z_wp = np.array([500.0, 508.0, 503.0, 540.0, 536.0, 500.0, 512.0])  # small and large
    s, brute = euler(s_wp, z_wp, LAG_M, y0=495.0)
    model = flown_altitudes(s_wp, z_wp, LAG_M, s, y0=495.0)
    assert np.abs(model - brute).max() < 0.05


def test_the_response_matrix_is_the_model_for_small_steps() -> None:
    rng = np.random.default_rng(3)
    s_wp = np.cumsum(np.r_[0.0, rng.uniform(20.0, 60.0, 30)])
    z_wp = 500.0 + np.cumsum(np.r_[0.0, rng.uniform(-6.0, 6.0, 30)])
    s = np.linspace(0.0, s_wp[-1], 777)
    a, b = _response(s_wp, LAG_M, s)
    assert a @ z_wp + b * 497.0 == pytest.approx(flown_altitudes(s_wp, z_wp, LAG_M, s,
                                                                 y0=497.0), abs=1e-9)


def test_commands_make_the_plane_fly_a_bumpy_slope_much_closer_than_the_profile_does() -> None:
    s_wp = np.arange(0.0, 2001.0, 50.0)
    s = np.arange(0.0, 2000.0, 5.0)
    target = 500.0 + 0.08 * np.clip(s - 300.0, 0.0, None) + 3.0 * np.sin(s / 120.0)
    z = commanded_altitudes(s_wp, s, target, np.ones(len(s)), LAG_M,
                            max_step_m=np.full(len(s_wp) - 1, 14.0))
    assert z[0] == pytest.approx(target[0])
    flown = flown_altitudes(s_wp, z, LAG_M, s)
    plain = flown_altitudes(s_wp, np.interp(s_wp, s, target), LAG_M, s)
    led, held = np.abs(flown - target).max(), np.abs(plain - target).max()
    assert held > 6.0  # commanded at the profile, the lag costs the height
    assert led < held / 3.0, (led, held)


def test_each_leg_steps_by_no_more_than_it_is_allowed() -> None:
    """A cliff the plane cannot climb: the commands climb as steeply as they may (5 m a
    leg here) and no more, and the plane flies short of the cliff's top."""
    s_wp = np.arange(0.0, 1001.0, 50.0)
    s = np.arange(0.0, 1000.0, 5.0)
    target = np.where(s < 500.0, 500.0, 560.0)
    z = commanded_altitudes(s_wp, s, target, np.ones(len(s)), LAG_M,
                            max_step_m=np.full(len(s_wp) - 1, 5.0))
    assert np.abs(np.diff(z)).max() <= 5.0 + 1e-9
    assert np.isclose(np.abs(np.diff(z)), 5.0).sum() >= 8  # it climbs at its limit
    assert flown_altitudes(s_wp, z, LAG_M, s)[s >= 500.0].min() < 530.0


def test_solving_in_windows_flies_as_one_solve_of_the_whole_run(monkeypatch) -> None:
    import gcs_planner.vehicles.plane_altitude as model

    s_wp = np.arange(0.0, 8001.0, 40.0)  # 201 waypoints: four windows
    s = np.arange(0.0, 8000.0, 5.0)
    target = 500.0 + 40.0 * np.sin(s / 700.0) + 4.0 * np.sin(s / 90.0)
    args = (s_wp, s, target, np.ones(len(s)), LAG_M)
    steps = np.full(len(s_wp) - 1, 14.0)
    windowed = flown_altitudes(s_wp, commanded_altitudes(*args, max_step_m=steps), LAG_M, s)
    monkeypatch.setattr(model, "WINDOW", 10_000)
    whole = flown_altitudes(s_wp, commanded_altitudes(*args, max_step_m=steps), LAG_M, s)
    assert np.abs(whole - target).max() < 2.0
    assert np.abs(windowed - whole).max() < 0.2
