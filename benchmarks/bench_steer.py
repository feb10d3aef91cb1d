"""Benchmark of ``bellerophon steer``: wall time of a steering-law generation from a poor start.

Runs the command the README gives (B1 to 650 x 900 km, q̄·α at most 12 000 Pa deg) in a fresh
interpreter, by default from every free knot at 45 deg (``--start-pitch-deg 45``) and from B1's
own table, and reports for each: the wall time of the whole command (start-up, imports, numba
cache loads, the 3DOF optimisation, the 6DOF check and the files included), the optimiser's own
time and its 3DOF flights from ``steer.json``, and the 3DOF and 6DOF orbits it reached.

    python benchmarks/bench_steer.py                  # both starts, best of 2 runs each
    python benchmarks/bench_steer.py --repeat 1 --json out/bench_steer.json
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO, cli_env, write_json

TARGET = ["--periapsis-km", "650", "--apoapsis-km", "900", "--max-qbar-alpha-Pa-deg", "12000"]
STARTS = {"every knot at 45 deg": ["--start-pitch-deg", "45"], "B1's table": []}


def run_cli(out, extra):
    """Run ``bellerophon steer`` once; (wall s, exit status)."""
    cmd = [sys.executable, "-m", "bellerophon", "steer", *TARGET, *extra, "--out", str(out)]
    env = cli_env()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):          # 1: the 6DOF check missed orbit, still a result
        sys.stderr.write(proc.stderr)
        raise SystemExit(f"bellerophon steer exited {proc.returncode}")
    return wall, proc.returncode


def _orbit(summary):
    return f"{summary['periapsis_alt_km']:.2f} x {summary['apoapsis_alt_km']:.2f} km"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="runs of each start; the best is reported (default 2)")
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory(prefix="bench-steer-") as tmp:
        tmp = Path(tmp)
        run_cli(tmp / "warm", ["--max-flights", "10"])            # fills the numba cache if cold
        for label, extra in STARTS.items():
            walls = []
            for k in range(args.repeat):
                out = tmp / f"{len(results)}-{k}"
                wall, _ = run_cli(out, extra)
                walls.append(wall)
            result = json.loads((out / "steer.json").read_text())
            results[label] = {"wall_s": min(walls), "walls_s": walls, "optimiser_s": result["elapsed_s"],
                              "flights_3dof": result["flights_3dof"],
                              "orbit_3dof": _orbit(result["summary_3dof"]), "orbit_6dof": _orbit(result["summary_6dof"])}
            r = results[label]
            print(f"steer from {label}: {r['wall_s']:5.2f} s wall (start-up included); optimiser "
                  f"{r['optimiser_s']:5.2f} s for {r['flights_3dof']} 3DOF flights "
                  f"({1e3 * r['optimiser_s'] / r['flights_3dof']:.1f} ms each); 3DOF {r['orbit_3dof']}, "
                  f"6DOF check {r['orbit_6dof']}")
    write_json(args.json, {"target": TARGET, "starts": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
