"""``bellerophon nominal``: fly the undispersed vehicle once, write its summary, history and plots.

Every input (vehicle, ``--set``, ``--history-dt``, ``--out``, ``--flightgear``) is checked before the
flight, so bad input costs no flight. The output directory is the run's own: it is locked while
the flight runs and replaced as a whole afterwards (:func:`bellerophon.rundir.command_output`),
so no file of an earlier flight stays beside the new ones. With ``--flightgear`` the history is
replayed after the files are written.
"""
from bellerophon.commands._options import add_dof, add_out, add_set, add_vehicle_dir, dof

HELP = "fly one undispersed flight of a vehicle (6DOF, or 3DOF with --dof 3)"


def add_arguments(parser):
    add_vehicle_dir(parser)
    add_out(parser, "out/nominal")
    add_set(parser)
    parser.add_argument("--history-dt", type=float, default=0.1, metavar="SECONDS",
                        help="history sample interval in seconds (default 0.1 = 10 Hz)")
    parser.add_argument("--no-plot", action="store_true", help="do not write PNG plots")
    add_dof(parser)
    parser.add_argument("--trim-file", default=None, metavar="TRIM_JSON",
                        help="aircraft: start from this trim (written by bellerophon trim) instead of solving one")
    parser.add_argument("--flightgear", default=None, metavar="HOST:PORT",
                        help="after the flight, replay its history to FlightGear's native-FDM UDP input "
                             "(fgfs --fdm=null --native-fdm=socket,in,60,,PORT,udp)")
    parser.add_argument("--flightgear-speed", type=float, default=None, metavar="FACTOR",
                        help="replay speed for --flightgear: 1 = real time (default), 2 = twice as fast")


def format_aircraft_summary(vehicle, s):
    """An aircraft flight's summary as printed."""
    name = vehicle.data.get("name", vehicle.source.parent.name)
    lines = [f"{name}: {s['status']} — {s['reason']}"]
    if "trim" in s:
        t = s["trim"]
        lines.append(f"  trim at {t['airspeed_m_per_s']:.2f} m/s, {t['alt_m']:.1f} m: alpha {t['alpha_deg']:.4f} deg, "
                     f"elevator {t['elevator_deg']:.4f} deg, throttle {t['throttle1_ratio']:.4f} "
                     f"(thrust {t['thrust_kN']:.2f} kN), residual {t['residual']:.1e}")
    lines += [f"  altitude change {s['alt_change_m']:.2f} m (min {s['min_alt_m']:.1f}, max {s['max_alt_m']:.1f} m)",
              f"  airspeed {s['min_airspeed_m_per_s']:.2f} - {s['max_airspeed_m_per_s']:.2f} m/s, "
              f"final {s['final_airspeed_m_per_s']:.2f} m/s",
              f"  load factor {s['min_load_factor_ratio']:.3f} - {s['max_load_factor_ratio']:.3f}, max |alpha| "
              f"{s['max_alpha_deg']:.2f} deg, max |beta| {s['max_beta_deg']:.3f} deg",
              f"  final attitude: roll {s['final_roll_deg']:.3f}, pitch {s['final_pitch_deg']:.3f}, "
              f"heading {s['final_yaw_deg']:.3f} deg"]
    return "\n".join(lines)


def format_summary(vehicle, s):
    """The insertion summary as printed (plain text, one fact per line)."""
    import math

    if vehicle.kind == "aircraft":
        return format_aircraft_summary(vehicle, s)
    name = vehicle.data.get("name", vehicle.source.parent.name)
    lines = [f"{name}: {s['status']} — {s['reason']}" + (" (3DOF point mass)" if s.get("dof") == 3 else ""),
             f"  periapsis {s['periapsis_alt_km']:.1f} km, apoapsis {s['apoapsis_alt_km']:.1f} km "
             f"(altitudes above 6378.137 km; periapsis above 6356.75 km: {s['periapsis_alt_seed_km']:.1f} km)",
             f"  e = {s['eccentricity']:.5f}, i = {s['inclination_deg']:.3f} deg, a = {s['sma_km']:.1f} km, "
             f"period {s['period_s']:.1f} s",
             f"  insertion at t = {s['flight_time_s']:.2f} s, h = {s['insertion_alt_km']:.1f} km, "
             f"v = {s['insertion_speed_m_per_s']:.1f} m/s, mass {s['final_mass_kg']:.3f} kg"]
    for k in range(1, vehicle.n_stages + 1):
        if not math.isnan(s[f"burnout_time_stage{k}_s"]):
            lines.append(f"  stage {k}: burnout t = {s[f'burnout_time_stage{k}_s']:.2f} s, "
                         f"mass {s[f'burnout_mass_stage{k}_kg']:.3f} kg, delivered Isp {s[f'isp_stage{k}_s']:.2f} s")
    lines.append(f"  max qbar {s['max_qbar_Pa']:.0f} Pa, max alpha {s['max_alpha_deg']:.1f} deg, "
                 f"max TVC {s['max_tvc_delta_deg']:.2f} deg (saturated {s['tvc_saturated_time_s']:.2f} s), "
                 f"max attitude error {s['max_attitude_error_deg']:.2f} deg")
    return "\n".join(lines)


