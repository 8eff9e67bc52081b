"""Fixtures shared across test modules.

The suite writes only to temporary folders and leaves the checkout as it found it: the
user's state folder (upload backups) is a temporary one, Hypothesis keeps no example
database and its caches (``.hypothesis/``) go to a temporary folder, and so does
matplotlib's cache. Tool caches
that are gitignored stay where their tools put them (``__pycache__``, numba's cache beside
the modules, ``.pytest_cache``).

The simulator, SITL and recorder fixtures (``sim_udp``, ``gcs``, ``sitl``...) come from the
installed plugin ``gcs_planner.testing.plugin`` (docs/testing.md).
"""

import atexit
import shutil
import tempfile

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

# Hypothesis keeps caches (constants, unicode data) in .hypothesis/ of the working directory
# even without an example database: both go to a folder removed after the run.
_HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="gcs-planner-hypothesis-")
atexit.register(shutil.rmtree, _HYPOTHESIS_HOME, ignore_errors=True)
set_hypothesis_home_dir(_HYPOTHESIS_HOME)
settings.register_profile("no-database", database=None)
settings.load_profile("no-database")


FAST_TIER = "not slow and not sitl"


def pytest_configure(config: pytest.Config) -> None:
    """The project's own tests run the fast tier unless ``-m`` says otherwise (``-m ""``:
    every tier, as .ci/run does). Set here, not in addopts, so that ``pytest examples`` (a
    user's tests, which this file does not reach) runs all of its tests."""
    given = any(arg == "-m" or (arg.startswith("-m") and not arg.startswith("--"))
                for arg in config.invocation_params.args)
    if not given and not config.option.markexpr:
        config.option.markexpr = FAST_TIER


@pytest.fixture(scope="session", autouse=True)
def _caches_in_tmp(tmp_path_factory):
    """matplotlib's font cache (``~/.config/matplotlib`` otherwise), once per session; and a
    state folder for what runs before any test's own (a module-scoped fixture's flight)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("MPLCONFIGDIR", str(tmp_path_factory.mktemp("matplotlib")))
    mp.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("session-state")))
    yield
    mp.undo()


@pytest.fixture(autouse=True)
def _state_in_tmp(tmp_path_factory, monkeypatch):
    """Vehicle-mission backups go to ``$XDG_STATE_HOME/gcs-planner/backups`` and signing keys
    to ``$XDG_CONFIG_HOME/gcs-planner/keys``: temporary folders per test (subprocesses
    inherit them), never the user's or the checkout."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state")))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path_factory.mktemp("config")))
