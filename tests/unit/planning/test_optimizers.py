"""Contract tests that every optimizer (GSA, CGSA, MFO) must meet, plus their own details."""

import dataclasses

import numpy as np
import pytest

from gcs_planner.planning.algorithms import ALGORITHMS, algorithm
from gcs_planner.planning.chaos import kbest_schedule
from gcs_planner.planning.engine import minimize, minimize_batch
from gcs_planner.planning.gsa import Gsa, GsaConfig, masses
from gcs_planner.planning.mfo import flame_count
from gcs_planner.planning.options import MfoVariant, Optimizer
from gcs_planner.planning.problem import BoxProblem
from gcs_planner.planning.result import Budget


def sphere(X):
    return (X * X).sum(axis=-1)


def rastrigin(X):
    return 10.0 * X.shape[-1] + (X * X - 10.0 * np.cos(2.0 * np.pi * X)).sum(axis=-1)


SPHERE = BoxProblem(sphere, np.full(10, -100.0), np.full(10, 100.0))
RASTRIGIN = BoxProblem(rastrigin, np.full(10, -5.12), np.full(10, 5.12))
SHIFTED = BoxProblem(lambda X: ((X - 3.0) ** 2).sum(-1), np.full(4, 1.0), np.full(4, 2.0))


def run(name, problem, budget, seed):
    return minimize(problem, ALGORITHMS[name](), budget, rng=np.random.default_rng(seed))


@pytest.mark.parametrize("name", ALGORITHMS)
def test_same_seed_gives_identical_result(name):
    a = run(name, RASTRIGIN, Budget(60, 20), 7)
    b = run(name, RASTRIGIN, Budget(60, 20), 7)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert run(name, RASTRIGIN, Budget(60, 20), 8).cost != a.cost


@pytest.mark.parametrize("name", ALGORITHMS)
def test_reaches_below_1e_minus_6_on_a_10d_sphere(name):
    assert run(name, SPHERE, Budget(500, 30), 1).cost < 1e-6


@pytest.mark.parametrize("name", ALGORITHMS)
def test_beats_random_search_on_rastrigin_at_equal_evaluations(name):
    budget = Budget(300, 30)
    evals = budget.agents * budget.iterations
    for seed in range(3):
        rng = np.random.default_rng(100 + seed)
        random_best = rastrigin(rng.uniform(-5.12, 5.12, (evals, 10))).min()
        assert run(name, RASTRIGIN, budget, seed).cost < random_best


@pytest.mark.parametrize("name", ALGORITHMS)
def test_best_stays_inside_the_bounds_when_the_optimum_is_outside(name):
    result = run(name, SHIFTED, Budget(100, 10), 0)
    assert np.all(result.x >= 1.0) and np.all(result.x <= 2.0)
    assert 4.0 <= result.cost < 9.0  # better than the box centre, never past the corner


def test_reference_mfo_clips_to_the_corner_nearest_an_outside_optimum():
    reference = algorithm(Optimizer.MFO, MfoVariant.REFERENCE)  # the paper's re-draws instead
    result = minimize(SHIFTED, reference, Budget(100, 10), rng=np.random.default_rng(0))
    assert result.cost == pytest.approx(4.0, abs=1e-9)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_counts_evaluations_and_keeps_a_monotone_best_so_far_curve(name):
    result = run(name, RASTRIGIN, Budget(40, 12), 0)
    assert result.n_evals == 40 * 12 and result.n_iter == 40
    assert result.history.shape == (40,)
    assert np.all(np.diff(result.history) <= 0)
    assert result.history[-1] == result.cost == pytest.approx(rastrigin(result.x))
    assert result.stop_reason == "max_iter"


@pytest.mark.parametrize("name", ALGORITHMS)
def test_batch_equals_a_loop_of_single_runs(name):
    seeds = np.random.SeedSequence(5).spawn(3)
    batch = minimize_batch(RASTRIGIN, ALGORITHMS[name](), Budget(50, 10),
                           rngs=[np.random.default_rng(s) for s in seeds])
    for result, seed in zip(batch, seeds, strict=True):
        single = minimize(RASTRIGIN, ALGORITHMS[name](), Budget(50, 10),
                          rng=np.random.default_rng(seed))
        np.testing.assert_allclose(result.x, single.x, rtol=1e-12)
        np.testing.assert_allclose(result.history, single.history, rtol=1e-12)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_evaluation_cap_cuts_the_run(name):
    result = run(name, RASTRIGIN, Budget(100, 10, max_evals=255), 0)
    assert result.n_evals == 250 and result.stop_reason == "max_evals"


@pytest.mark.parametrize("name", ALGORITHMS)
def test_callback_returning_true_stops_the_run(name):
    events = []

    def progress(event):
        events.append(event)
        return event.done >= 20

    result = minimize(RASTRIGIN, ALGORITHMS[name](), Budget(100, 10),
                      rng=np.random.default_rng(0), progress=progress)
    assert result.stop_reason == "callback" and result.n_iter == 20
    assert events[-1].best_cost == result.cost


def test_result_arrays_are_read_only():
    result = run(Optimizer.GSA, RASTRIGIN, Budget(5, 4), 0)
    with pytest.raises(ValueError):
        result.x[0] = 1.0


def test_cgsa_with_chaos_fixed_at_one_is_gsa():
    class UnitChaos(Gsa):
        def init(self, X, iterations, draws):
            state = super().init(X, iterations, draws)
            gsa_kbest = kbest_schedule(X.shape[1], iterations, None, GsaConfig().final_percent)
            return dataclasses.replace(state, kbest=gsa_kbest)

    cgsa = minimize(RASTRIGIN, UnitChaos(GsaConfig(chaos="sine")), Budget(50, 10),
                    rng=np.random.default_rng(3))
    gsa = run(Optimizer.GSA, RASTRIGIN, Budget(50, 10), 3)
    np.testing.assert_array_equal(cgsa.x, gsa.x)


def test_masses_give_the_best_agent_the_most_and_the_worst_none():
    M = masses(np.array([[3.0, 1.0, 2.0, 5.0]]))
    assert M.sum() == pytest.approx(1.0)
    assert M[0, 3] == 0.0 and M[0, 1] == M.max()
    np.testing.assert_allclose(M[0], np.array([0.5, 1.0, 0.75, 0.0]) / 2.25)


def test_equal_costs_give_equal_masses():
    np.testing.assert_allclose(masses(np.full((2, 5), 7.0)), 0.2)


def test_mfo_flame_count_falls_from_n_to_1():
    counts = [flame_count(t, 3000, 50) for t in range(1, 3001)]
    assert counts[0] == 50 and counts[-1] == 1
    assert all(a >= b for a, b in zip(counts, counts[1:], strict=False))


@pytest.mark.parametrize("bad, match", [({"iterations": -1}, "iterations"),
                                        ({"agents": 1}, "agents")])
def test_invalid_budgets_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        Budget(**bad)


def test_invalid_gsa_settings_are_refused():
    with pytest.raises(ValueError, match="chaos"):
        GsaConfig(chaos="logistic")
