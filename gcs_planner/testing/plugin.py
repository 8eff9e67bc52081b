"""The gcs-planner pytest plugin (entry point ``pytest11``: loaded by every pytest run once
the package is installed): simulator and SITL fixtures, a flown-track recorder, markers.

A test that meets ``SitlUnavailable`` (the SITL binary is absent), from a fixture or from its
own ``arducopter()`` call, is reported as skipped with the path that was looked for.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from gcs_planner.testing.sitl_files import ENV_VAR, SitlUnavailable, default_sitl_dir, find_sitl

if TYPE_CHECKING:  # the fixtures import these when first used: loading the plugin stays cheap
    from gcs_planner.link import FaultConfig, VehicleLink
    from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, VehicleProfile
    from gcs_planner.mission import Home
    from gcs_planner.testing.recorder import TrackRecorder
    from gcs_planner.testing.simulator import RunningSim
    from gcs_planner.testing.sitl import Sitl, SitlHome

__all__ = ["SimFactory", "SimulatorFactory", "SitlFactory", "RecorderFactory"]

SimFactory = Callable[..., "tuple[SimVehicle, SimServer, str]"]
SimulatorFactory = Callable[..., "RunningSim"]
SitlFactory = Callable[..., "Sitl"]
RecorderFactory = Callable[..., "TrackRecorder"]

_SITL_FIXTURES = frozenset({"sitl", "sitl_factory", "plane_factory", "sitl_dir"})


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("gcs-planner")
    group.addoption("--sitl-dir", type=Path, default=None, metavar="DIR",
                    help=f"folder with the ArduPilot SITL binaries (arducopter, copter.parm); "
                         f"default ${ENV_VAR}, else ../shared/sitl beside the checkout")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: takes more than a few seconds")
    config.addinivalue_line("markers", "browser: opens a page in headless Chromium (skips "
                                       "when chromium, chromedriver or selenium is absent)")
    config.addinivalue_line("markers", "sitl: runs a real ArduPilot SITL binary (skips when "
                                       f"absent: --sitl-dir or ${ENV_VAR})")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Tests that use a SITL fixture are marked ``sitl`` (``-m "not sitl"`` leaves them)."""
    for item in items:
        if _SITL_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.sitl)


def _skip_unavailable() -> Generator[None, object, object]:
    try:
        return (yield)
    except SitlUnavailable as err:
        pytest.skip(str(err))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Generator[None, object, object]:
    return (yield from _skip_unavailable())


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Generator[None, object, object]:
    return (yield from _skip_unavailable())


# --- our simulator -------------------------------------------------------------------------
@pytest.fixture
def simulator() -> Iterator[SimulatorFactory]:
    """Start simulated vehicles, each on two free 127.0.0.1 UDP ports (``.connection`` for
    the link under test, ``.monitor`` for a recorder); all stopped after the test.

    ``simulator(config=None, *, faults=None, seed=0, **options)``: ``options`` are
    ``SimConfig`` fields (``home``, ``terrain``, ``speedup``, ``profile``...), or give a
    whole ``config``.
    """
    from gcs_planner.link.sim import SimConfig
    from gcs_planner.testing.simulator import run_simulator

    with ExitStack() as stack:
        def start(config: SimConfig | None = None, *, faults: FaultConfig | None = None,
                  seed: int = 0, **options: object) -> RunningSim:
            if config is not None and options:
                raise TypeError("give either config or SimConfig options, not both")
            config = config or SimConfig(**options)  # type: ignore[arg-type]
            return stack.enter_context(run_simulator(config, faults=faults, seed=seed))

        yield start


@pytest.fixture
def sim_udp() -> Iterator[SimFactory]:
    """Start simulators on one free UDP port each: ``(vehicle, server, connection)``; the
    profile defaults to ArduPilot with loopback-speed re-requests. Stopped after the test."""
    from gcs_planner.link import free_udp_port
    from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle
    from gcs_planner.mission import Firmware
    from gcs_planner.testing.simulator import FAST_PROFILES

    with ExitStack() as stack:
        def start(profile: VehicleProfile | None = None, *,
                  faults: FaultConfig | None = None, seed: int = 0,
                  **config: object) -> tuple[SimVehicle, SimServer, str]:
            profile = profile or FAST_PROFILES[Firmware.ARDUPILOT]
            port = free_udp_port()
            vehicle = SimVehicle(SimConfig(profile=profile, **config))  # type: ignore[arg-type]
            server = stack.enter_context(
                SimServer(vehicle, f"udpin:127.0.0.1:{port}", faults=faults, seed=seed))
            return vehicle, server, f"udpout:127.0.0.1:{port}"

        yield start


