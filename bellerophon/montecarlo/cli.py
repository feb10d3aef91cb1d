"""``bellerophon montecarlo`` and ``bellerophon sweep``: their command-line arguments and the
commands.

Exit status: 0 (1 with ``--strict`` when a run failed the requirement); 2 for bad input (one line
naming the file or flag, nothing run); 1 when an output file cannot be written (one line, ``cannot
write PATH: REASON``; the finished chunks are kept); 130 on Ctrl-C and 143 on SIGTERM (the finished
chunks are kept, and ``--resume`` flies only the missing runs).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from bellerophon.errors import InputError
from bellerophon.montecarlo import backends
from bellerophon.signals import interruptible

DEFAULT_CAMPAIGN = Path("campaigns") / "default.toml"
DEFAULT_PLOT = "periapsis_alt_km"
"""The column a sweep plots when no ``--plot`` is given (here, not in the numpy-bound sweep module:
building the parser must not import numpy before the workers are started)."""


def add_parser(subparsers):
    """Add the ``montecarlo`` subcommand to an argparse subparsers object."""
    m = subparsers.add_parser("montecarlo", help="run a Monte Carlo dispersion campaign")
    m.add_argument("-n", default=None, metavar="RUNS",
                   help="number of runs, e.g. 1000 or 1e4 (overrides the campaign's)")
    m.add_argument("--campaign", default=None, help="campaign TOML (default campaigns/default.toml)")
    m.add_argument("--seed", type=int, default=None, help="master seed (overrides the campaign's)")
    m.add_argument("--jobs", type=int, default=-1,
                   help="parallel worker processes (default -1: every usable core; at most that many)")
    m.add_argument("--out", default="out/montecarlo", help="output directory (default out/montecarlo)")
    m.add_argument("--resume", action="store_true", help="run only the runs missing from --out")
    m.add_argument("--runs", default=None, metavar="LIST",
                   help="run only these run ids, e.g. 0,17,400-410")
    m.add_argument("--backend", choices=("loky", "dask"), default="loky", help="parallel backend")
    m.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (tcp://HOST:PORT); with --backend dask")
    m.add_argument("--history-dt", type=float, default=None, metavar="SECONDS",
                   help="also write history.parquet, decimated to this interval")
    m.add_argument("--strict", action="store_true", help="exit non-zero when any run fails")
    m.add_argument("--margins", action="store_true",
                   help="launcher: also each run's smallest TVC-loop margins along its ascent (summary columns "
                        "min_phase_margin_deg, min_gain_margin_dB, ...; slices every margins.slice_every_s)")
    m.add_argument("--run-timeout", type=float, default=None, metavar="SECONDS",
                   help="per-run wall-time limit (default: the campaign's)")
    _add_dof(m)
    return m


def _add_dof(parser):
    parser.add_argument("--dof", default="6", metavar="3|6",
                        help="degrees of freedom of every flight: 6 rigid body with autopilot and TVC "
                             "(default), 3 point mass (faster); recorded in the manifest")


def add_sweep_parser(subparsers):
    """Add the ``sweep`` subcommand to an argparse subparsers object."""
    s = subparsers.add_parser("sweep", help="fly a 1-D or 2-D grid of vehicle parameters and plot the results")
    s.add_argument("vehicle_dir", nargs="?", default=None,
                   help="vehicle directory (default: the shipped B1 vehicle, trajectories/b1)")
    s.add_argument("--param", action="append", default=[], metavar="PATH=START:STOP:N",
                   help="a grid axis: N >= 2 values from START to STOP of a vehicle key (dotted path, in the "
                        "key's file unit), e.g. stage1.isp_vac_s=270:290:5; once or twice")
    s.add_argument("--out", default="out/sweep", help="output directory (default out/sweep)")
    s.add_argument("--jobs", type=int, default=-1,
                   help="parallel worker processes (default -1: every usable core; at most that many)")
    s.add_argument("--resume", action="store_true", help="fly only the grid points missing from --out")
    s.add_argument("--backend", choices=("loky", "dask"), default="loky", help="parallel backend")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (tcp://HOST:PORT); with --backend dask")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a fixed override of a vehicle key for every run, e.g. environment.gravity_model=j2 "
                        "(repeatable)")
    s.add_argument("--plot", action="append", default=[], metavar="COLUMN",
                   help=f"summary column to draw (repeatable; default {DEFAULT_PLOT})")
    s.add_argument("--requirement-min", action="append", default=[], metavar="COLUMN=VALUE",
                   help="a lower bound a point must meet (repeatable; default periapsis_alt_km=300 when no "
                        "bound is given)")
    s.add_argument("--requirement-max", action="append", default=[], metavar="COLUMN=VALUE",
                   help="an upper bound a point must meet (repeatable)")
    s.add_argument("--run-timeout", type=float, default=None, metavar="SECONDS",
                   help="per-run wall-time limit (default 60)")
    _add_dof(s)
    return s


def resolve_campaign(path):
    """A campaign file: as given (relative to the cwd), else relative to the repository root."""
    from bellerophon.montecarlo.campaign import REPO_ROOT

    p = Path(path if path is not None else DEFAULT_CAMPAIGN).expanduser()
    if p.is_absolute() or p.exists():
        return p
    alt = REPO_ROOT / p
    return alt if alt.exists() else p


def runs_count(text):
    """``-n``: '1000', '1e4' -> an int (None stays None); InputError for anything else."""
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        try:
            value = float(text)
        except ValueError:
            value = None
        if value is None or not value.is_integer():
            raise InputError(None, "-n", f"a whole number of runs, e.g. 1000 or 1e4, got {text!r}") from None
        value = int(value)
    return value


def dof(text):
    """``--dof``: '3' or '6' -> the int; InputError for anything else."""
    value = str(text).strip()
    if value not in ("3", "6"):
        raise InputError(None, "--dof", f"3 (point mass) or 6 (rigid body), got {text!r}")
    return int(value)


def _options(args):
    from bellerophon.montecarlo.runner import RunOptions
    from bellerophon.montecarlo.runset import parse_runs

    flight = None
    if getattr(args, "margins", False):
        if dof(getattr(args, "dof", "6")) != 6:
            raise InputError(None, "--margins", "the 6DOF (--dof 6): a point mass has no attitude loop")
        from bellerophon.analysis.margins import flight_with_margins
        flight = flight_with_margins
    return RunOptions(runs_count=runs_count(args.n), seed=args.seed, jobs_count=args.jobs, out_dir=args.out, flight=flight,
                      resume=args.resume, run_ids=parse_runs(args.runs) if args.runs else None,
                      backend=args.backend, scheduler=args.scheduler, history_dt_s=args.history_dt,
                      run_timeout_s=getattr(args, "run_timeout", None), progress=True,
                      dof=dof(getattr(args, "dof", "6")))


def command(args):
    """``bellerophon montecarlo``: returns the exit status (see the module docstring)."""
    def run():
        options = _options(args)                 # the flags first: a bad one costs no campaign load
        from bellerophon.montecarlo.campaign import load_campaign
        from bellerophon.montecarlo.runner import run_campaign

        return run_campaign(load_campaign(resolve_campaign(args.campaign)), options)

    runs_count(args.n)                   # a flag that does not even parse is refused before any worker starts
    dof(getattr(args, "dof", "6"))
    table, status = _guarded(args, run)
    if status is not None:
        return status
    from bellerophon.montecarlo.stats import format_summary

    out = Path(args.out)
    print(format_summary(json.loads((out / "summary.json").read_text())))
    print(f"tables: {out / 'runs.parquet'}, runs.csv, summary.json, manifest.json"
          + (", history.parquet" if (out / "history.parquet").exists() else ""))
    failed = int((~table["success"]).sum())
    return 1 if args.strict and failed else 0


def sweep_command(args):
    """``bellerophon sweep``: returns the exit status (see the module docstring)."""
    def run():
        from bellerophon.montecarlo.runner import RunOptions
        from bellerophon.montecarlo.sweep import check_plots, run_sweep, sweep_campaign

        options = RunOptions(jobs_count=args.jobs, out_dir=args.out, resume=args.resume, backend=args.backend,
                             scheduler=args.scheduler, run_timeout_s=args.run_timeout, progress=True,
                             dof=dof(args.dof))
        campaign = sweep_campaign(args.vehicle_dir, args.param, args.set, args.requirement_min,
                                  args.requirement_max)
        plots = check_plots(args.plot, campaign.vehicle.n_stages)
        return run_sweep(campaign, plots, options)

    dof(args.dof)                        # refused before any worker starts
    table, status = _guarded(args, run)
    if status is not None:
        return status
    from bellerophon.montecarlo.sweep import format_sweep

    out = Path(args.out)
    summary = json.loads((out / "summary.json").read_text())
    print(format_sweep(summary))
    print("figures: " + ", ".join(str(out / f) for f in summary["sweep"]["figures"]))
    print(f"tables: {out / 'runs.parquet'}, runs.csv, summary.json, manifest.json")
    return 0


def _guarded(args, run):
    """``run()`` under :func:`bellerophon.signals.interruptible` (SIGTERM raised as
    :class:`~bellerophon.signals.Terminated`): (its value, None), or (None, 1) when an output file
    cannot be written (one line); an interruption is re-raised after saying where the finished
    chunks are kept. The local workers of ``args.backend`` / ``args.jobs`` are started first
    (:func:`~bellerophon.montecarlo.backends.prestart`); if no run takes them over, their preloads
    are waited for (:func:`~bellerophon.montecarlo.backends.join_prestart`)."""
    try:
        with interruptible():
            backends.prestart(args.backend, args.jobs, args.scheduler)   # the workers import meanwhile
            try:
                return run(), None
            finally:
                backends.join_prestart()
    except KeyboardInterrupt:
        from bellerophon.montecarlo import outdir
        from bellerophon.montecarlo.chunks import CHUNK_DIR

        where = outdir.resume_dir(args.out) / CHUNK_DIR
        if where.is_dir():
            print(f"bellerophon: finished chunks are kept in {where}; rerun with --resume to fly only the "
                  "missing runs", file=sys.stderr)
        raise
    except OSError as err:
        if not err.filename:
            raise
        print(f"bellerophon: error: cannot write {err.filename}: {err.strerror or err}", file=sys.stderr)
        return None, 1
