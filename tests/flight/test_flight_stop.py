"""A flight in compiled code can be stopped: by its wall-time budget and by Ctrl-C.

The compiled loop returns to Python every SLICE_STEPS RK4 steps (a few milliseconds), so the
budget is checked and signals are delivered whatever the backend or thread. The crawling
flight is B1 at 10^6 RK4 steps per second of flight: its first burn alone takes minutes of
compute, so a stop within :data:`HANG_GUARD_S` was made inside a phase, not at its end. No test
here times anything (benchmarks/bench_stops.py does).
"""
import os
import signal
import subprocess
import sys
import time

import pytest

from bellerophon import load_vehicle, run_flight
from bellerophon.errors import FlightTimeout

CRAWL = {"simulation.gnc_rate_powered_Hz": 10000.0, "simulation.gnc_rate_coast_Hz": 10000.0,
         "simulation.gnc_rate_vacuum_coast_Hz": 10000.0, "simulation.steps_per_tick_count": 100}
HANG_GUARD_S = 60.0
"""Fails a test only if something hangs: a slice takes milliseconds, the crawl's first burn minutes."""


def test_wall_budget_stops_a_crawling_flight():
    vehicle = load_vehicle().with_overrides(CRAWL, origin="test")
    run_flight(load_vehicle())                      # compiled code loaded outside the budget
    with pytest.raises(FlightTimeout) as err:
        run_flight(vehicle, wall_budget_s=0.3)
    assert err.value.budget_s == 0.3 and 0.3 <= err.value.spent_s < HANG_GUARD_S     # inside the first burn


def test_wall_budget_does_not_touch_a_flight_within_it():
    plain = run_flight(load_vehicle()).summary
    timed = run_flight(load_vehicle(), wall_budget_s=60.0).summary
    assert plain == timed


@pytest.mark.slow
def test_ctrl_c_stops_nominal_in_compiled_code(tmp_path):
    args = [sys.executable, "-m", "bellerophon", "nominal", "--no-plot", "--out", str(tmp_path / "out")]
    for key, value in CRAWL.items():
        args += ["--set", f"{key}={value}"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    out_dir = tmp_path / "out"
    deadline = time.perf_counter() + 60.0
    while not out_dir.exists() and proc.poll() is None and time.perf_counter() < deadline:
        time.sleep(0.05)              # --out is made after loading the vehicle, just before flying
    time.sleep(2.0)                   # well into the first burn (minutes of compute)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    try:                              # TimeoutExpired: the signal waited for the end of the phase
        out, err = proc.communicate(timeout=HANG_GUARD_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err


def test_a_non_finite_final_state_is_not_an_orbit():
    """A NaN made in the last RK4 step of the last phase reaches the summary, which must not
    call it an orbit (NaN comparisons are all false)."""
    import numpy as np

    from bellerophon.flight.simulate import _Flight, _summary
    from bellerophon.params import pack

    p = pack(load_vehicle())
    f = _Flight(p, None, None)
    f.x[:] = np.nan
    s = _summary(f, 3, {}, p)
    assert s["status"] == "non_finite" and "non-finite" in s["reason"]
