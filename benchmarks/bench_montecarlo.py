"""Benchmark of ``bellerophon montecarlo -n 1000 [--dof 3]`` on the default campaign (issue 3 §3).

Reports, for each job count, the wall time of the whole command (interpreter start, imports,
worker start-up and numba cache loads included), runs per second per core, and the peak memory
of the process tree (the parent alone, and parent + workers); then the speed-up of 2 jobs over 1
and whether the parent's memory grows with n (a run at n/4 for comparison). The one-flight time
in a warm process is measured too, as the floor that the runner's overhead is compared with.

    python benchmarks/bench_montecarlo.py                 # n = 1000, jobs 1 and 2, 6DOF
    python benchmarks/bench_montecarlo.py --dof 3 --jobs 2 --repeat 3   # the point-mass floor
    python benchmarks/bench_montecarlo.py -n 200 --jobs 2 --json out/bench.json

Floors (issue 3): <= 60 s for 1000 6DOF runs on 2 cores including start-up, and <= 5 s for 1000
3DOF runs (``--dof 3``); speed-up >= 1.8 on 2 jobs, memory that does not grow with n beyond the
results. The machine's own ceiling for 2 jobs is measured too (two bare flight loops side by side,
no runner), since on a shared virtual machine two busy vCPUs can run slower each than one. With
``--repeat k`` each campaign runs k times and the median wall time is reported (timings on a shared
machine vary by ±20 %).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

from common import REPO, cli_env, write_json

FLOOR_S = {6: 60.0, 3: 5.0}
"""Wall-time floor of 1000 runs on 2 cores by dof [s]."""


def run_cli(n, jobs, out, campaign, dof=6, sample_s=0.05):
    """Run the CLI once; (wall s, parent peak RSS MiB, tree peak RSS MiB, exit status, CPU s of
    the process tree, machine load average at the end)."""
    cmd = [sys.executable, "-m", "bellerophon", "montecarlo", "-n", str(n), "--jobs", str(jobs),
           "--out", str(out), "--campaign", str(campaign), "--dof", str(dof)]
    env = cli_env()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    ps = psutil.Process(proc.pid)
    peak_parent = peak_tree = 0
    cpu = {}                                   # pid -> last user+system seconds seen
    while proc.poll() is None:
        parent = tree = 0
        try:
            for p in [ps] + ps.children(recursive=True):
                with p.oneshot():
                    rss = p.memory_info().rss
                    t = p.cpu_times()
                parent = rss if p.pid == ps.pid else parent
                tree += rss
                cpu[p.pid] = t.user + t.system
        except psutil.Error:
            pass
        peak_parent, peak_tree = max(peak_parent, parent), max(peak_tree, tree)
        time.sleep(sample_s)
    wall = time.perf_counter() - t0
    return (wall, peak_parent / 2**20, peak_tree / 2**20, proc.returncode, sum(cpu.values()),
            os.getloadavg()[0])


def one_flight_time(repeat=20, dof=6):
    """Mean wall time of one nominal flight in a warm process [s]."""
    from bellerophon.flight.simulate import run_flight
    from bellerophon.vehicle import load_vehicle

    v = load_vehicle()
    run_flight(v, dof=dof)
    t0 = time.perf_counter()
    for _ in range(repeat):
        run_flight(v, dof=dof)
    return (time.perf_counter() - t0) / repeat


FLIGHT_LOOP = ("import sys, time; from bellerophon import load_vehicle, run_flight; v = load_vehicle(); "
               "d = int(sys.argv[2]); run_flight(v, dof=d); t0 = time.perf_counter(); "
               "[run_flight(v, dof=d) for _ in range(int(sys.argv[1]))]; print((time.perf_counter() - t0) / int(sys.argv[1]))")


def hardware_scaling(repeat=150, dof=6):
    """The machine's own ceiling for 2 jobs: one flight loop alone, then two independent loops at
    once (separate processes, no runner at all). Returns (alone [s], side by side [s], ceiling)."""
    def loops(k):
        procs = [subprocess.Popen([sys.executable, "-c", FLIGHT_LOOP, str(repeat), str(dof)], stdout=subprocess.PIPE,
                                  text=True) for _ in range(k)]
        return [float(p.communicate()[0]) for p in procs]
    alone = loops(1)[0]
    pair = max(loops(2))
    return alone, pair, 2 * alone / pair


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=1000, help="runs per campaign (default 1000)")
    ap.add_argument("--jobs", default="1,2", help="comma-separated job counts (default 1,2)")
    ap.add_argument("--campaign", default=str(REPO / "campaigns" / "default.toml"))
    ap.add_argument("--dof", type=int, choices=(3, 6), default=6, help="degrees of freedom of the flights (default 6)")
    ap.add_argument("--repeat", type=int, default=1, help="campaigns per job count; the median wall is reported")
    ap.add_argument("--no-growth", action="store_true", help="skip the n/4 memory-growth comparison")
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    jobs_list = [int(j) for j in args.jobs.split(",")]

    with tempfile.TemporaryDirectory(prefix="bench-mc-") as tmp:
        tmp = Path(tmp)
        warm = run_cli(2, 1, tmp / "warm", args.campaign, args.dof)        # fills the numba cache if cold
        print(f"warm-up -n 2 --jobs 1: {warm[0]:.1f} s (compiles on the first ever call)")
        flight = one_flight_time(dof=args.dof)
        print(f"one nominal {args.dof}DOF flight in a warm process: {1e3 * flight:.1f} ms")
        results = {}
        for jobs in sorted(jobs_list, reverse=True):
            load0 = os.getloadavg()[0]
            repeats = [run_cli(args.n, jobs, tmp / f"j{jobs}-{i}", args.campaign, args.dof) for i in range(args.repeat)]
            walls = [r[0] for r in repeats]
            median = sorted(range(len(repeats)), key=lambda i: walls[i])[len(repeats) // 2]
            wall, parent, tree, rc, cpu_s, load1 = repeats[median]
            stats = json.loads((tmp / f"j{jobs}-{median}" / "summary.json").read_text())
            results[jobs] = {"wall_s": wall, "walls_s": walls, "runs_per_s": args.n / wall,
                             "runs_per_s_per_core": args.n / wall / jobs,
                             "peak_parent_MiB": parent, "peak_tree_MiB": tree, "exit": rc,
                             "cpu_s": cpu_s, "cpu_per_run_ms": 1e3 * cpu_s / args.n,
                             "load_average_before_after": [load0, load1],
                             "status_counts": stats["status_counts"],
                             "mean_flight_time_s": stats["statistics"]["flight_time_s"]["mean"]}
            spread = f" (median of {' '.join(f'{w:.2f}' for w in walls)})" if len(walls) > 1 else ""
            print(f"-n {args.n} --jobs {jobs} --dof {args.dof}: {wall:6.2f} s{spread}  {args.n / wall:6.1f} runs/s  "
                  f"{args.n / wall / jobs:6.1f} runs/s/core  peak RSS parent {parent:6.0f} MiB, "
                  f"with workers {tree:6.0f} MiB  CPU {cpu_s:6.1f} s ({1e3 * cpu_s / args.n:.0f} ms/run, "
                  f"{cpu_s / wall:.2f} cores busy)  load avg {load0:.1f}->{load1:.1f}  (exit {rc})")
        out = {"n": args.n, "dof": args.dof, "one_flight_s": flight, "jobs": results, "cpu_count": os.cpu_count(),
               "statuses_note": "status counts of the first job count's campaign",
               "statuses": next(iter(results.values()))["status_counts"] if results else None}
        if 1 in results and 2 in results:
            out["speedup_2_over_1"] = results[1]["wall_s"] / results[2]["wall_s"]
            print(f"speed-up of 2 jobs over 1: {out['speedup_2_over_1']:.2f}x (floor 1.8x)")
            alone, pair, ceiling = hardware_scaling(dof=args.dof)
            out["hardware_scaling"] = {"flight_alone_s": alone, "flight_side_by_side_s": pair, "ceiling": ceiling}
            print(f"this machine's ceiling, two bare flight loops side by side: {1e3 * alone:.1f} ms alone, "
                  f"{1e3 * pair:.1f} ms each together -> {ceiling:.2f}x")
        if not args.no_growth and results:
            jobs = max(results)
            small = max(2, args.n // 4)
            wall, parent, tree, rc, _, _ = run_cli(small, jobs, tmp / "small", args.campaign, args.dof)
            out["growth"] = {"n_small": small, "peak_parent_small_MiB": parent, "peak_tree_small_MiB": tree,
                             "peak_parent_MiB": results[jobs]["peak_parent_MiB"]}
            print(f"memory vs n (--jobs {jobs}): parent peak {parent:.0f} MiB at n={small}, "
                  f"{results[jobs]['peak_parent_MiB']:.0f} MiB at n={args.n}")
        if max(results, default=0) >= 2:
            best, floor = results[max(results)], FLOOR_S[args.dof]
            verdict = "meets" if best["wall_s"] <= floor else "misses"
            print(f"floor: {best['wall_s']:.2f} s for {args.n} {args.dof}DOF runs on {max(results)} jobs "
                  f"({verdict} {floor:g} s for 1000 runs); the prototype's 11 s needs ~"
                  f"{11 * max(results) / args.n * 1e3:.0f} ms of wall per run per core "
                  f"(one nominal flight here: {1e3 * flight:.1f} ms)")
    write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
