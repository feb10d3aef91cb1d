"""``bellerophon montecarlo``: run a Monte Carlo dispersion campaign.

Exit status: 0 (1 with ``--strict`` when a run failed the requirement); 2 for bad input (one line
naming the file or flag, nothing run); 1 when an output file cannot be written (one line, ``cannot
write PATH: REASON``; the finished chunks are kept); 130 on Ctrl-C and 143 on SIGTERM (the finished
chunks are kept, and ``--resume`` flies only the missing runs).

Building this parser imports nothing heavy: the local workers are started (and import the flight
stack) while the parent loads the campaign.
"""
from bellerophon.commands._options import add_dof, add_out, dof

HELP = "run a Monte Carlo dispersion campaign"


def add_arguments(parser):
    parser.add_argument("-n", default=None, metavar="RUNS",
                        help="number of runs, e.g. 1000 or 1e4 (overrides the campaign's)")
    parser.add_argument("--campaign", default=None, help="campaign TOML (default campaigns/default.toml)")
    parser.add_argument("--seed", type=int, default=None, help="master seed (overrides the campaign's)")
    add_jobs(parser)
    add_out(parser, "out/montecarlo")
    parser.add_argument("--resume", action="store_true", help="run only the runs missing from --out")
    parser.add_argument("--runs", default=None, metavar="LIST", help="run only these run ids, e.g. 0,17,400-410")
    add_backend(parser)
    parser.add_argument("--history-dt", type=float, default=None, metavar="SECONDS",
                        help="also write history.parquet, decimated to this interval")
    parser.add_argument("--strict", action="store_true", help="exit non-zero when any run fails")
    parser.add_argument("--margins", action="store_true",
                        help="launcher: also each run's smallest TVC-loop margins along its ascent (summary columns "
                             "min_phase_margin_deg, min_gain_margin_dB, ...; slices every margins.slice_every_s); "
                             "a campaign requirement may then bound them")
    parser.add_argument("--run-timeout", type=float, default=None, metavar="SECONDS",
                        help="per-run wall-time limit (default: the campaign's)")
    add_dof(parser)


def add_jobs(parser):
    parser.add_argument("--jobs", type=int, default=-1,
                        help="parallel worker processes (default -1: every usable core; at most that many)")


def add_backend(parser):
    parser.add_argument("--backend", choices=("loky", "dask"), default="loky", help="parallel backend")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler address (tcp://HOST:PORT); with --backend dask")


def runs_count(text):
    """``-n``: '1000', '1e4' -> an int (None stays None); InputError for anything else."""
    from bellerophon.errors import InputError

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


def _options(args):
    from bellerophon.errors import InputError
    from bellerophon.montecarlo.runner import RunOptions
    from bellerophon.montecarlo.runset import parse_runs

    flight = None
    if args.margins:
        if dof(args.dof) != 6:
            raise InputError(None, "--margins", "the 6DOF (--dof 6): a point mass has no attitude loop")
        from bellerophon.linear.slices import flight_with_margins
        flight = flight_with_margins
    return RunOptions(runs_count=runs_count(args.n), seed=args.seed, jobs_count=args.jobs, out_dir=args.out,
                      flight=flight, resume=args.resume, run_ids=parse_runs(args.runs) if args.runs else None,
                      backend=args.backend, scheduler=args.scheduler, history_dt_s=args.history_dt,
                      run_timeout_s=args.run_timeout, progress=True, dof=dof(args.dof))


def run(args):
    import json
    from pathlib import Path

    def campaign():
        options = _options(args)                 # the flags first: a bad one costs no campaign load
        from bellerophon.montecarlo.campaign import load_campaign, resolve_campaign
        from bellerophon.montecarlo.runner import run_campaign

        campaign = load_campaign(resolve_campaign(args.campaign),
                                 extra_columns=getattr(options.flight, "extra_columns", ()))
        return run_campaign(campaign, options)

    runs_count(args.n)                   # a flag that does not even parse is refused before any worker starts
    dof(args.dof)
    table, status = guarded(args, campaign)
    if status is not None:
        return status
    from bellerophon.results.stats import format_summary

    out = Path(args.out)
    print(format_summary(json.loads((out / "summary.json").read_text())))
    print(f"tables: {out / 'runs.parquet'}, runs.csv, summary.json, manifest.json"
          + (", history.parquet" if (out / "history.parquet").exists() else ""))
    failed = int((~table["success"]).sum())
    return 1 if args.strict and failed else 0


def guarded(args, work):
    """``work()`` under :func:`bellerophon.signals.interruptible` (SIGTERM raised as
    :class:`~bellerophon.signals.Terminated`): (its value, None), or (None, 1) when an output file
    cannot be written (one line); an interruption is re-raised after saying where the finished
    chunks are kept. The local workers of ``args.backend`` / ``args.jobs`` are started first
    (:func:`~bellerophon.montecarlo.backends.prestart`); if no run takes them over, their preloads
    are waited for (:func:`~bellerophon.montecarlo.backends.join_prestart`)."""
    import sys

    from bellerophon.montecarlo import backends
    from bellerophon.signals import interruptible

    try:
        with interruptible():
            backends.prestart(args.backend, args.jobs, args.scheduler)   # the workers import meanwhile
            try:
                return work(), None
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
