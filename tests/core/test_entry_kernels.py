"""Every kernel that production code calls from Python is an entry kernel (``core/_jit.py``).

A kernel-only kernel (``njit``) called from Python builds a second, Python-callable copy of
itself on the spot: correct, but it compiles twice. This test flies what the commands fly (a
launcher in 6DOF and 3DOF with its history, its spent-stage falls and margins, the three
aircraft with trim and modes) in a fresh process and asserts that no kernel needed that copy,
so the cold compile stays what ``benchmarks/bench_compile.py`` measures.
"""
import json
import subprocess
import sys

import numba
import pytest

from bellerophon.core import _jit

SCRIPT = """
import gc, json
from bellerophon import load_vehicle, run_flight
from bellerophon.analysis.linear import linearise, modes
from bellerophon.analysis.margins import margin_table
from bellerophon.core._jit import _KernelOnly
from bellerophon.flight.trim import trim

launcher = load_vehicle()
run_flight(launcher, history_dt=1.0)
run_flight(launcher, history_dt=1.0, dof=3)
margin_table(launcher, every_s=100.0)
for name in ("b747", "rcam", "beech99"):
    aircraft = load_vehicle("trajectories/" + name)
    run_flight(aircraft, history_dt=1.0)
    modes(linearise(aircraft, trim(aircraft)))
twins = sorted(o.py_func.__qualname__ for o in gc.get_objects()
               if isinstance(o, _KernelOnly) and o.python_twin is not None)
print(json.dumps(twins))
"""


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="kernel kinds exist only with the JIT")
def test_production_calls_no_kernel_only_kernel_from_python():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True,
                         cwd=_jit._HERE.parent.parent).stdout
    assert json.loads(out.splitlines()[-1]) == []


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="kernel kinds exist only with the JIT")
def test_kernel_only_kernel_called_from_python_gives_the_exact_answer():
    from bellerophon.core.vec import dot3, unit3

    assert isinstance(unit3, _jit._KernelOnly) and isinstance(dot3, _jit._KernelOnly)
    assert unit3((3.0, 0.0, 4.0)) == (0.6, 0.0, 0.8)
    assert dot3((1.0, 2.0, 3.0), (4.0, -5.0, 6.0)) == 12.0
    assert unit3.python_twin is not None
