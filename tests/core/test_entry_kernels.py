"""Every kernel that production code calls from Python is an entry kernel (``core/_jit.py``),
and ``bellerophon warm-up`` compiles every one the commands call.

A kernel-only kernel (``njit``) called from Python builds a second, Python-callable copy of
itself on the spot: correct, but it compiles twice. The script below runs the warm-up's flights
(the B1 in 6DOF and 3DOF with its history, spent-stage falls and margins; the 747 trimmed, flown
and linearised) and then what else the commands fly (a campaign run without history, the RCAM
and the Beech 99 with trim and modes) in a fresh process. It reports the kernels that needed
that copy, and the entry-kernel signatures the warm-up left out (a command would compile them
at its first run): both lists must be empty, so that the cold compile stays what
``benchmarks/bench_compile.py`` measures and the first command after the warm-up compiles nothing.
"""
import json
import subprocess
import sys

import numba
import pytest

from bellerophon.core import _jit

SCRIPT = """
import gc, json
from numba.core.registry import CPUDispatcher
from bellerophon import load_vehicle, run_flight
from bellerophon.commands.warmup import PARTS, warm
from bellerophon.core._jit import _KernelOnly
from bellerophon.flight.trim import trim
from bellerophon.linear.aircraft import linearise
from bellerophon.linear.modes import modes


def entry_signatures():
    return {f"{o.py_func.__module__}.{o.py_func.__qualname__}{s}" for o in gc.get_objects()
            if isinstance(o, CPUDispatcher) and not isinstance(o, _KernelOnly) for s in o.signatures}


for part in PARTS:
    warm(part)
warmed = entry_signatures()
run_flight(load_vehicle())
for name in ("rcam", "beech99"):
    aircraft = load_vehicle("trajectories/" + name)
    run_flight(aircraft, history_dt=1.0)
    modes(linearise(aircraft, trim(aircraft)))
twins = sorted(o.py_func.__qualname__ for o in gc.get_objects()
               if isinstance(o, _KernelOnly) and o.python_twin is not None)
print(json.dumps({"twins": twins, "not_warmed": sorted(entry_signatures() - warmed)}))
"""


@pytest.fixture(scope="module")
def flown():
    """The script's report, from a fresh process."""
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True,
                         cwd=_jit._HERE.parent.parent).stdout
    return json.loads(out.splitlines()[-1])


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="kernel kinds exist only with the JIT")
def test_production_calls_no_kernel_only_kernel_from_python(flown):
    assert flown["twins"] == []


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="kernel kinds exist only with the JIT")
def test_warm_up_compiles_every_entry_kernel_the_commands_call(flown):
    assert flown["not_warmed"] == []


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="kernel kinds exist only with the JIT")
def test_kernel_only_kernel_called_from_python_gives_the_exact_answer():
    from bellerophon.core.vec import dot3, unit3

    assert isinstance(unit3, _jit._KernelOnly) and isinstance(dot3, _jit._KernelOnly)
    assert unit3((3.0, 0.0, 4.0)) == (0.6, 0.0, 0.8)
    assert dot3((1.0, 2.0, 3.0), (4.0, -5.0, 6.0)) == 12.0
    assert unit3.python_twin is not None
