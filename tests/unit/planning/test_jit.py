"""The compiled kernels work, uncached, where numba finds nowhere to write its cache."""

import os
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pytest

from gcs_planner.planning.algorithms import ALGORITHMS
from gcs_planner.planning.engine import minimize
from gcs_planner.planning.experiment import Table1Settings, paper_problem
from gcs_planner.planning.options import Optimizer
from gcs_planner.planning.result import Budget
from gcs_planner.terrain.synthetic import simple_environment

RUN = """
import numpy as np
from gcs_planner.planning import cost, gsa_kernels, problem
from gcs_planner.planning.engine import minimize
from gcs_planner.planning.algorithms import ALGORITHMS
from gcs_planner.planning.experiment import Table1Settings, paper_problem
from gcs_planner.planning.options import Optimizer
from gcs_planner.planning.result import Budget
from gcs_planner.terrain.synthetic import simple_environment

result = minimize(paper_problem(simple_environment(), Table1Settings()),
                  ALGORITHMS[Optimizer.CGSA](), Budget(20, 10), rng=np.random.default_rng(1))
# compiled on first use: the module names now hold numba's dispatchers
caches = {type(k._cache).__name__ for k in (cost._segment_sums, problem._column_ground,
                                            gsa_kernels.gsa_move, gsa_kernels.redraw_outside)}
print(sorted(caches), repr(result.cost))
"""


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(numba.config, "CACHE_LOCATOR_CLASSES"),
                    reason="this numba cannot be told to find no cache location")
def test_kernels_compile_per_process_when_no_cache_location_is_writable(tmp_path):
    (tmp_path / "no_cache_here.py").write_text(textwrap.dedent("""
        from numba.core.caching import InTreeCacheLocator

        class Nowhere(InTreeCacheLocator):
            @classmethod
            def from_function(cls, py_func, py_file):
                return None
    """))
    env = dict(os.environ, NUMBA_CACHE_LOCATOR_CLASSES="no_cache_here.Nowhere",
               PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))
    done = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    expected = minimize(paper_problem(simple_environment(), Table1Settings()),
                        ALGORITHMS[Optimizer.CGSA](), Budget(20, 10), rng=np.random.default_rng(1))
    assert done.stdout.split() == ["['NullCache']", repr(expected.cost)]
