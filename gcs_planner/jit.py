"""The one way the project compiles its hot loops with numba (optimizer and clearance)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from numba import njit

__all__ = ["compiled"]

F = TypeVar("F", bound=Callable[..., object])


def compiled(func: F) -> F:
    """``numba.njit(func)``, cached on disk when numba finds a writable place for the cache.

    The cache (``__pycache__`` beside the module, else the user's cache directory) saves the
    compile, about 1.5 s, on every later start. Where neither is writable numba refuses to
    decorate at all, which would break every import; there each process compiles instead.
    """
    try:
        return njit(cache=True, nogil=True)(func)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return njit(nogil=True)(func)
