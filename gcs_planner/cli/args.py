"""argparse validators and shared options: light, so the parser builds without the library."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["int_at_least", "float_in", "SECONDS", "SPEEDUP", "PROBABILITY", "METRES",
           "MAX_TIMEOUT_S", "add_executor_options", "sign_args", "KEY_NAME"]


def float_in(low: float | None = None, high: float | None = None, *, what: str = "a number",
             low_open: bool = False, high_open: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` for finite numbers in a range (open or closed at either end)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        too_low = low is not None and (value <= low if low_open else value < low)
        too_high = high is not None and (value >= high if high_open else value > high)
        if not math.isfinite(value) or too_low or too_high:
            bounds = _range(low, high, low_open, high_open)
            raise argparse.ArgumentTypeError(f"must be {what} {bounds}, got {text}")
        return value

    parse.__name__ = what
    return parse


# Every wait is bounded: 10 minutes for a heartbeat or a transfer's base deadline is
# already far past any radio link that works.
MAX_TIMEOUT_S = 600.0
SECONDS = float_in(0.0, MAX_TIMEOUT_S, what="a number of seconds", low_open=True)
SPEEDUP = float_in(0.0, 10_000.0, what="a speed-up factor", low_open=True)
PROBABILITY = float_in(0.0, 1.0, what="a probability", high_open=True)
METRES = float_in(0.0, what="a number of metres")


def _range(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def int_at_least(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` for integers in [minimum, maximum] (argparse names the option)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be <= {maximum}, got {value}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """``--workers N`` or ``--scheduler ADDRESS``: where a batch runs (``open_executor``)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int_at_least(1), metavar="N",
                       help="processes on this machine (default: one per core; 1 runs "
                            "everything in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on a Dask cluster instead: its scheduler, e.g. "
                            "tcp://10.0.0.5:8786 (extra 'dask')")


KEY_NAME = "NAME"


def sign_args(parser: argparse.ArgumentParser) -> None:
    """``--sign NAME``: MAVLink 2 signing with a key of ``gcs-planner key list``, for every
    command that reaches a vehicle (``Connection.sign``)."""
    parser.add_argument("--sign", metavar=KEY_NAME,
                        help="sign every packet with key NAME ('gcs-planner key list') and "
                             "accept only packets signed with it (docs/safety.md, Signing)")
