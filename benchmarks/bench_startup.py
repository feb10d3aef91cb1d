"""Start-up of the first commands: cold (empty numba cache), after ``bellerophon warm-up``, and warm.

    python benchmarks/bench_startup.py [--repeat 3] [--json PATH]

Each command runs as a user runs it, ``python -m bellerophon ...`` in a new process, from the
repository root. Cold: a new empty numba cache (everything the command needs compiles); warm:
the median of --repeat more runs on that cache. After warm-up: a new empty cache filled by
``bellerophon warm-up`` (timed on its own row; "-" where the command does not exist yet), then
the command's first run. Each cell is the wall time and the CPU time (user + system, children
included) of the process: on a busy machine the wall time grows and the CPU time much less, so
the load average at the start is printed too.
"""
import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from common import REPO, cli_env, write_json

COMMANDS = (
    ("launcher, no plots", ["nominal", "--no-plot"]),
    ("launcher, plots", ["nominal"]),
    ("747, no plots", ["nominal", "trajectories/b747", "--no-plot"]),
)
WARM_UP = ["warm-up"]
COLUMNS = ("cold", "after warm-up", "warm")


def _timed(argv, cache, out):
    """(wall, cpu) seconds of ``python -m bellerophon argv [--out out]`` with the numba cache
    ``cache``; None if the command does not exist (exit status 2, as before ``warm-up`` did)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "bellerophon", *argv] + (["--out", out] if out else []), cwd=REPO,
                          env=dict(cli_env(), NUMBA_CACHE_DIR=cache), stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode == 2 and "invalid choice" in done.stderr:
        return None
    if done.returncode:
        raise RuntimeError(f"bellerophon {' '.join(argv)} exited {done.returncode}:\n{done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _median(pairs):
    return statistics.median(w for w, _ in pairs), statistics.median(c for _, c in pairs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm runs per command (default 3)")
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the table as JSON")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        for i, (label, argv) in enumerate(COMMANDS):
            cache = os.path.join(tmp, f"cache{i}")
            rows[label] = {"cold": _timed(argv, cache, out)}
            rows[label]["warm"] = _median([_timed(argv, cache, out) for _ in range(args.repeat)])
        cache = os.path.join(tmp, "warm_up_cache")
        rows["bellerophon warm-up"] = {"cold": _timed(WARM_UP, cache, None)}
        if rows["bellerophon warm-up"]["cold"] is not None:
            for label, argv in COMMANDS:
                rows[label]["after warm-up"] = _timed(argv, cache, out)
    print(f"{os.cpu_count()} cores, load average {load:.2f} at the start; seconds, wall / CPU")
    print(f"{'command':<26}" + "".join(f"{c:>16}" for c in COLUMNS))
    for label, cols in rows.items():
        print(f"{label:<26}" + "".join(f"{'%.2f / %.2f' % cols[c] if cols.get(c) else '-':>16}" for c in COLUMNS))
    write_json(args.json, {"cores": os.cpu_count(), "load_average": load, "seconds_wall_cpu": {
        label: {c: list(v) if v else None for c, v in cols.items()} for label, cols in rows.items()}})


if __name__ == "__main__":
    main()
