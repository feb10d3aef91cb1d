"""Benchmark of ``bellerophon sweep``: throughput of a 10 x 10 grid on 2 jobs, 6DOF and 3DOF.

For each dof it runs the whole command in a fresh interpreter (start-up, imports, worker start-up,
numba cache loads, the tables and the contour map included) and reports the wall time, the grid
points per second, and the runner's own elapsed time from ``summary.json`` (from the start of the
run to the last table, without the interpreter's start-up and imports). The one-flight time of
the nominal in a warm process is measured too: ``jobs / one_flight_s`` is the ceiling that the
points per second are compared with.

    python benchmarks/bench_sweep.py                       # 10 x 10, --jobs 2, dof 6 and 3
    python benchmarks/bench_sweep.py --points 20 --dof 6 --json out/bench_sweep.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import cli_env, write_json

AXES = ("stage3.inert_mass_kg=2.5:3.5:{n}", "stage1.isp_vac_s=265:295:{n}")
"""The grid: stage-3 inert mass x stage-1 Isp around the B1 nominal (2.96 kg, 280 s)."""


def run_cli(out, points, jobs, dof):
    """One ``bellerophon sweep`` in a fresh interpreter; (wall s, exit status)."""
    cmd = [sys.executable, "-m", "bellerophon", "sweep", "--jobs", str(jobs), "--out", str(out), "--dof", str(dof)]
    for axis in AXES:
        cmd += ["--param", axis.format(n=points)]
    env = cli_env()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode:
        sys.stderr.write(proc.stderr)
    return wall, proc.returncode


def one_flight_time(dof, repeat=20):
    """Mean wall time of one nominal flight in a warm process [s]."""
    from bellerophon.flight.simulate import run_flight
    from bellerophon.vehicle import load_vehicle

    v = load_vehicle()
    run_flight(v, dof=dof)
    t0 = time.perf_counter()
    for _ in range(repeat):
        run_flight(v, dof=dof)
    return (time.perf_counter() - t0) / repeat


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10, help="points per axis (default 10: a 10 x 10 grid)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--dof", default="6,3", help="comma-separated dofs (default 6,3)")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each command; the best is reported (default 2)")
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    dofs = [int(d) for d in args.dof.split(",")]
    n_points = args.points ** 2

    results = {}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        for dof in dofs:                                     # fills the numba cache if cold
            run_cli(tmp / f"warm{dof}", 2, 1, dof)
        for dof in dofs:
            flight = one_flight_time(dof)
            walls, elapsed = [], []
            for k in range(args.repeat):
                out = tmp / f"dof{dof}-{k}"
                wall, rc = run_cli(out, args.points, args.jobs, dof)
                if rc:
                    raise SystemExit(f"bellerophon sweep exited {rc}")
                summary = json.loads((out / "summary.json").read_text())
                assert summary["runs_in_table"] == n_points + 1 and summary["dof"] == dof
                walls.append(wall)
                elapsed.append(summary["elapsed_s"])
            wall, run = min(walls), min(elapsed)
            results[dof] = {"wall_s": wall, "points_per_s": n_points / wall, "runner_elapsed_s": run,
                            "points_per_s_runner": n_points / run, "one_flight_s": flight,
                            "ceiling_points_per_s": args.jobs / flight, "walls_s": walls}
            print(f"{args.points} x {args.points} sweep, --jobs {args.jobs}, {dof}DOF: {wall:5.2f} s wall "
                  f"({n_points / wall:6.1f} points/s, start-up included); runner {run:5.2f} s "
                  f"({n_points / run:6.1f} points/s); one flight {1e3 * flight:5.1f} ms -> ceiling "
                  f"{args.jobs / flight:6.1f} points/s on {args.jobs} jobs")
    out = {"grid": [args.points, args.points], "jobs": args.jobs, "cpu_count": os.cpu_count(),
           "dof": {str(k): v for k, v in results.items()}}
    if 6 in results and 3 in results:
        out["speedup_3dof_over_6dof_wall"] = results[6]["wall_s"] / results[3]["wall_s"]
        print(f"3DOF over 6DOF: {out['speedup_3dof_over_6dof_wall']:.2f}x faster in wall time")
    write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
