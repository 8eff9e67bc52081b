"""Start-up time of the console script, and whether numba is imported when nothing plans.

Usage: python bench/startup.py [--runs 5]

Every command that never plans should start without numba (about 0.6 s of import): the table
gives the median wall time of ``--runs`` fresh processes per command, and a line per import
probe saying whether ``python -X importtime`` saw numba being imported.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

SCRIPT = str(Path(sys.executable).with_name("gcs-planner"))
COMMANDS = (
    ("gcs-planner --help", [SCRIPT, "--help"]),
    ("gcs-planner upload --help", [SCRIPT, "upload", "--help"]),
    ("gcs-planner plan --help", [SCRIPT, "plan", "--help"]),
    ("gcs-planner sim --help", [SCRIPT, "sim", "--help"]),
)
# A real upload up to the link: the file is read, the link opened, and no vehicle answers
# within 0.1 s (start-up plus 0.1 s; the transfer itself is bench/link_throughput.py's).
SILENT_UPLOAD = ("gcs-planner upload F --connect (silent) --timeout 0.1",
                 ["upload", "{file}", "--connect", "udpout:127.0.0.1:9", "--timeout", "0.1"])
PROBES = (
    ("import gcs_planner.cli", "import gcs_planner.cli"),
    ("import gcs_planner.service", "import gcs_planner.service"),
    ("python -m gcs_planner --help", "import sys; sys.argv = ['gcs-planner', '--help']\n"
                                     "import runpy; runpy.run_module('gcs_planner')"),
    ("upload, download, clear (their modules)",
     "import gcs_planner.cli.link, gcs_planner.vehicle_ops, gcs_planner.link, "
     "gcs_planner.mission.files"),
)


def median_s(argv: list[str], runs: int) -> float:
    """Median wall time of ``runs`` fresh processes running ``argv``, seconds."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        subprocess.run(argv, capture_output=True, check=False)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def imports_numba(code: str) -> bool:
    """Whether ``python -X importtime -c code`` imports numba (importtime logs to stderr)."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-c", code],
                          capture_output=True, text=True, check=False)
    return any(line.rsplit("|", 1)[-1].strip() == "numba" for line in done.stderr.splitlines())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    table = Table(title=f"Start-up, median of {args.runs} runs")
    table.add_column("command")
    table.add_column("seconds", justify="right")
    for name, argv in COMMANDS:
        table.add_row(name, f"{median_s(argv, args.runs):.3f}")
    with tempfile.TemporaryDirectory() as folder:
        mission = Path(folder) / "one.waypoints"
        mission.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t46.06\t-29.94\t100\t1\n"
                           "1\t0\t3\t16\t0\t0\t0\t0\t46.07\t-29.94\t50\t1\n")
        name, argv = SILENT_UPLOAD
        upload = [SCRIPT, *(a.format(file=mission) for a in argv)]
        table.add_row(name, f"{median_s(upload, args.runs):.3f}")
    probes = Table(title="numba imported?")
    probes.add_column("probe")
    probes.add_column("numba")
    for name, code in PROBES:
        probes.add_row(name, "yes" if imports_numba(code) else "no")
    console = Console()
    console.print(table)
    console.print(probes)


if __name__ == "__main__":
    main()
