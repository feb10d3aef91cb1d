"""``bellerophon modes``: the linear modes of an aircraft about its trim (and their identification
from a flown response), or of a launcher's closed TVC loop at the times of its ascent that
``--at-s`` gives (required for a launcher; the same linearisation as ``bellerophon margins``).

Writes ``modes.csv``, ``modes.json`` (aircraft: trim, states, A and B, the step check, every mode
with its eigenvector, and the identification when asked) and ``pole_map.png``.
"""
import math

from bellerophon.commands._options import add_out, add_set, add_vehicle_dir, check_times
from bellerophon.errors import InputError

HELP = ("linear modes of an aircraft about its trim (short period, phugoid, Dutch roll, roll, spiral) and their "
        "identification from a flown response, or of a launcher's closed TVC loop at --at-s times of its ascent")
USAGE = ("%(prog)s AIRCRAFT_DIR [--set KEY=VALUE] [--no-servos] [--identify-column COLUMN ...] [--out DIR] "
         "[--no-plot]\n       %(prog)s [LAUNCHER_DIR] --at-s T [--at-s T ...] [--set KEY=VALUE] [--out DIR] [--no-plot]")


def add_arguments(parser):
    parser.usage = USAGE
    add_vehicle_dir(parser, "a vehicle directory: an aircraft (modes about its trim) or a launcher (closed-loop "
                            "modes at --at-s times of its ascent; default: the shipped B1)")
    parser.add_argument("--at-s", type=float, action="append", default=[], metavar="T",
                        help="launcher (required): a time of its nominal burns to take the modes at (repeatable; "
                             "a time outside the burns is refused, and so is --at-s on an aircraft)")
    add_set(parser, example="initial.alt_m=12192")
    add_out(parser, "out/modes")
    parser.add_argument("--no-servos", action="store_true",
                        help="aircraft: leave the servo states out: the surface and throttle positions are the inputs")
    parser.add_argument("--no-plot", action="store_true", help="do not write pole_map.png")
    parser.add_argument("--identify-column", default=None, metavar="COLUMN",
                        help="aircraft: fly the vehicle as `nominal` does and identify zeta, omega_n from this "
                             "history column (e.g. q_deg_per_s, airspeed_m_per_s, beta_deg) after the last pilot "
                             "input; the --identify-* options below need it")
    parser.add_argument("--identify-window-s", default=None, metavar="T0:T1",
                        help="the identification window [s] (default: from 0.5 s after the last pilot input change "
                             "to four periods of the nearest linear mode, or the end of the flight)")
    parser.add_argument("--identify-mode", default=None, metavar="NAME",
                        help="the linear mode to compare with (default: the oscillatory mode nearest in omega_n)")
    parser.add_argument("--identify-baseline-degree", type=int, default=None, choices=(0, 1, 2, 3),
                        help="degree of the polynomial baseline under the fitted damped sinusoid (default 2)")


def run(args):
    from bellerophon.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle_dir, args.set)
    _refuse_what_does_not_apply(vehicle.kind, args)
    if vehicle.kind != "aircraft":
        return _launcher(vehicle, args)
    return _aircraft(vehicle, args)


AIRCRAFT_ONLY = ("--no-servos", "--identify-column", "--identify-window-s", "--identify-mode",
                 "--identify-baseline-degree")
"""The options that apply to an aircraft only (refused on a launcher)."""


def _refuse_what_does_not_apply(kind, args):
    """Refuse, in one line, an option given for the other kind of vehicle, or an ``--identify-*``
    option without ``--identify-column``."""
    given = [flag for flag in AIRCRAFT_ONLY if getattr(args, flag[2:].replace("-", "_")) not in (None, False)]
    if kind != "aircraft" and given:
        raise InputError(None, given[0], "an option for an aircraft's modes, not a launcher's (a launcher takes "
                                         f"--at-s, --set, --out, --no-plot), got {given[0]} on a {kind}")
    if kind == "aircraft" and args.at_s:
        raise InputError(None, "--at-s", "a launcher's option: an aircraft's modes are about its trim "
                                         "(bellerophon trim, initial.*), got --at-s on an aircraft")
    alone = [flag for flag in given if flag.startswith("--identify-")] if not args.identify_column else []
    if kind == "aircraft" and alone:
        raise InputError(None, alone[0], f"--identify-column COLUMN with it (the history column to identify), "
                                         f"got {alone[0]} alone")
    check_times(args.at_s)


