"""MFO's two named variants: each equals a plain transcription of its published code, both are
seeded and bit-identical across batches and executors, and requests name them."""

import math

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.executors import open_executor
from gcs_planner.planning.algorithms import ALGORITHMS, algorithm
from gcs_planner.planning.engine import minimize, minimize_batch, spawn_generators
from gcs_planner.planning.experiment import Table1Settings, run_table1
from gcs_planner.planning.mfo import MFO_VARIANTS, Mfo, MfoConfig, flame_count
from gcs_planner.planning.options import MfoVariant, Optimizer
from gcs_planner.planning.problem import BoxProblem
from gcs_planner.planning.result import Budget
from gcs_planner.request import parse_request

LOWER, UPPER = [-3.0, -1.0, 0.0], [2.0, 4.0, 5.0]
AGENTS, ITERATIONS, STEPS = 6, 20, 5


def tilted(x):
    """A cost with no ties, one value per position (list of floats)."""
    return sum((i + 1.0) * (v - 0.3 * i) ** 2 for i, v in enumerate(x)) + 0.1 * x[0] * x[1]


class Recorder:
    """A box problem that keeps every population it is asked to cost."""

    def __init__(self):
        self.lower, self.upper = np.array(LOWER), np.array(UPPER)
        self.seen = []

    def cost(self, X):
        self.seen.append(X[0].copy())
        return np.array([[tilted(list(row)) for row in X[0]]])


def spiral(distance, s, centre):
    return distance * math.exp(s) * math.cos(2.0 * math.pi * s) + centre


def clip(values):
    return [min(max(v, lo), hi) for v, lo, hi in zip(values, LOWER, UPPER, strict=True)]


def redraw(values, fresh):
    """Rashedi's ``space_bound``: a coordinate outside the box is drawn anew inside it."""
    return [v if lo <= v <= hi else lo + (hi - lo) * u
            for v, u, lo, hi in zip(values, fresh, LOWER, UPPER, strict=True)]


def first_positions(rng, variant):
    """The populations a plain loop of the variant's update rule evaluates, from ``rng``, and
    how many coordinates left the box.

    Both: Mirjalili's ``MFO.m`` spiral (t per moth and dimension, moths past the flame count
    about the last flame). paper: at the distance to their own flame (``MFO.m``), greedy
    with flames = the sorted moths (mealpy 3.0.3 ``OriginalMFO.evolve``), out-of-box
    coordinates re-drawn. reference: at the distance to the flame they spiral about (eq.
    3.13), flames = best N of flames and current moths, clipped.
    """
    dims = len(LOWER)
    paper = variant == "paper"
    width = [hi - lo for lo, hi in zip(LOWER, UPPER, strict=True)]
    start = rng.random((AGENTS, dims))
    moths = [[lo + w * u for lo, w, u in zip(LOWER, width, row, strict=True)] for row in start]
    if paper:
        rng.random((AGENTS, dims))  # the first ask's redraws: every moth starts inside
    costs = [tilted(m) for m in moths]
    flames, flame_costs = [], []
    seen, outside = [list(moths)], 0
    for t in range(1, STEPS):
        n = round(AGENTS - t * (AGENTS - 1) / ITERATIONS)
        a = -1.0 - t / ITERATIONS
        if paper:
            order = sorted(range(AGENTS), key=lambda i: costs[i])
            flames = [moths[i] for i in order]
        else:
            pool = sorted(zip(flame_costs + costs, flames + moths, strict=True),
                          key=lambda pair: pair[0])[:AGENTS]
            flame_costs, flames = [c for c, _ in pool], [f for _, f in pool]
        draws = rng.random((AGENTS, dims))
        fresh = rng.random((AGENTS, dims)) if paper else None  # for the next ask
        new = []
        for i in range(AGENTS):
            own = flames[i]
            centre = own if i < n else flames[n - 1]
            gap_to = own if paper else centre
            moved = [spiral(abs(gap_to[d] - moths[i][d]), (a - 1.0) * draws[i][d] + 1.0,
                            centre[d]) for d in range(dims)]
            outside += sum(not lo <= v <= hi for v, lo, hi in zip(moved, LOWER, UPPER,
                                                                   strict=True))
            new.append(redraw(moved, fresh[i]) if paper else clip(moved))
        seen.append(new)
        new_costs = [tilted(m) for m in new]
        if paper:  # greedy: a moth moves only to a better place
            for i in range(AGENTS):
                if new_costs[i] < costs[i]:
                    moths[i], costs[i] = new[i], new_costs[i]
        else:
            moths, costs = new, new_costs
    return seen, outside


@pytest.mark.parametrize("variant", list(MfoVariant))
def test_first_steps_equal_a_plain_transcription_of_the_variants_code(variant):
    problem = Recorder()
    minimize(problem, Mfo(MFO_VARIANTS[variant]), Budget(ITERATIONS, AGENTS),
             rng=spawn_generators(11, 1)[0])
    expected, outside = first_positions(spawn_generators(11, 1)[0], variant)
    assert [flame_count(t, ITERATIONS, AGENTS) for t in range(1, STEPS)] == \
        [round(AGENTS - t * (AGENTS - 1) / ITERATIONS) for t in range(1, STEPS)]
    for step, (ours, theirs) in enumerate(zip(problem.seen, expected, strict=False)):
        np.testing.assert_allclose(ours, np.array(theirs), rtol=1e-13, atol=1e-13,
                                   err_msg=f"step {step + 1}")
    assert len(problem.seen) == ITERATIONS and not np.array_equal(expected[1], expected[2])
    assert outside > 0  # the bound handling was exercised


