"""``bellerophon steer``: generate the pitch program for a target orbit (3DOF least squares,
:mod:`bellerophon.studies.steer`), checked in the 6DOF; exit 1 if the 3DOF result misses the
target or the 6DOF check misses orbit, 2 for input that makes no sense."""
import math

from bellerophon.commands._options import add_out, add_set, add_vehicle_dir
from bellerophon.errors import InputError

HELP = "optimise the pitch program for a target orbit (3DOF), checked in the 6DOF"


def add_arguments(parser):
    add_vehicle_dir(parser, "vehicle directory (default: trajectories/b1)")
    parser.add_argument("--periapsis-km", type=float, required=True, help="target periapsis altitude above 6378.137 km")
    parser.add_argument("--apoapsis-km", type=float, required=True, help="target apoapsis altitude above 6378.137 km")
    parser.add_argument("--inclination-deg", type=float, default=None,
                        help="target inclination (default: free); one the launch site reaches, |latitude| to "
                             "180 - |latitude| deg")
    parser.add_argument("--max-alpha-air-deg", type=float, default=None,
                        help="limit (>= 0) on the angle of attack wherever the air acts, separation coasts included")
    parser.add_argument("--max-qbar-alpha-Pa-deg", type=float, default=None,
                        help="limit (finite, >= 0) on qbar x angle of attack")
    parser.add_argument("--knots-s", default=None, metavar="T1,T2,...",
                        help="steering-table rows (by time, each once) whose pitch is free (default: every row "
                             "after the vertical rise)")
    parser.add_argument("--start-pitch-deg", type=float, default=None,
                        help="start every free pitch at this value in [-30, 90] instead of the vehicle's table")
    parser.add_argument("--max-flights", type=int, default=1000,
                        help="3DOF flights the optimiser flies at most, its finite-difference Jacobians included "
                             "(default 1000)")
    add_set(parser)
    add_out(parser, "out/steer")


def run(args):
    import sys

    from bellerophon.studies.steer import Target, steer
    from bellerophon.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle_dir, args.set)
    target = Target(args.periapsis_km, args.apoapsis_km, args.inclination_deg, args.max_alpha_air_deg,
                    args.max_qbar_alpha_Pa_deg)
    knots = _knots(args.knots_s) if args.knots_s else None
    result = steer(vehicle, target, args.out, knots, args.start_pitch_deg, args.max_flights,
                   log=lambda text: print(text, file=sys.stderr))
    print(f"{'converged' if result.converged else 'stopped'}: {result.message} ({result.flights_3dof} 3DOF flights, "
          f"{result.elapsed_s:.1f} s)")
    print("pitch knots: " + ", ".join(f"t = {t:g} s: {p:.3f} deg" for t, p in zip(result.knots_s, result.pitch_deg)))
    for k, lead in result.leads.items():
        print(f"stage {k} ignition_apoapsis_lead_ratio: {lead:.4f}")
    for label, s in (("3DOF", result.summary_3dof), ("6DOF", result.summary_6dof)):
        print(f"{label}: {s['status']}, {s['periapsis_alt_km']:.2f} x {s['apoapsis_alt_km']:.2f} km, "
              f"i = {s['inclination_deg']:.3f} deg, max alpha (air) {s['max_alpha_air_deg']:.1f} deg, "
              f"max qbar*alpha {s['max_qbar_alpha_Pa_deg']:.0f} Pa deg")
    print(f"wrote {result.steering_csv}, {result.result_json} and {result.vehicle_dir}/ "
          f"(fly it: bellerophon nominal {result.vehicle_dir})")
    if result.miss is not None:
        print(f"bellerophon steer: {result.miss}", file=sys.stderr)
        return 1
    return 0 if result.summary_6dof["status"] == "orbit" else 1


def _knots(text):
    """``--knots-s`` as a list of finite times; InputError for anything else."""
    try:
        knots = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(None, "--knots-s", f"comma-separated times in s, got {text!r}") from None
    if not all(math.isfinite(k) for k in knots):
        raise InputError(None, "--knots-s", f"finite times in s, got {text!r}")
    return knots
