"""The paper's experiment: seeded, reproducible, and close to the paper's CGSA figures."""

import numpy as np
import pytest

from gcs_planner.planning.experiment import PAPER_TABLE1, Table1Settings, run_table1
from gcs_planner.planning.options import Optimizer


def test_same_seed_gives_the_same_table():
    settings = Table1Settings(runs=2, iterations=40, algorithms=(Optimizer.CGSA, Optimizer.MFO))
    first, second = run_table1(settings), run_table1(settings)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.costs, b.costs)
        np.testing.assert_array_equal(a.best_path, b.best_path)


def test_best_path_runs_from_start_to_goal_and_curve_falls():
    (stats,) = run_table1(Table1Settings(runs=2, iterations=250, algorithms=(Optimizer.GSA,),
                                         environments=("simple",)))
    np.testing.assert_allclose(stats.best_path[[0, -1]], [[1, 5, 10], [201, 190, 70]])
    assert stats.best_path.shape == (11, 3)
    assert len(stats.mean_curve) == 100 and stats.curve_iterations[-1] == 250
    assert np.all(np.diff(stats.mean_curve) <= 0)
    assert stats.costs.min() == pytest.approx(stats.breakdown["F"])


@pytest.mark.slow
@pytest.mark.parametrize("environment", ["simple", "complex"])
def test_cgsa_at_paper_settings_is_near_the_paper_and_beats_gsa(environment):
    settings = Table1Settings(runs=4, algorithms=(Optimizer.GSA, Optimizer.CGSA),
                              environments=(environment,))
    gsa, cgsa = run_table1(settings)
    paper_mean = PAPER_TABLE1[environment][Optimizer.CGSA][0]
    assert cgsa.mean == pytest.approx(paper_mean, rel=0.02)
    assert cgsa.mean < gsa.mean
    assert cgsa.feasible_rate >= 0.75


@pytest.mark.parametrize("bad, match", [({"runs": 0}, "runs"), ({"algorithms": ("PSO",)}, "PSO"),
                                        ({"planes": 2}, "planes"),
                                        ({"units": "grad"}, "units")])
def test_invalid_settings_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        Table1Settings(**bad)
