"""Start-up time of the console script against bare Python, and whether numba is imported
when nothing plans.

Usage: python bench/startup.py [--runs 10]

The parser is built from ``gcs_planner.app.choices`` and the command modules load the
application layer only in their handlers, so ``--help`` should cost little more than
starting Python. The table gives the median wall time of ``--runs`` fresh processes per
command and its difference from bare ``python -c pass``; a line per import probe says
whether ``python -X importtime`` saw numba being imported.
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
BARE = ("python -c pass", [sys.executable, "-c", "pass"])
COMMANDS = (
    ("gcs-planner --help", [SCRIPT, "--help"]),
    ("gcs-planner plan --help", [SCRIPT, "plan", "--help"]),
    ("gcs-planner sim --help", [SCRIPT, "sim", "--help"]),
    ("gcs-planner upload --help", [SCRIPT, "upload", "--help"]),
)
# A real upload up to the link: the file is read, the link opened, and no vehicle answers
# within 0.1 s (start-up plus 0.1 s; the transfer itself is bench/link_throughput.py's).
SILENT_UPLOAD = ("gcs-planner upload F --connect (silent) --timeout 0.1",
                 ["upload", "{file}", "--connect", "udpout:127.0.0.1:9", "--timeout", "0.1"])
PROBES = (
    ("import gcs_planner.cli", "import gcs_planner.cli"),
    ("build the CLI's parser", "from gcs_planner.cli import build_parser; build_parser()"),
    ("import gcs_planner.app.plan", "import gcs_planner.app.plan"),
    ("python -m gcs_planner --help", "import sys; sys.argv = ['gcs-planner', '--help']\n"
                                     "import runpy; runpy.run_module('gcs_planner')"),
    ("upload, download, clear (their modules)",
     "import gcs_planner.cli.link, gcs_planner.app.vehicle, gcs_planner.link, "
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
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    table = Table(title=f"Start-up, median of {args.runs} runs")
    table.add_column("command")
    table.add_column("ms", justify="right")
    table.add_column("over bare python, ms", justify="right")
    bare_s = median_s(BARE[1], args.runs)
    table.add_row(BARE[0], f"{bare_s * 1000:.0f}", "")
    with tempfile.TemporaryDirectory() as folder:
        mission = Path(folder) / "one.waypoints"
        mission.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t46.06\t-29.94\t100\t1\n"
                           "1\t0\t3\t16\t0\t0\t0\t0\t46.07\t-29.94\t50\t1\n")
        name, argv = SILENT_UPLOAD
        upload = (name, [SCRIPT, *(a.format(file=mission) for a in argv)])
        for name, command in (*COMMANDS, upload):
            seconds = median_s(command, args.runs)
            table.add_row(name, f"{seconds * 1000:.0f}", f"{(seconds - bare_s) * 1000:+.0f}")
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
