"""Arguments that several commands share, spelled, explained and checked the same way everywhere."""
import math

from bellerophon.errors import InputError


def add_vehicle_dir(parser, what="vehicle directory (default: the shipped B1 vehicle, trajectories/b1)"):
    parser.add_argument("vehicle_dir", nargs="?", default=None, help=what)


def add_set(parser, example="stage1.isp_vac_s=285"):
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help=f"override a vehicle key by its dotted path, in the key's file unit, e.g. {example} "
                             "(repeatable)")


def add_out(parser, default):
    parser.add_argument("--out", default=default, help=f"output directory (default {default})")


def add_dof(parser):
    parser.add_argument("--dof", default="6", metavar="3|6",
                        help="degrees of freedom: 6 rigid body with autopilot and TVC (default), 3 point mass "
                             "whose attitude follows the steering command (a launcher's only; about 5x faster)")


def dof(text):
    """``--dof``: '3' or '6' -> the int; InputError for anything else."""
    value = str(text).strip()
    if value not in ("3", "6"):
        raise InputError(None, "--dof", f"3 (point mass) or 6 (rigid body), got {text!r}")
    return int(value)


def check_times(at_s, flag="--at-s"):
    """InputError unless every time of ``at_s`` is a finite number of seconds, at least 0."""
    for t in at_s:
        if not (math.isfinite(t) and t >= 0):
            raise InputError(None, flag, f"a time of the nominal's burns, at least 0 s, got {t!r}")