def test_the_paper_variant_is_the_default_everywhere():
    assert ALGORITHMS[Optimizer.MFO]().config == MFO_VARIANTS[MfoVariant.PAPER]
    assert algorithm(Optimizer.MFO).config == MFO_VARIANTS[MfoVariant.PAPER]
    assert Table1Settings().mfo_variant is MfoVariant.PAPER
    assert parse_request({"terrain": {"paper": "simple"}}).planner.mfo_variant \
        is MfoVariant.PAPER
    assert MFO_VARIANTS[MfoVariant.REFERENCE] == MfoConfig()


SPHERE = BoxProblem(lambda X: (X * X).sum(axis=-1), np.full(10, -100.0), np.full(10, 100.0))


@pytest.mark.parametrize("variant", list(MfoVariant))
def test_both_variants_converge_on_a_sphere(variant):
    result = minimize(SPHERE, algorithm(Optimizer.MFO, variant), Budget(500, 30),
                      rng=np.random.default_rng(1))
    assert result.cost < 1e-12


def test_the_paper_variant_redraws_what_leaves_the_box_and_the_reference_clips():
    shifted = BoxProblem(lambda X: ((X - 3.0) ** 2).sum(-1), np.full(4, 1.0), np.full(4, 2.0))
    runs = {variant: minimize(shifted, algorithm(Optimizer.MFO, variant), Budget(100, 10),
                              rng=np.random.default_rng(0)) for variant in MfoVariant}
    assert runs[MfoVariant.REFERENCE].cost == pytest.approx(4.0, abs=1e-9)  # on the corner
    paper = runs[MfoVariant.PAPER]  # a coordinate past 2 is re-drawn, never set to 2
    assert np.all((paper.x >= 1.0) & (paper.x < 2.0)) and 4.0 < paper.cost < 9.0


@pytest.mark.parametrize("variant", list(MfoVariant))
def test_a_batch_equals_single_runs_bit_for_bit(variant):
    rngs = spawn_generators(5, 3)
    batch = minimize_batch(SPHERE, algorithm(Optimizer.MFO, variant), Budget(60, 12),
                           rngs=rngs)
    for result, rng in zip(batch, spawn_generators(5, 3), strict=True):
        single = minimize(SPHERE, algorithm(Optimizer.MFO, variant), Budget(60, 12), rng=rng)
        np.testing.assert_array_equal(result.x, single.x)
        np.testing.assert_array_equal(result.history, single.history)
    again = minimize(SPHERE, algorithm(Optimizer.MFO, variant), Budget(60, 12),
                     rng=spawn_generators(6, 1)[0])
    assert again.cost != batch[0].cost


def test_the_variants_differ_and_table1_is_the_same_on_a_process_pool():
    tables = {}
    for variant in MfoVariant:
        settings = Table1Settings(runs=3, iterations=30, algorithms=(Optimizer.MFO,),
                                  mfo_variant=variant)
        here = run_table1(settings)
        with open_executor(2) as pool:
            there = run_table1(settings, executor=pool)
        for a, b in zip(here, there, strict=True):
            np.testing.assert_array_equal(a.costs, b.costs)
            np.testing.assert_array_equal(a.best_path, b.best_path)
        tables[variant] = np.concatenate([s.costs for s in here])
    assert not np.array_equal(tables[MfoVariant.PAPER], tables[MfoVariant.REFERENCE])


def test_an_unknown_variant_is_one_error_naming_the_key():
    with pytest.raises(InputError) as info:
        parse_request({"terrain": {"paper": "simple"},
                       "planner": {"algorithm": "mfo", "mfo_variant": "mealpy"}})
    assert info.value.field == "planner.mfo_variant"
    assert "paper, reference" in str(info.value) and "'mealpy'" in str(info.value)
    request = parse_request({"terrain": {"paper": "simple"},
                             "planner": {"mfo_variant": "reference"}})
    assert request.planner.mfo_variant is MfoVariant.REFERENCE
    with pytest.raises(ValueError, match="mfo_variant"):
        Table1Settings(mfo_variant="mealpy")
    with pytest.raises(ValueError, match="t_per"):
        MfoConfig(t_per="agent")


def test_bench_refuses_an_unknown_variant_naming_the_option(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "table1", "--mfo-variant", "mealpy"])
    err = capsys.readouterr().err.strip()
    assert exit_info.value.code == 2 and len(err.splitlines()) == 1 and "--mfo-variant" in err


def test_bench_prints_the_variant_it_ran(capsys):
    assert main(["--quiet", "bench", "table1", "--runs", "2", "--iterations", "5",
                 "--algorithms", "mfo", "--mfo-variant", "reference"]) == 0
    out = capsys.readouterr().out
    assert "MFO: reference" in out and "316.95" in out and "325.22" in out


def test_a_route_request_s_variant_is_the_one_that_runs():
    from gcs_planner.planning.planner import plan_route
    from tests.route_samples import ridge_request

    def plan(variant: str) -> np.ndarray:
        request = ridge_request(algorithm="mfo", mfo_variant=variant, iterations=30, agents=12)
        return plan_route(request, rng=np.random.default_rng(5)).history

    paper, reference = plan("paper"), plan("reference")
    assert np.array_equal(paper, plan("paper"))  # seeded: the same run again
    assert not np.array_equal(paper, reference)  # the variant reaches the optimizer
    with pytest.raises(ValueError, match="mfo_variant must be one of paper, reference"):
        ridge_request(algorithm="mfo", mfo_variant="mealpy")
