"""Value kinds and physical ranges of vehicle-file keys, shared by the launcher and aircraft schemas.

A :class:`Num` is a numeric key's range in the unit of its suffix; :data:`KINDS` and
:func:`choice` are the other kinds (strings, CSV tables, one of a set of names).
:func:`check_section` checks one table of a vehicle file against its part of a schema.
"""
import math
from dataclasses import dataclass

from bellerophon.errors import InputError
from bellerophon.units import unit_of


# --- value kinds ----------------------------------------------------------------------
def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def format_bound(x):
    """A bound as written in messages: 50, 0.1, -360, 1e4, 1e7, 1e-6 (powers of ten past 1e4)."""
    if x == 0 or 1e-3 <= abs(x) < 1e4:
        return f"{x:g}"
    mantissa, exponent = f"{x:.6e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


@dataclass(frozen=True)
class Num:
    """A physical range for a numeric key: a number in [lo, hi] in the unit of the key's suffix
    (the file's unit: ``thrust_vac_kN`` in kN), lo itself excluded when ``lo_open``.
    ``integer``: only TOML integers; ``size = 3``: a list of three such numbers."""

    lo: float
    hi: float
    lo_open: bool = False
    integer: bool = False
    size: int = 1

    def _scalar_ok(self, v):
        if self.integer and not (isinstance(v, int) and not isinstance(v, bool)):
            return False
        return is_number(v) and (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi

    def accepts(self, value):
        if self.size == 1:
            return self._scalar_ok(value)
        return (isinstance(value, list) and len(value) == self.size
                and all(self._scalar_ok(v) for v in value))

    def interval(self, unit=""):
        """'[50, 500] s', '(0, 1e7] kg', '[0, 10]' (no unit for unit-free keys)."""
        text = f"{'(' if self.lo_open else '['}{format_bound(self.lo)}, {format_bound(self.hi)}]"
        return f"{text} {unit}" if unit else text

    def expected(self, unit=""):
        what = {1: "an integer" if self.integer else "a number", 3: "a list of three numbers"}[self.size]
        return f"{what} in {self.interval(unit)}"


KINDS = {
    "str": (lambda v: isinstance(v, str), "a string"),
    "table": (lambda v: isinstance(v, str) and v.endswith(".csv"), "a CSV file name relative to the vehicle directory"),
}


def choice(*names):
    return (lambda v: v in names, "one of " + " | ".join(repr(n) for n in names))


GUIDANCE_LAWS = ("pitch_program", "linear_tangent")      # per stage (docs/model.md §10.2)
GUIDANCE_AIMS = ("insertion", "coast_apoapsis")

# --- physical ranges, in the unit of each key's suffix (a key's range is its entry below) ----
ANGLE = Num(-360.0, 360.0)            # deg: any orientation angle
ATTITUDE_ERROR = Num(-180.0, 180.0)   # deg
BODY_RATE = Num(-1000.0, 1000.0)      # deg/s
WIND = Num(-200.0, 200.0)             # m/s: beyond the strongest jet streams
STATION = Num(0.0, 1000.0)            # m aft of the nose tip of the full stack
LATERAL = Num(-10.0, 10.0)            # m: lateral offsets from the body axis
MASS = Num(0.0, 1e7, lo_open=True)    # kg
MASS_OR_NONE = Num(0.0, 1e7)          # kg
SCALE = Num(0.0, 10.0)                # multiplier of a nominal value
GAIN = Num(0.0, 1000.0, lo_open=True)             # 1/s (k) and rad/s (boundary layer)
REACHING = Num(0.0, 1e4)              # rad/s2
INTEGRAL_GAIN = Num(0.0, 1e6)         # 1/s2
DURATION = Num(0.0, 1e6)              # s: delays and event times
MISALIGNMENT = Num(-45.0, 45.0)       # deg: thrust-line and TVC-bias angles
DAMPING = Num(-1000.0, 1000.0)        # per rad: Cmq + Cm_alpha_dot, Clp
RATE = Num(1.0, 10000.0)              # Hz: autopilot ticks
DRAG_AREA = Num(0.0, 1000.0)          # m2: reference area of a falling spent body (0: no drag)
DRAG_COEFF = Num(0.0, 10.0)           # -: its drag coefficient on that area
WIND_TABLE = ({"alt_m": Num(-1000.0, 1e7), "wind_north_m_per_s": WIND, "wind_east_m_per_s": WIND}, "alt_m")
"""The wind table of both vehicle kinds: ({column: range in its unit}, column that must increase strictly)."""


# --- checks -----------------------------------------------------------------------------
def check_value(file, path, value, kind):
    """Raise InputError unless ``value`` is of ``kind`` (a :class:`Num`, a :data:`KINDS` name or a choice)."""
    if isinstance(kind, Num):
        if not kind.accepts(value):
            raise InputError(file, path, f"expected {kind.expected(unit_of(path.rsplit('.', 1)[-1]))}, got {value!r}")
        return
    check, expected = KINDS[kind] if isinstance(kind, str) else kind
    if not check(value):
        raise InputError(file, path, f"expected {expected}, got {value!r}")


def check_section(file, prefix, section, spec, optional=()):
    """Check one table ``[prefix]`` against ``spec`` ({key: kind}): unit suffixes, no unknown key,
    every value of its kind, every key not in ``optional`` present. Sub-tables of the top level
    (``prefix`` empty) are left to their own checks."""
    if not isinstance(section, dict):
        raise InputError(file, prefix, "expected a table [" + prefix + "]")
    for key in section:
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(section[key], dict) and not prefix:
            continue
        if unit_of(key) is None:
            raise InputError(file, path, "keys must end in a unit suffix (e.g. _m, _kg, _deg, _s, _scale)")
        if key not in spec:
            raise InputError(file, path, "an unknown key (allowed: " + ", ".join(sorted(spec)) + ")")
        check_value(file, path, section[key], spec[key])
    for key in spec:
        if key not in section and key not in optional:
            raise InputError(file, f"{prefix}.{key}" if prefix else key, "a required key that is missing")
