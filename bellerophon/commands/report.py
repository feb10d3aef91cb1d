"""``bellerophon report RUN_DIR``: the figures and one self-contained ``report.html`` of a campaign's
run directory (:func:`bellerophon.report.build.build_report`); prints where the page is."""
HELP = "figures and report.html for a Monte Carlo output directory"


def add_arguments(parser):
    parser.add_argument("run_dir", help="a bellerophon montecarlo output directory")
    parser.add_argument("--out", default=None, help="report directory (default RUN_DIR/report)")
    parser.add_argument("--compare", default=None, metavar="OTHER_RUN_DIR",
                        help="a second campaign's output directory to compare with (e.g. open vs closed loop)")


def run(args):
    """Exit status 0; bad input (a bad ``--out`` included) raises
    :class:`bellerophon.errors.InputError`, a failed write an OSError naming the file."""
    import sys

    from bellerophon.report.build import build_report

    path = build_report(args.run_dir, args.out, args.compare)
    print(f"bellerophon report: wrote {path}", file=sys.stderr)
    return 0
