"""The one way the project compiles its hot loops with numba (optimizer and clearance).

numba takes about 0.6 s to import, more than the rest of the CLI, so it is imported when a
kernel is first called, not when a module defining one is: ``--help``, ``upload`` and the
other commands that never plan or check clearance start without it.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["compiled", "inlined"]

F = TypeVar("F", bound=Callable[..., Any])
_FIRST_USE = threading.RLock()  # re-entrant: a kernel's first use makes its callees' first


class _Kernel:
    """A function numba compiles on its first call (``inline``: into the kernels calling it).

    On compiling, the kernel's own module name is rebound to the numba dispatcher, so that
    other kernels calling it by that name compile against the dispatcher, and later calls
    from its module skip this wrapper.
    """

    def __init__(self, func: Callable[..., Any], inline: bool) -> None:
        functools.update_wrapper(self, func)
        self.py_func, self.inline = func, inline
        self._dispatcher: Callable[..., Any] | None = None

    def dispatcher(self) -> Any:
        """The numba dispatcher, compiling (or loading from the cache) on first use.

        Safe from threads (a threaded Dask worker): two first calls at once make one
        dispatcher, and no kernel compiles against a callee whose name is not yet rebound.
        """
        if self._dispatcher is None:
            with _FIRST_USE:
                if self._dispatcher is None:
                    self._dispatcher = self._make_dispatcher()
        return self._dispatcher

    def _make_dispatcher(self) -> Any:
        for name in self.py_func.__code__.co_names:  # kernels this one calls, first
            called = self.py_func.__globals__.get(name)
            if isinstance(called, _Kernel):
                called.dispatcher()
        dispatcher = _njit(self.py_func, self.inline)
        module = self.py_func.__globals__
        for name in [n for n, value in module.items() if value is self]:
            module[name] = dispatcher  # whatever name the module keeps it under
        return dispatcher

    def __call__(self, *args: Any) -> Any:
        return self.dispatcher()(*args)


def _njit(func: Callable[..., Any], inline: bool) -> Any:
    """``numba.njit(func)``, cached on disk when numba finds a writable place for the cache.

    The cache (``__pycache__`` beside the module, else the user's cache directory) saves the
    compile, about 1.5 s, on every later start. Where neither is writable numba refuses to
    decorate at all; there each process compiles instead. Inlined helpers are compiled into
    their callers' cache.
    """
    from numba import njit

    if inline:
        return njit(inline="always")(func)
    try:
        return njit(cache=True, nogil=True)(func)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return njit(nogil=True)(func)


def compiled(func: F) -> F:
    """``func`` compiled by numba (``nogil``, cached) when it is first called."""
    return cast(F, _Kernel(func, inline=False))


def inlined(func: F) -> F:
    """A helper numba inlines into the compiled kernels that call it (never called from
    Python); compiled with the first of them."""
    return cast(F, _Kernel(func, inline=True))