@pytest.fixture
def gcs() -> Iterator[Callable[..., VehicleLink]]:
    """Open GCS links (``gcs(connection, **VehicleLink.open options)``), each with its
    vehicle found; closed after the test."""
    from gcs_planner.link import VehicleLink

    with ExitStack() as stack:
        def connect(conn: str, **kwargs: object) -> VehicleLink:
            link = stack.enter_context(VehicleLink.open(conn, **kwargs))  # type: ignore[arg-type]
            link.wait_vehicle(3.0)
            return link

        yield connect


# --- real ArduPilot SITL ---------------------------------------------------------------------
@pytest.fixture(scope="session")
def sitl_dir(pytestconfig: pytest.Config) -> Path:
    """The SITL folder (``--sitl-dir``, ``$GCS_PLANNER_SITL`` or ``../shared/sitl`` beside
    the checkout); the test is skipped, saying where it looked, when it lacks ArduCopter."""
    given = pytestconfig.getoption("sitl_dir")
    folder = Path(given) if given is not None else default_sitl_dir()
    try:
        find_sitl(folder)
    except SitlUnavailable as err:
        pytest.skip(str(err))
    return folder


@pytest.fixture
def sitl_factory(sitl_dir: Path) -> Iterator[SitlFactory]:
    """Boot ArduCopter SITLs: ``sitl_factory(home=DEFAULT_HOME, speedup=10, instance=None)``
    returns a ready ``Sitl`` (``home``: a ``SitlHome`` tuple or a mission's ``Home``); every
    one is stopped after the test."""
    from gcs_planner.testing.sitl import DEFAULT_HOME, arducopter

    with ExitStack() as stack:
        def start(home: SitlHome | Home = DEFAULT_HOME, speedup: float = 10,
                  instance: int | None = None) -> Sitl:
            return stack.enter_context(arducopter(home, speedup, instance,
                                                  sitl_dir=sitl_dir))

        yield start


@pytest.fixture
def plane_factory(sitl_dir: Path) -> Iterator[SitlFactory]:
    """Boot ArduPlane SITLs, as ``sitl_factory`` does ArduCopter ones (the test is skipped,
    saying where it looked, when the folder lacks ``arduplane``)."""
    from gcs_planner.testing.sitl import DEFAULT_HOME, arduplane
    from gcs_planner.testing.sitl_files import SitlUnavailable, find_sitl

    try:
        find_sitl(sitl_dir, binary="arduplane", defaults="plane.parm")
    except SitlUnavailable as err:
        pytest.skip(str(err))
    with ExitStack() as stack:
        def start(home: SitlHome | Home = DEFAULT_HOME, speedup: float = 10,
                  instance: int | None = None) -> Sitl:
            return stack.enter_context(arduplane(home, speedup, instance,
                                                 sitl_dir=sitl_dir))

        yield start


@pytest.fixture
def sitl(sitl_factory: SitlFactory) -> Sitl:
    """A fresh, initialised ArduCopter SITL at ``DEFAULT_HOME``, speedup 10."""
    return sitl_factory()


# --- the flown track ---------------------------------------------------------------------------
@pytest.fixture
def flight_recorder() -> Iterator[RecorderFactory]:
    """Start ``TrackRecorder``s: ``flight_recorder(connection, rate_hz=5)`` on a vehicle's
    second port (``Sitl.monitor``, ``RunningSim.monitor``); stopped after the test."""
    from gcs_planner.testing.recorder import TrackRecorder

    with ExitStack() as stack:
        def start(connection: str, *, rate_hz: int = 5) -> TrackRecorder:
            recorder = TrackRecorder(connection, rate_hz=rate_hz)
            recorder.start()
            stack.callback(recorder.close)
            return recorder

        yield start

