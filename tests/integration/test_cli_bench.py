"""``gcs-planner bench table1`` as a user runs it: table, JSON and one-line errors."""

import json
import socket

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.planning.experiment import Table1Settings, paper_problem
from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS


@pytest.fixture(scope="module")
def table1_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "table1.json"
    code = main(["--quiet", "bench", "table1", "--runs", "3", "--iterations", "80",
                 "--check", "segments", "--json", str(out)])
    assert code == 0
    return json.loads(out.read_text())


@pytest.mark.slow
def test_json_has_every_figure_per_environment_and_algorithm(table1_json):
    for env in ("simple", "complex"):
        for alg in ("MFO", "GSA", "CGSA"):
            entry = table1_json["environments"][env][alg]
            assert entry["best"] <= entry["mean"] <= entry["worst"]
            assert 0.0 <= entry["feasible_rate"] <= 1.0 and entry["seconds_per_run"] > 0
            assert set(entry["breakdown"]) == {"F", "F1", "F2", "F3", "F4"}
            assert len(entry["mean_curve"]) == 80


def test_json_best_equals_the_cost_of_its_best_path_recomputed(table1_json):
    settings = Table1Settings(check="segments")
    for env, algorithms in table1_json["environments"].items():
        problem = paper_problem(PAPER_ENVIRONMENTS[env](), settings)
        for entry in algorithms.values():
            path = np.array(entry["best_path"])
            parts = problem.evaluate(path[1:-1, 1:].ravel()).as_dict()
            assert parts["F"] == pytest.approx(entry["best"], rel=1e-12)
            assert parts == pytest.approx(entry["breakdown"], rel=1e-12)


def test_one_worker_gives_the_figures_of_the_default_pool(table1_json, tmp_path):
    out = tmp_path / "one.json"
    assert main(["--quiet", "bench", "table1", "--runs", "3", "--iterations", "80",
                 "--check", "segments", "--json", str(out), "--workers", "1"]) == 0
    one = json.loads(out.read_text())
    for env, algorithms in table1_json["environments"].items():
        for alg, entry in algorithms.items():
            timing = {"seconds_per_run"}
            assert {k: v for k, v in one["environments"][env][alg].items() if k not in timing} \
                == {k: v for k, v in entry.items() if k not in timing}


def test_an_unreachable_scheduler_is_one_line_naming_the_option(capsys):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    code = main(["bench", "table1", "--runs", "1", "--scheduler", f"127.0.0.1:{port}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "'--scheduler'" in err and "no Dask scheduler answered" in err


@pytest.mark.slow
def test_table_is_printed_beside_the_papers_figures(capsys):
    assert main(["--quiet", "bench", "table1", "--runs", "2", "--iterations", "5",
                 "--algorithms", "cgsa"]) == 0
    out = capsys.readouterr().out
    assert "287.88" in out and "304.29" in out and "CGSA mean" in out


@pytest.mark.parametrize("argv, option", [
    (["--planes", "2"], "--planes"), (["--agents", "1"], "--agents"),
    (["--iterations", "-3"], "--iterations"), (["--algorithms", "pso"], "--algorithms"),
    (["--units", "grad"], "--units"), (["--check", "all"], "--check"),
    (["--planes", "100000"], "--planes"),  # grew past 2.7 GB before the cap
    (["--workers", "0"], "--workers"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--scheduler"),
])
def test_invalid_options_give_one_line_naming_the_option_and_exit_2(argv, option, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "table1", *argv])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and option in err


def test_a_benchmark_that_would_run_for_days_is_refused_before_it_starts(capsys):
    code = main(["bench", "table1", "--iterations", "100000", "--runs", "1000"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "the benchmark (2 maps x 3 algorithms x 1000 runs x 100000 iterations" in err
    assert "more than the 2 h 00 min allowed" in err
