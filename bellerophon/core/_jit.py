"""The decorators of the compiled layer, and where its machine code is cached.

Every kernel compiles with ``fastmath=False`` (results must not depend on the machine's
instruction set); machine code is cached (compiled once per machine, loaded after).
``NUMBA_DISABLE_JIT=1`` runs the identical source as plain Python.

numba decides whether a cached function is stale from its own source file only, so an edit
in one ``core/`` module could leave a stale compiled caller in another. The cache directory
is therefore named after a hash of every source the compiled code depends on (``core/*.py``,
the input types in ``params/types.py`` and ``constants.py``, whose values the kernels compile
in as literals): any edit there starts a fresh cache.
It lives under ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/bellerophon`` (default
``~/.cache/bellerophon``); ``bellerophon warm-up`` fills it before the first command.

Two kinds of kernel, because most of the cold compile is not the physics:
- ``njit_entry``: a kernel that Python calls (the flight loops, the frame conversions that set
  up a state). numba builds it with a Python-call wrapper, which unboxes every argument (for
  the packed parameter tuples, hundreds of fields) and caches its machine code, with that of
  every kernel it calls.
- ``njit``: a kernel that only other kernels call. It is compiled without the Python-call and
  C-call wrappers and not cached on its own: its code lives in the cached entry kernels that
  call it. This cut the cold compile of the launcher and two aircraft from 23.5 s to 17.8 s
  (``benchmarks/bench_compile.py``, medians of two runs each, 2-core VM): numba's wrappers
  were a quarter of it. Called from Python anyway (a test, a notebook), it builds and caches
  a Python-callable twin on the first call (code without a wrapper cannot be called from
  Python at all). Production code never needs a twin: tests/core/test_entry_kernels.py.
"""
import hashlib
import os
from pathlib import Path

import numba
from numba.core.registry import CPUDispatcher

_HERE = Path(__file__).resolve().parent
_PACKAGE = _HERE.parent
COMPILED_SOURCES = tuple(sorted(_HERE.glob("*.py"))) + (_PACKAGE / "params" / "types.py", _PACKAGE / "constants.py")
"""Every file whose content the machine code depends on: the core and all it imports from outside it."""


def source_hash(sources=COMPILED_SOURCES):
    """sha256 (first 16 hex digits) of the files ``sources`` (names and contents), in their order."""
    h = hashlib.sha256()
    for path in sources:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir(sources=COMPILED_SOURCES):
    """The numba cache directory of the compiled layer built from ``sources``."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "bellerophon")
    return os.path.join(base, f"numba-{source_hash(sources)}")


numba.config.CACHE_DIR = cache_dir()
_OPTIONS = dict(fastmath=False, nogil=True, error_model="numpy")
njit_entry = numba.njit(cache=True, **_OPTIONS)


class _KernelOnly(CPUDispatcher):
    """A dispatcher compiled without wrappers; a call from Python goes to its twin."""

    python_twin = None

    def __call__(self, *args, **kwargs):
        if self.python_twin is None:
            self.python_twin = njit_entry(self.py_func)
        return self.python_twin(*args, **kwargs)


def njit(func):
    """Compile ``func`` for calls from other kernels only (see the module docstring)."""
    if numba.config.DISABLE_JIT:
        return func
    return _KernelOnly(py_func=func, locals={}, targetoptions=dict(
        nopython=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, **_OPTIONS))


njit_inline = numba.njit(cache=True, inline="always", **_OPTIONS)
"""For the few-line table lookups (core/table.py) that take the table pool array: inlined into
their callers by numba, so that no call passes (and reference-counts) the array, which made
a lookup ten times slower than the arithmetic it does."""