def _window(text):
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise InputError(None, "--identify-window-s", f"T0:T1 in seconds, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and b > a >= 0):
        raise InputError(None, "--identify-window-s", f"0 <= T0 < T1, got {text!r}")
    return a, b


def _aircraft(vehicle, args):
    """The modes about the trim, printed and written; with ``--identify-column``, the identification."""
    import sys
    from pathlib import Path

    from bellerophon.linear import aircraft
    from bellerophon.linear.identify import identify
    from bellerophon.linear.modes import mode_table, modes
    from bellerophon.rundir import command_output
    from bellerophon.tables import atomic_write, write_json

    window = _window(args.identify_window_s) if args.identify_window_s else None
    if args.identify_column:
        from bellerophon.flight.output import AIRCRAFT_HISTORY_COLUMNS
        names = [c.name for c in AIRCRAFT_HISTORY_COLUMNS][1:]
        if args.identify_column not in names:
            raise InputError(None, "--identify-column", f"a history column ({', '.join(names)}), "
                                                       f"got {args.identify_column!r}")
    with command_output(args.out, "modes") as stage:
        lin = aircraft.linearise(vehicle, servos=not args.no_servos)
        found = modes(lin)
        tr = lin.trim.as_dict()
        name = vehicle.data.get("name", vehicle.source.parent.name)
        earth_note = ("flat Earth: the local-level linearisation is exact" if lin.flat_earth else
                      "round rotating Earth: local-level approximation (Earth and transport rate, ~1e-4 rad/s, "
                      "left out of the attitude and rate kinematics)")
        print(f"{name}: modes about the trim at {tr['airspeed_m_per_s']:.2f} m/s, {tr['alt_m']:.1f} m "
              f"(alpha {tr['alpha_deg']:.4f} deg, elevator {tr['elevator_deg']:.4f} deg, throttle "
              f"{tr['throttle1_ratio']:.4f}, Mach {lin.mach:.3f})")
        print(f"  {len(lin.states)} states ({', '.join(lin.states)}); inputs {', '.join(lin.inputs)}; {earth_note}")
        print(f"  Jacobian: central differences, steps 1e-5 and 1e-4 of each state's scale agree to "
              f"{lin.step_check:.1e}")
        print(format_table(found))
        table = mode_table(found)
        csv = atomic_write(stage / "modes.csv", lambda fh: table.to_csv(fh, index=False))
        doc = {"vehicle": name, "vehicle_file": str(vehicle.source), "overrides": list(args.set), "trim": tr,
               "earth_model": "flat" if lin.flat_earth else "round", "formulation": earth_note,
               "states": [{"name": s, "unit": aircraft.UNITS[s]} for s in lin.states],
               "inputs": [{"name": s, "unit": aircraft.UNITS[s]} for s in lin.inputs],
               "a_matrix": lin.a.tolist(), "b_matrix": lin.b.tolist(),
               "jacobian_steps_ratio": list(aircraft.EPS_STEPS), "jacobian_step_check_ratio": lin.step_check,
               "modes": [dict(m.row(), eigenvector_magnitude=m.shape, eigenvector_phase_deg=m.phase_deg)
                         for m in found]}
        if args.identify_column:
            degree = 2 if args.identify_baseline_degree is None else args.identify_baseline_degree
            idf, mode = identify(vehicle, found, args.identify_column, window, args.identify_mode, degree)
            print(format_identification(idf, mode))
            doc["identification"] = dict(idf.as_dict(), linear_mode=mode.name if mode else None,
                                         linear=mode.parameters() if mode else None)
        paths = [csv, write_json(doc, stage / "modes.json")]
        if not args.no_plot:
            from bellerophon.figures.common import save
            from bellerophon.figures.loops import pole_map_figure
            paths.append(save(pole_map_figure(found, f"{name}: poles at {tr['airspeed_m_per_s']:.1f} m/s, "
                                                     f"{tr['alt_m']:.0f} m"), stage / "pole_map.png"))
    print("wrote " + ", ".join(str(Path(args.out) / p.name) for p in paths), file=sys.stderr)
    return 0


def format_table(found):
    """The mode table printed by ``bellerophon modes``: one line per mode."""
    head = (f"  {'mode':<18} {'eigenvalue [1/s]':>22} {'wn [rad/s]':>10} {'zeta':>7} {'period [s]':>10} "
            f"{'t1/2 [s]':>9} {'t2x [s]':>9}  dominant states (scaled eigenvector)")
    lines = [head]

    def f(v, fmt):
        return f"{v:{fmt}}" if math.isfinite(v) else "-"

    for m in found:
        p = m.parameters()
        lam = m.eigenvalue
        ev = f"{lam.real:.5f}" + (f" ± {lam.imag:.5f}i" if lam.imag > 0 else "")
        lines.append(f"  {m.name:<18} {ev:>22} {f(p['omega_n_rad_per_s'], '.4f'):>10} "
                     f"{f(p['zeta_ratio'], '.4f'):>7} {f(p['period_s'], '.2f'):>10} {f(p['t_half_s'], '.2f'):>9} "
                     f"{f(p['t_double_s'], '.1f'):>9}  {m.dominant() if m.axis != 'actuator' else ''}")
    return "\n".join(lines)


def format_identification(idf, mode):
    """The identification printed by ``bellerophon modes --identify-column``, against the linear mode."""
    lines = [f"identified from {idf.column}, {idf.t_start:.2f} - {idf.t_end:.2f} s ({idf.n_extrema} extrema):",
             f"  {'method':<34} {'zeta':>8} {'wn [rad/s]':>11} {'wd [rad/s]':>11} {'period [s]':>11}"]

    def row(label, d):
        def f(v):
            return f"{v:.4f}" if math.isfinite(v) else "-"
        return (f"  {label:<34} {f(d['zeta_ratio']):>8} {f(d['omega_n_rad_per_s']):>11} "
                f"{f(d['omega_d_rad_per_s']):>11} {f(d['period_s']):>11}")

    lines.append(row("overshoot and peak time", idf.overshoot))
    lines.append(row("log decrement", idf.decrement))
    lines.append(row("damped-sinusoid fit", idf.fit))
    if mode is not None:
        lines.append(row(f"linear model: {mode.name}", mode.parameters()))
    zf = idf.fit["zeta_ratio"]
    if mode is not None and math.isfinite(zf):
        lp = mode.parameters()
        if abs(zf - lp["zeta_ratio"]) > 0.3 * abs(lp["zeta_ratio"]) or \
                abs(idf.fit["omega_n_rad_per_s"] / lp["omega_n_rad_per_s"] - 1) > 0.3:
            lines.append(f"  (the fitted oscillation is not the {mode.name}'s: another mode, or a coupling "
                         "between modes, dominates this column in this window; choose --identify-window-s "
                         "or another column)")
    if idf.n_extrema < 2:
        lines.append("  (fewer than two extrema in the window: no free oscillation to identify; fly a pulse from "
                     "the trim, initial.start_mode = \"trim\", or choose --identify-window-s)")
    return "\n".join(lines)


def _launcher(vehicle, args):
    """The closed-loop modes (attitude loops, nozzle actuator, autopilot integral, the neutral roll
    integral) at each ``--at-s`` time; writes modes.csv, modes.json and the pole map."""
    import sys
    from pathlib import Path

    import pandas as pd

    from bellerophon.linear.slices import launcher_modes, packed_for_slicing
    from bellerophon.rundir import command_output
    from bellerophon.tables import atomic_write, write_json

    if not args.at_s:
        raise InputError(None, "--at-s", "one or more times of the launcher's burns [s], e.g. --at-s 20 --at-s 70")
    packed_for_slicing(vehicle, math.inf)              # refused before --out is touched
    with command_output(args.out, "modes") as stage:
        rows = launcher_modes(vehicle, args.at_s)
        if not rows:
            raise InputError(None, "--at-s", "times inside the nominal's burns (none of the given times is)")
        table = pd.DataFrame(rows)
        written = [atomic_write(stage / "modes.csv", lambda fh: table.to_csv(fh, index=False)),
                   write_json({"vehicle_file": str(vehicle.source), "overrides": list(args.set),
                               "modes": table.to_dict(orient="records")}, stage / "modes.json")]
        if not args.no_plot:
            from bellerophon.figures.common import save
            from bellerophon.figures.loops import launcher_pole_map_figure
            written.append(save(launcher_pole_map_figure(table), stage / "pole_map.png"))
    for t, g in table.groupby("t_s"):
        print(f"t = {t:.2f} s (stage {int(g['stage'].iloc[0])}): closed-loop modes, sampled loop")
        for _, r in g.iterrows():
            osc = f"wn {r['omega_n_rad_per_s']:8.3f} rad/s, zeta {r['zeta_ratio']:6.3f}"
            print(f"  {r['name']:28s} lambda {r['eigenvalue_real_per_s']:9.4f} {r['eigenvalue_imag_rad_per_s']:+8.4f}i  "
                  f"{osc}  [{r['dominant_states']}]")
    print("wrote " + ", ".join(str(Path(args.out) / p.name) for p in written), file=sys.stderr)
    return 0
