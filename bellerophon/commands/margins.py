"""``bellerophon margins``: the TVC-loop gain, phase and delay margins at slices of a launcher's
nominal ascent: margins.csv / margins.parquet / margins.json, the margins against time, and Bode
and Nichols plots at the slices of the smallest phase margin (and at each ``--at-s``)."""
from bellerophon.commands._options import add_out, add_set, add_vehicle_dir, check_times

HELP = "TVC-loop gain, phase and delay margins along a launcher's nominal ascent"


def add_arguments(parser):
    add_vehicle_dir(parser, "a launcher's vehicle directory (default: the shipped B1)")
    parser.add_argument("--every-s", type=float, default=5.0, metavar="S",
                        help="slice spacing in each burn (default 5 s; at least one autopilot tick, and at most "
                             "10,000 slices over the burns: a smaller spacing is refused, naming the smallest)")
    parser.add_argument("--at-s", type=float, action="append", default=[], metavar="T",
                        help="also a slice at this time, with its Bode and Nichols plots (repeatable; a time "
                             "outside the nominal's burns is refused, naming them)")
    add_set(parser)
    add_out(parser, "out/margins")


def run(args):
    import math
    import sys
    from pathlib import Path

    from bellerophon.errors import InputError
    from bellerophon.figures.common import save
    from bellerophon.figures.loops import bode_figure, margins_figure, nichols_figure
    from bellerophon.linear.slices import margin_table, packed_for_slicing, requirement_checks
    from bellerophon.rundir import command_output
    from bellerophon.tables import write_frame, write_json
    from bellerophon.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle_dir, args.set)
    if vehicle.kind != "launcher":
        raise InputError(vehicle.source, "kind", "a launcher: the TVC loop is a launcher's (an aircraft: bellerophon modes)")
    if not (math.isfinite(args.every_s) and args.every_s > 0):
        raise InputError(None, "--every-s", f"a positive number of seconds, got {args.every_s!r}")
    check_times(args.at_s)
    packed_for_slicing(vehicle, args.every_s)          # refused before --out is touched
    requirement = vehicle.data.get("margins", {})
    with command_output(args.out, "margins") as stage:
        table, loops = margin_table(vehicle, args.every_s, tuple(args.at_s))
        short = requirement_checks(table, vehicle)
        written = write_frame(table, stage, "margins")
        worst = table.loc[table.groupby("axis")["phase_margin_deg"].idxmin()]
        shown = sorted({(float(r["t_s"]), r["axis"]) for _, r in worst.iterrows()}
                       | {(t, a) for t in args.at_s for (tt, a) in loops if abs(tt - t) < 1e-6})
        written.append(write_json({"vehicle_file": str(vehicle.source), "overrides": list(args.set),
                                   "requirement": requirement,
                                   "below_requirement": [dict(zip(("t_s", "axis", "margin", "value", "required"), s))
                                                         for s in short],
                                   "slices": table.to_dict(orient="records")}, stage / "margins.json"))
        written.append(save(margins_figure(table, requirement), stage / "margins_vs_time.png"))
        for t, axis in shown:
            written += [save(bode_figure(loops[(t, axis)], f"{axis}, t = {t:.2f} s"), stage / f"bode_{axis}_{t:.2f}s.png"),
                        save(nichols_figure(loops[(t, axis)], f"{axis}, t = {t:.2f} s"),
                             stage / f"nichols_{axis}_{t:.2f}s.png")]
    print(format_margins(table, short, requirement))
    print(f"wrote {len(written)} files to {Path(args.out)}/", file=sys.stderr)
    return 0


def format_margins(table, short, requirement):
    """The lines printed by ``bellerophon margins``: per axis the smallest margins and where, the
    slices outside the sliding law's boundary layer, and the slices short of the requirement."""
    lines = []
    for axis, g in table.groupby("axis"):
        i_pm, i_gm, i_lo = g["phase_margin_deg"].idxmin(), g["gain_margin_dB"].idxmin(), g["gain_margin_low_dB"].idxmax()
        lines.append(f"{axis}: min phase margin {g.loc[i_pm, 'phase_margin_deg']:.2f} deg at t = {g.loc[i_pm, 't_s']:.2f} s "
                     f"(crossover {g.loc[i_pm, 'gain_crossover_rad_per_s']:.2f} rad/s, delay margin "
                     f"{g.loc[i_pm, 'delay_margin_s'] * 1e3:.1f} ms); min gain margin {g.loc[i_gm, 'gain_margin_dB']:.2f} dB "
                     f"at t = {g.loc[i_gm, 't_s']:.2f} s; lower gain margin {g.loc[i_lo, 'gain_margin_low_dB']:.2f} dB at "
                     f"t = {g.loc[i_lo, 't_s']:.2f} s")
    outside = table[~table["in_boundary_layer"]]
    if len(outside):
        lines.append(f"{len(outside)} slices outside the sliding law's boundary layer (not linear there): "
                     + ", ".join(f"{t:.2f} s" for t in sorted(set(outside['t_s']))))
    for t, axis, what, value, req in short:
        lines.append(f"below the requirement: {axis} {what} {value:.2f} at t = {t:.2f} s (required {req:g})")
    if not short and requirement:
        lines.append("every slice meets the [margins] requirement")
    return "\n".join(lines)