def _flightgear_target(args):
    """(host, port, speed) of ``--flightgear`` / ``--flightgear-speed``, checked and the host
    resolved; None without ``--flightgear``."""
    from bellerophon.errors import InputError

    if args.flightgear is None:
        if args.flightgear_speed is not None:
            raise InputError(None, "--flightgear-speed", "only with --flightgear HOST:PORT")
        return None
    from bellerophon.flight import flightgear

    host, port = flightgear.parse_endpoint(args.flightgear)
    flightgear.resolve(host, port)
    speed = 1.0 if args.flightgear_speed is None else args.flightgear_speed
    flightgear.check_speed(speed)
    return host, port, speed


def _replay(history, target, vehicle):
    import sys

    from bellerophon.flight import flightgear
    from bellerophon.params.pack_aircraft import aircraft_models

    host, port, speed = target
    sys.stdout.flush()
    span = history["t_s"].iloc[-1] - history["t_s"].iloc[0]
    print(f"flightgear: replaying {len(history)} packets ({span:.1f} s of flight) to {host}:{port} "
          f"at {speed:g}x real time; Ctrl-C stops", file=sys.stderr)
    full = flightgear.aircraft_full_deflection(aircraft_models(vehicle)[0].aero) if vehicle.kind == "aircraft" else None
    sent = flightgear.stream(history, host, port, speed=speed, full_deflection_deg=full)
    print(f"flightgear: sent {sent} packets to {host}:{port}", file=sys.stderr)


def run(args):
    import sys
    from pathlib import Path

    from bellerophon.errors import InputError
    from bellerophon.flight.aircraft_flight import run_aircraft
    from bellerophon.flight.history import check_history_dt
    from bellerophon.flight.simulate import run_flight
    from bellerophon.flight.trim import read_trim_file
    from bellerophon.rundir import command_output
    from bellerophon.tables import write_frame, write_json
    from bellerophon.vehicle import load_vehicle

    flown_dof = dof(args.dof)
    vehicle = load_vehicle(args.vehicle_dir, args.set)
    aircraft = vehicle.kind == "aircraft"
    if aircraft and flown_dof != 6:
        raise InputError(None, "--dof", f"6 for an aircraft (the point-mass mode is a launcher's), got {args.dof!r}")
    check_history_dt(args.history_dt, vehicle.flight_time_limit_s)
    target = _flightgear_target(args)
    trimmed = None
    if args.trim_file:
        if not aircraft:
            raise InputError(None, "--trim-file", "an aircraft vehicle (a launcher has no trim)")
        vehicle, trimmed = read_trim_file(args.trim_file, vehicle)
    with command_output(args.out, "nominal") as stage:
        if trimmed is not None:
            result = run_aircraft(vehicle, history_dt=args.history_dt, trim_result=trimmed)
        else:
            result = run_flight(vehicle, history_dt=args.history_dt, dof=flown_dof)
        summary = dict(result.summary, vehicle=vehicle.data.get("name", ""), vehicle_file=str(vehicle.source),
                       overrides=list(args.set), dof=flown_dof)
        written = [write_json(summary, stage / "summary.json")]
        written += write_frame(result.history, stage, "history")
        if not args.no_plot:
            from bellerophon.figures.aircraft import aircraft_figures
            from bellerophon.figures.flight import nominal_figures
            written += (aircraft_figures if aircraft else nominal_figures)(result.history, result.summary, stage)
    out = Path(args.out)
    print(format_summary(vehicle, summary))
    print(f"wrote {len(written)} files to {out}/: " + ", ".join(p.name for p in written), file=sys.stderr)
    if target is not None:
        _replay(result.history, target, vehicle)
    return 0
