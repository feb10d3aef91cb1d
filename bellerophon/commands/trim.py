"""``bellerophon trim``: steady, wings-level flight of an aircraft (α, elevator, throttle), printed and
written to ``trim.json`` for ``bellerophon nominal --trim-file``. No trim is exit 2 (one line
naming the limit that binds)."""
from bellerophon.commands._options import add_out, add_set

HELP = "steady level flight of an aircraft: alpha, elevator, throttle"


def add_arguments(parser):
    parser.add_argument("vehicle_dir", help="an aircraft's vehicle directory (kind = \"aircraft\")")
    parser.add_argument("--speed-m-per-s", type=float, default=None, metavar="V",
                        help="true airspeed (default: the file's initial.airspeed_m_per_s)")
    parser.add_argument("--alt-m", type=float, default=None, metavar="H",
                        help="geodetic height (default: the file's initial.alt_m)")
    add_set(parser, example="initial.alt_m=3000")
    add_out(parser, "out/trim")


def throttle_text(vehicle, throttle_ratio):
    """The throttle as printed: the ratio, and for the RCAM engine also its lever angle in rad
    (δ_th = τ · 10°, the unit of the RCAM documents)."""
    from bellerophon.core.engines import RCAM_LEVER_TRAVEL

    text = f"throttle {throttle_ratio:.6f}"
    if vehicle.data.get("engine1", {}).get("engine_model") == "rcam":
        text += f" (lever {throttle_ratio * RCAM_LEVER_TRAVEL:.7f} rad)"
    return text


def run(args):
    import sys
    from pathlib import Path

    from bellerophon.errors import InputError
    from bellerophon.flight.trim import trim
    from bellerophon.rundir import command_output
    from bellerophon.tables import write_json
    from bellerophon.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle_dir, args.set)
    if vehicle.kind != "aircraft":
        raise InputError(vehicle.source, "kind", "an aircraft (kind = \"aircraft\"): a launcher has no trim")
    with command_output(args.out, "trim") as stage:
        t = trim(vehicle, args.speed_m_per_s, args.alt_m)
        d = t.as_dict()
        write_json(dict(d, vehicle_file=str(vehicle.source), overrides=list(args.set)), stage / "trim.json")
    path = Path(args.out) / "trim.json"
    print(f"{vehicle.data.get('name', '')}: trimmed at {d['airspeed_m_per_s']:.3f} m/s, {d['alt_m']:.1f} m\n"
          f"  alpha {d['alpha_deg']:.6f} deg, pitch {d['pitch_deg']:.6f} deg, elevator {d['elevator_deg']:.6f} deg\n"
          f"  {throttle_text(vehicle, d['throttle1_ratio'])}, thrust {d['thrust_kN']:.3f} kN\n"
          f"  residual {d['residual']:.2e} (u-dot, w-dot [m/s2], q-dot [rad/s2]); lateral {d['lateral_residual']:.2e}")
    print(f"wrote {path}; bellerophon nominal {args.vehicle_dir} --trim-file {path} starts from it", file=sys.stderr)
    return 0
