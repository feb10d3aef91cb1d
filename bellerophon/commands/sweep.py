"""``bellerophon sweep``: fly a 1-D or 2-D grid of vehicle parameters (a campaign over a grid,
:mod:`bellerophon.studies.sweep`) and draw each plotted column against the grid.

Exit status as ``bellerophon montecarlo`` (:mod:`bellerophon.commands.montecarlo`).
"""
from bellerophon.commands._options import add_dof, add_out, add_set, add_vehicle_dir, dof
from bellerophon.commands.montecarlo import add_backend, add_jobs, guarded

HELP = "fly a 1-D or 2-D grid of vehicle parameters and plot the results"
DEFAULT_PLOT = "periapsis_alt_km"
"""The column a sweep plots when no ``--plot`` is given."""
FIGURE_PREFIX = "sweep_"
"""Figures are ``sweep_<column>.png``."""


def add_arguments(parser):
    add_vehicle_dir(parser)
    parser.add_argument("--param", action="append", default=[], metavar="PATH=START:STOP:N",
                        help="a grid axis: N >= 2 values from START to STOP of a vehicle key (dotted path, in the "
                             "key's file unit), e.g. stage1.isp_vac_s=270:290:5; once or twice")
    add_out(parser, "out/sweep")
    add_jobs(parser)
    parser.add_argument("--resume", action="store_true", help="fly only the grid points missing from --out")
    add_backend(parser)
    add_set(parser, example="environment.gravity_model=j2")
    parser.add_argument("--plot", action="append", default=[], metavar="COLUMN",
                        help=f"summary column to draw (repeatable; default {DEFAULT_PLOT})")
    parser.add_argument("--requirement-min", action="append", default=[], metavar="COLUMN=VALUE",
                        help="a lower bound a point must meet (repeatable; default periapsis_alt_km=300 when no "
                             "bound is given)")
    parser.add_argument("--requirement-max", action="append", default=[], metavar="COLUMN=VALUE",
                        help="an upper bound a point must meet (repeatable)")
    parser.add_argument("--run-timeout", type=float, default=None, metavar="SECONDS",
                        help="per-run wall-time limit (default 60)")
    add_dof(parser)


def write_figures(table, campaign, plots, out_dir):
    """Write ``sweep_<column>.png`` per plotted column into ``out_dir`` (a curve for a 1-D sweep,
    a contour map for a 2-D one); remove older ``sweep_*.png`` there; returns the file names."""
    from pathlib import Path

    from bellerophon.figures import sweep as figures
    from bellerophon.figures.common import save

    out_dir = Path(out_dir)
    axes = [(a.path, a.points) for a in campaign.dispersions]
    names = []
    for col in plots:
        if len(axes) == 1:
            fig = figures.sweep_curve_figure(table, axes[0][0], col, campaign.requirement)
        else:
            fig = figures.sweep_contour_figure(table, axes, col, campaign.requirement)
        name = f"{FIGURE_PREFIX}{col}.png"
        save(fig, out_dir / name)
        names.append(name)
    for stale in out_dir.glob(f"{FIGURE_PREFIX}*.png"):
        if stale.name not in names:
            stale.unlink(missing_ok=True)
    return names


def _fmt(v):
    if v is None:
        return "-"
    a = abs(v)
    return f"{v:.4g}" if a != 0 and (a < 1e-2 or a >= 1e6) else f"{v:.2f}"


def format_sweep(summary):
    """The text ``bellerophon sweep`` prints from its summary.json."""
    s = summary["sweep"]
    grid = " x ".join(f"{a['path']} {a['start']:g}..{a['stop']:g} ({a['points_count']})" for a in s["axes"])
    dof = summary.get("dof", 6)
    lines = [f"sweep: {s['points_count']:,} grid points, {grid}, plus the nominal run 0; {dof}DOF"
             + (f", {summary['elapsed_s']:.1f} s" if summary.get("elapsed_s") is not None else "")
             + (f" ({summary['runs_flown_now']:,} runs flown now)" if "runs_flown_now" in summary else "")]
    lines.append(f"requirement: {s['requirement']}: met by {s['meeting_requirement_count']:,}/"
                 f"{s['points_in_table']:,} points")
    lines.append("points by status: " + ", ".join(f"{k} {v:,}" for k, v in s["status_counts"].items()))
    b = s.get("best")
    if b:
        where = ", ".join(f"{k} = {v:g}" for k, v in b["point"].items())
        lines.append(f"best {b['column']} ({b['sense']}, of {b['among']}): {_fmt(b['value'])} at {where} "
                     f"(run {b['run_id']})")
    elif s["plots"]:
        lines.append(f"best {s['plots'][0]}: no point with a value")
    nom = summary.get("nominal")
    if nom:
        col = s["plots"][0] if s["plots"] else "periapsis_alt_km"
        lines.append(f"nominal (run 0): {nom['status']}, {col} {_fmt(nom.get(col))}"
                     + ("" if nom.get("success") else " (misses the requirement)"))
    return "\n".join(lines)

def run(args):
    import json
    from pathlib import Path

    def sweep():
        from bellerophon.montecarlo.runner import RunOptions
        from bellerophon.studies.sweep import check_plots, run_sweep, sweep_campaign

        options = RunOptions(jobs_count=args.jobs, out_dir=args.out, resume=args.resume, backend=args.backend,
                             scheduler=args.scheduler, run_timeout_s=args.run_timeout, progress=True,
                             dof=dof(args.dof))
        campaign = sweep_campaign(args.vehicle_dir, args.param, args.set, args.requirement_min,
                                  args.requirement_max)
        plots = check_plots(args.plot or [DEFAULT_PLOT], campaign.vehicle.n_stages)
        return run_sweep(campaign, plots, options, draw=write_figures)

    dof(args.dof)                        # refused before any worker starts
    table, status = guarded(args, sweep)
    if status is not None:
        return status
    out = Path(args.out)
    summary = json.loads((out / "summary.json").read_text())
    print(format_sweep(summary))
    print("figures: " + ", ".join(str(out / f) for f in summary["sweep"]["figures"]))
    print(f"tables: {out / 'runs.parquet'}, runs.csv, summary.json, manifest.json")
    return 0
