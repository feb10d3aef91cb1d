"""Time how fast things stop or are refused: the numbers the tests no longer assert.

    python benchmarks/bench_stops.py [--json out/bench_stops.json]

Prints, each on the machine it runs on (the tests assert only what happened; these are the
times, for a reader to compare with the expectation in brackets):

* ``montecarlo -n 1e9`` refused, as a new process (interpreter start and imports included) and
  within a process that has imported everything (about 0.1 s);
* ``RunOptions(run_ids=range(10**12))`` refused (microseconds: the ids are never listed);
* a crawling B1 flight (10^6 RK4 steps per second of flight) stopped by a 0.3 s wall budget: the
  spent time the error reports and the overshoot (one slice, milliseconds);
* Ctrl-C to a crawling ``bellerophon nominal``: from the signal to the exit (well under 1 s);
* ``--scheduler`` on a closed port and on a port that never answers (at once; about
  CONNECT_TIMEOUT_S, 5 s).
"""
import argparse
import contextlib
import io
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO, cli_env, write_json

SMALL = REPO / "tests" / "data" / "small.toml"
CRAWL = {"simulation.gnc_rate_powered_Hz": 10000.0, "simulation.gnc_rate_coast_Hz": 10000.0,
         "simulation.gnc_rate_vacuum_coast_Hz": 10000.0, "simulation.steps_per_tick_count": 100}


def _timed(work):
    """Seconds ``work()`` takes (what it writes to stderr, the refusals, is dropped)."""
    with contextlib.redirect_stderr(io.StringIO()):
        t0 = time.perf_counter()
        work()
        return time.perf_counter() - t0


def refusals(tmp):
    """Seconds to refuse a billion runs (new process, warm process) and 10^12 Python run ids."""
    from bellerophon import cli
    from bellerophon.errors import InputError
    from bellerophon.montecarlo.runner import RunOptions

    args = ["montecarlo", "--campaign", str(SMALL), "--out", str(tmp / "mc"), "-n", "1e9"]
    cold = _timed(lambda: subprocess.run([sys.executable, "-m", "bellerophon", *args], env=cli_env(),
                                         capture_output=True))
    _timed(lambda: cli.main(args))                          # imports done
    warm = _timed(lambda: cli.main(args))

    def huge():
        try:
            RunOptions(run_ids=range(10**12))
        except InputError:
            pass
    return {"billion_runs_new_process_s": cold, "billion_runs_in_process_s": warm,
            "run_ids_10e12_s": _timed(huge)}


def wall_budget():
    """The spent time a 0.3 s budget reports for a crawling flight, and the test's own clock."""
    from bellerophon import load_vehicle, run_flight
    from bellerophon.errors import FlightTimeout

    run_flight(load_vehicle())
    vehicle = load_vehicle().with_overrides(CRAWL, origin="benchmark")
    t0 = time.perf_counter()
    try:
        run_flight(vehicle, wall_budget_s=0.3)
    except FlightTimeout as err:
        return {"budget_s": 0.3, "reported_spent_s": err.spent_s, "wall_s": time.perf_counter() - t0}
    raise AssertionError("the crawling flight ended within its budget")


def ctrl_c(tmp):
    """Seconds from SIGINT to the exit of a crawling ``bellerophon nominal``."""
    args = [sys.executable, "-m", "bellerophon", "nominal", "--no-plot", "--out", str(tmp / "nominal")]
    for key, value in CRAWL.items():
        args += ["--set", f"{key}={value}"]
    proc = subprocess.Popen(args, env=cli_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while not (tmp / "nominal").exists() and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    t0 = time.perf_counter()
    proc.wait(600)
    return {"ctrl_c_to_exit_s": time.perf_counter() - t0, "returncode": proc.returncode}


def schedulers(tmp):
    """Seconds to refuse a closed port and a silent one."""
    from bellerophon import cli

    def refuse(address):
        return _timed(lambda: cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--out",
                                        str(tmp / "mc"), "--backend", "dask", "--scheduler", address]))
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(8)
        return {"closed_port_s": refuse("tcp://127.0.0.1:1"),
                "silent_port_s": refuse(f"tcp://127.0.0.1:{silent.getsockname()[1]}")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the results here")
    args = ap.parse_args()
    os.chdir(REPO)
    results = {"cpus": len(os.sched_getaffinity(0))}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, part in (("refusals", lambda: refusals(tmp)), ("wall_budget", wall_budget),
                           ("ctrl_c", lambda: ctrl_c(tmp)), ("scheduler", lambda: schedulers(tmp))):
            results[name] = part()
            print(name + ": " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                                           for k, v in results[name].items()), flush=True)
    write_json(args.json, results)


if __name__ == "__main__":
    main()
