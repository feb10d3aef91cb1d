"""The one table of unit suffixes: every key that crosses the package boundary carries one.

``to_si("limit_deg", 10.0) == ("limit", 0.17453292519943295)``. Keys that name no physical
unit end in one of :data:`NO_UNIT_SUFFIXES` (dimensionless ``_scale``/``_ratio``/``_coeff``,
counts, file references, mode names) or are one of :data:`NO_UNIT_NAMES`.
"""
import functools
import math

UNIT_TO_SI = {
    "m": 1.0, "km": 1e3, "m2": 1.0, "s": 1.0, "Hz": 1.0, "kg": 1.0, "kg_m2": 1.0,
    "N": 1.0, "kN": 1e3, "N_m": 1.0, "W": 1.0, "kW": 1e3, "Pa": 1.0, "kPa": 1e3, "K": 1.0,
    "rad": 1.0, "deg": math.pi / 180.0, "per_rad": 1.0, "per_s": 1.0,
    "rad_per_s": 1.0, "deg_per_s": math.pi / 180.0, "rad_per_s2": 1.0, "per_s2": 1.0,
    "deg_per_m": math.pi / 180.0, "deg_per_m_per_s": math.pi / 180.0, "deg_per_m_s": math.pi / 180.0,
    "g_per_kN_s": 1e-6, "kg_per_kW_h": 1.0 / 3.6e6,
    "m_per_s": 1.0, "m_per_s2": 1.0, "kg_per_s": 1.0, "kg_per_m3": 1.0, "Pa_deg": math.pi / 180.0, "dB": 1.0,
}
NO_UNIT_SUFFIXES = ("_scale", "_ratio", "_coeff", "_count", "_table", "_file", "_mode", "_model")
NO_UNIT_NAMES = ("name", "description", "kind", "status", "reason", "mach", "stage", "q0", "q1", "q2", "q3", "eccentricity")

_SUFFIXES_LONGEST_FIRST = sorted(UNIT_TO_SI, key=len, reverse=True)   # 'deg_per_s' before 's'


@functools.lru_cache(maxsize=4096)
def unit_of(key):
    """The unit suffix of ``key`` ('' for a registered unit-free key), or None if it has none."""
    for suffix in _SUFFIXES_LONGEST_FIRST:
        if key.endswith("_" + suffix):
            return suffix
    if key.endswith(NO_UNIT_SUFFIXES) or key in NO_UNIT_NAMES:
        return ""
    return None


@functools.lru_cache(maxsize=4096)
def _si_key(key):
    """(SI name, factor; None for a unit-free key) of a suffixed key; ValueError without a suffix.
    Memoised: every flight converts some 200 keys."""
    suffix = unit_of(key)
    if suffix is None:
        raise ValueError(f"{key!r} has no unit suffix")
    if suffix == "":
        return key, None
    return key[: -len(suffix) - 1], UNIT_TO_SI[suffix]


def to_si(key, value):
    """('limit_deg', 10.0) -> ('limit', 0.1745...); lists are converted element by element."""
    base, factor = _si_key(key)
    if factor is None:
        return key, value
    if isinstance(value, (list, tuple)):
        return base, [v * factor for v in value]
    return base, value * factor


_DEGREES = ("deg", "deg_per_s", "Pa_deg", "deg_per_m", "deg_per_m_per_s", "deg_per_m_s")
_RAD_TO_DEG = 180.0 / math.pi


def from_si(key, value):
    """Inverse of :func:`to_si` for a suffixed output name: ('alt_km', 1e3) -> 1.0.

    Values are divided by their unit's SI factor; angles are multiplied by 180/π, which is
    exactly what ``math.degrees`` and ``numpy.degrees`` do. Scalars and arrays alike.
    """
    suffix = unit_of(key)
    if suffix is None:
        raise ValueError(f"{key!r} has no unit suffix")
    if suffix == "":
        return value
    if suffix in _DEGREES:
        return value * _RAD_TO_DEG
    return value / UNIT_TO_SI[suffix]


def si_name(key):
    """The SI quantity a suffixed name carries: 'alt_km' -> 'alt', 'eccentricity' -> 'eccentricity'."""
    return to_si(key, 0.0)[0]
